// ROS 1 bags (plugins/ros): a recording read from a bag gives the outputs the same recording gives as a
// TUM folder, frame by frame and byte for byte (the real recordings of tests/data and a simulated one);
// every supported encoding and the TUM bags' tf chain decode to known values; the bad-bag corpus (written by
// ROS's own Python rosbag, tests/ros/make_bags.py) is warned about, skipped and counted with exact messages;
// bags that cannot be read are one clear error each. Through the `graspflow` program, as a user runs it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "shell.hpp"

namespace fs = std::filesystem;
using gf::test::run_shell;

namespace {

const std::string kBin = std::string(GF_BINARY_DIR) + "/bin/graspflow";
const std::string kSrc = GF_SOURCE_DIR;

fs::path tmp_dir();
// The bags and runs (about 100 MB) go when the test ends.
struct Cleanup : ::testing::Environment {
  void TearDown() override { fs::remove_all(tmp_dir()); }
};
const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

fs::path tmp_dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("gf_test_rosbag_" + std::to_string(getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> v;
  for (std::string l; std::getline(f, l);) v.push_back(l);
  return v;
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// `graspflow run GRAPH --stream STREAM --out OUT`; stderr and stdout together.
gf::test::ShellResult run_graph(const std::string& graph, const fs::path& stream, const fs::path& out) {
  return run_shell(kBin + " run " + kSrc + "/graphs/" + graph + " --stream " + stream.string() + " --out " +
                   out.string() + " 2>&1");
}

// The corpus, written once by ROS's own Python rosbag.
const fs::path& corpus() {
  static const fs::path d = [] {
    fs::path p = tmp_dir() / "corpus";
    fs::create_directories(p);
    auto r = run_shell("/usr/bin/python3 " + kSrc + "/tests/ros/make_bags.py " + p.string() + " 2>&1");
    EXPECT_EQ(r.code, 0) << r.out;
    return p;
  }();
  return d;
}

// Runs `graph` on the TUM folder and on the bag converted from it; returns the number of frames whose
// outputs.jsonl lines are byte-identical, after checking that every line is.
std::size_t same_frames(const std::string& name, const fs::path& tum, const std::string& graph) {
  const fs::path bag = tmp_dir() / (name + ".bag");
  auto c = run_shell(kBin + " convert " + tum.string() + " " + bag.string() + " 2>&1");
  EXPECT_EQ(c.code, 0) << c.out;
  auto a = run_graph(graph, tum, tmp_dir() / (name + "_tum"));
  auto b = run_graph(graph, bag, tmp_dir() / (name + "_bag"));
  EXPECT_EQ(a.code, 0) << a.out;
  EXPECT_EQ(b.code, 0) << b.out;
  const auto la = lines(tmp_dir() / (name + "_tum") / "outputs.jsonl");
  const auto lb = lines(tmp_dir() / (name + "_bag") / "outputs.jsonl");
  EXPECT_EQ(la.size(), lb.size()) << name;
  std::size_t same = 0;
  for (std::size_t i = 0; i < std::min(la.size(), lb.size()); ++i) {
    EXPECT_EQ(la[i], lb[i]) << name << " frame " << i;
    same += la[i] == lb[i];
  }
  return same;
}

int count(const std::vector<std::string>& ls, const std::string& part) {
  int n = 0;
  for (const auto& l : ls) n += l.find(part) != std::string::npos;
  return n;
}

}  // namespace

TEST(RosBag, SimulatedRecordingEqualsItsTumFolder) {
  const fs::path rec = tmp_dir() / "sim";
  auto s = run_shell(kBin + " sim " + kSrc + "/examples/worlds/two_cylinders.json --out " + rec.string() +
                     " --frames 30 --seed 3 2>&1");
  ASSERT_EQ(s.code, 0) << s.out;
  EXPECT_EQ(same_frames("sim", rec, "top_grasp.json"), 30u);
  const auto out = lines(tmp_dir() / "sim_bag" / "outputs.jsonl");
  EXPECT_EQ(count(out, "\"mode\":\"top\""), 30) << "every frame of the world plans a top grasp";
  // ... and back: the bag as a TUM folder again gives the same outputs.
  auto back = run_shell(kBin + " convert " + (tmp_dir() / "sim.bag").string() + " " +
                        (tmp_dir() / "sim_back").string() + " 2>&1");
  ASSERT_EQ(back.code, 0) << back.out;
  EXPECT_NE(back.out.find("30 colour and 30 depth images, 30 poses"), std::string::npos) << back.out;
  run_graph("top_grasp.json", tmp_dir() / "sim_back", tmp_dir() / "sim_back_run");
  EXPECT_EQ(lines(tmp_dir() / "sim_back_run" / "outputs.jsonl"),
            lines(tmp_dir() / "sim_tum" / "outputs.jsonl"));
}

TEST(RosBag, RealRecordingsEqualTheirTumFolders) {
  // Every real TUM-layout recording of tests/data, and the TUM Kinect frame of o3d_tum_frame as a folder;
  // each converted to a bag, then all folders and all bags through one `graspflow batch` each (one process
  // per side, a folder of outputs per recording).
  std::vector<fs::path> recs;
  for (const auto& e : fs::directory_iterator(GF_TEST_DATA))
    if (fs::exists(e.path() / "rgb.txt")) recs.push_back(e.path());
  std::sort(recs.begin(), recs.end());
  const fs::path o3d = tmp_dir() / "o3d_tum_frame";
  fs::create_directories(o3d / "rgb");
  fs::create_directories(o3d / "depth");
  fs::copy_file(fs::path(GF_TEST_DATA) / "o3d_tum_frame/TUM_color.png", o3d / "rgb/1.000000.png");
  fs::copy_file(fs::path(GF_TEST_DATA) / "o3d_tum_frame/TUM_depth.png", o3d / "depth/1.000000.png");
  std::ofstream(o3d / "rgb.txt") << "1.000000 rgb/1.000000.png\n";
  std::ofstream(o3d / "depth.txt") << "1.000000 depth/1.000000.png\n";
  recs.push_back(o3d);
  ASSERT_GE(recs.size(), 11u);
  const fs::path bags = tmp_dir() / "real_bags", list = tmp_dir() / "real_folders.txt";
  fs::create_directories(bags);
  {
    std::ofstream l(list);
    for (const auto& r : recs) {
      l << r.string() << "\n";
      const std::string bag = (bags / (r.filename().string() + ".bag")).string();
      auto c = run_shell(kBin + " convert " + r.string() + " " + bag + " 2>&1");
      ASSERT_EQ(c.code, 0) << c.out;
    }
  }
  const std::string graph = kSrc + "/graphs/find_cylinders.json";
  const fs::path out_tum = tmp_dir() / "real_tum", out_bag = tmp_dir() / "real_bag";
  auto a = run_shell(kBin + " batch " + graph + " --recordings " + list.string() + " --out " +
                     out_tum.string() + " 2>&1");
  auto b = run_shell(kBin + " batch " + graph + " --recordings " + bags.string() + " --out " +
                     out_bag.string() + " 2>&1");
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  std::size_t same = 0, cylinders = 0;
  for (const auto& r : recs) {
    const std::string name = r.filename().string();
    SCOPED_TRACE(name);
    const auto la = lines(out_tum / name / "outputs.jsonl");
    const auto lb = lines(out_bag / (name + ".bag") / "outputs.jsonl");
    ASSERT_EQ(la.size(), 1u);
    ASSERT_EQ(lb.size(), 1u);
    EXPECT_EQ(la[0], lb[0]);
    same += la[0] == lb[0];
    cylinders += nlohmann::json::parse(lb[0])["outputs"]["cylinders"].size();
  }
  EXPECT_EQ(same, recs.size());  // one frame each
  // 4 since outline_fit refuses the drill housing of uois_image_0000 (5 with it, a false one).
  EXPECT_GE(cylinders, 4u) << "the real frames hold cans and mugs that find_cylinders finds";
}

TEST(RosBag, EncodingsAndTheTfChainDecode) {
  // encodings.bag: bgr8, mono8, rgb8 colour; 32FC1, 16UC1 (mm), 32FC1 depth at 1.25 m; /world -> /kinect at
  // 10 Hz (x = 10 k at 1.0 + 0.1 k s), /kinect -> optical frame static (y 0.5); images at 1.15, 1.25, 1.35 s.
  const fs::path out = tmp_dir() / "encodings";
  auto r =
      run_shell(kBin + " convert " + (corpus() / "encodings.bag").string() + " " + out.string() + " 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("3 colour and 3 depth images, 3 poses"), std::string::npos) << r.out;
  const char* stamps[] = {"1.150000", "1.250000", "1.350000"};
  // Bytes of every image are (i * 7) % 251: pixel 1's first byte is 7 (colour) after pixel 0's 0.
  const cv::Vec3b first[] = {{14, 7, 0}, {0, 0, 0}, {0, 7, 14}};  // pixel 0 in RGB order
  const cv::Vec3b second[] = {{35, 28, 21}, {7, 7, 7}, {21, 28, 35}};
  for (int k = 0; k < 3; ++k) {
    cv::Mat bgr = cv::imread((out / "rgb" / (std::string(stamps[k]) + ".png")).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(bgr.empty()) << stamps[k];
    const cv::Vec3b p0 = bgr.at<cv::Vec3b>(0, 0), p1 = bgr.at<cv::Vec3b>(0, 1);
    EXPECT_EQ(cv::Vec3b(p0[2], p0[1], p0[0]), first[k]) << stamps[k];
    EXPECT_EQ(cv::Vec3b(p1[2], p1[1], p1[0]), second[k]) << stamps[k];
    cv::Mat d =
        cv::imread((out / "depth" / (std::string(stamps[k]) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(d.type(), CV_16UC1);
    double lo, hi;
    cv::minMaxLoc(d, &lo, &hi);
    EXPECT_EQ(lo, 6250);  // 1.25 m at 5000 units per metre, from 16UC1 1250 mm and from 32FC1 1.25
    EXPECT_EQ(hi, 6250);
  }
  // The pose at each image stamp: /kinect halfway between two /tf samples, then the static edge.
  const auto gt = lines(out / "groundtruth.txt");
  ASSERT_EQ(gt.size(), 6u);  // 3 comment lines
  for (int k = 0; k < 3; ++k) {
    std::istringstream s(gt[3 + k]);
    std::string ts;
    double x, y, z, qx, qy, qz, qw;
    s >> ts >> x >> y >> z >> qx >> qy >> qz >> qw;
    EXPECT_EQ(ts, stamps[k]);
    EXPECT_NEAR(x, 15.0 + 10 * k, 1e-6);
    EXPECT_NEAR(y, 0.5, 1e-9);
    EXPECT_NEAR(z, 1.0, 1e-9);
    EXPECT_NEAR(qw, 1.0, 1e-9);
  }
  const auto cam = nlohmann::json::parse(read(out / "camera.json"));
  EXPECT_EQ(cam["fx"], 10.0);
  EXPECT_EQ(cam["fy"], 11.0);
  EXPECT_EQ(cam["cx"], 3.5);
  EXPECT_EQ(cam["width"], 8);
}

namespace {
struct BadCase {
  std::string bag;
  int delivered;
  std::map<std::string, int> dropped;  // by the source, per reason
  std::vector<std::string> warnings;   // exact lines, after "warning: rosbag_source: <bag>: "
};
}  // namespace

TEST(RosBag, BadMessagesAreWarnedSkippedAndCounted) {
  const std::vector<BadCase> cases = {
      {"good", 3, {}, {}},
      {"wrong_encoding",
       1,
       {{"wrong encoding", 2}},
       {"/camera/rgb/image_color message 1 (stamp 1.200000): colour encoding `yuv422` is not one of rgb8, "
        "bgr8, mono8, rgba8, bgra8",
        "/camera/depth/image message 2 (stamp 1.305000): depth encoding `8UC1` is not 16UC1 (mm) or 32FC1 "
        "(m)"}},
      {"size_mismatch",
       1,
       {{"size mismatch", 2}},
       {"/camera/rgb/image_color message 0 (stamp 1.100000): data holds 120 bytes, but 8x6 rgb8 with step 24 "
        "needs 144",
        "/camera/depth/image message 1 (stamp 1.205000): image is 4x3, the camera_info is 8x6"}},
      {"missing_camera_info",
       0,
       {{"missing camera_info", 6}},
       {"no usable CameraInfo on /camera/rgb/camera_info: every image is skipped as `missing camera_info`; "
        "topics in the bag: /camera/depth/image (sensor_msgs/Image), /camera/rgb/image_color "
        "(sensor_msgs/Image), /tf (tf2_msgs/TFMessage)",
        "/camera/rgb/image_color message 0 (stamp 1.100000): no CameraInfo on /camera/rgb/camera_info",
        "/camera/depth/image message 2 (stamp 1.305000): no CameraInfo on /camera/rgb/camera_info"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.bag);
    const fs::path bag = corpus() / (c.bag + ".bag");
    const fs::path out = tmp_dir() / ("bad_" + c.bag);
    auto r = run_graph("detect.json", bag, out);
    EXPECT_EQ(r.code, 0) << r.out;
    for (const auto& w : c.warnings)
      EXPECT_NE(r.out.find("warning: rosbag_source: " + bag.string() + ": " + w + "\n"), std::string::npos)
          << "missing: " << w << "\nin:\n"
          << r.out;
    EXPECT_EQ(count(lines(out / "outputs.jsonl"), "\"frame\""), c.delivered);
    const auto summary = nlohmann::json::parse(read(out / "summary.json"));
    EXPECT_EQ(summary["frames"], 6);
    EXPECT_EQ(summary["delivered"], c.delivered);
    std::map<std::string, int> dropped;
    for (const auto& n : summary["nodes"])
      if (n["node"] == "source")
        for (const auto& [reason, k] : n["dropped"].items()) dropped[reason] = k;
    EXPECT_EQ(dropped, c.dropped);
  }
}

TEST(RosBag, UnreadableBagsAreOneClearError) {
  const fs::path notabag = tmp_dir() / "notabag.bag";
  std::ofstream(notabag) << "hello\n";
  const std::string prefix =
      "error: " + kSrc + "/graphs/detect.json:--stream: [node source] stage rosbag_source could not start: ";
  const std::vector<std::pair<fs::path, std::string>> cases = {
      {corpus() / "truncated.bag", "bag is truncated: the file ends at byte " +
                                       std::to_string(fs::file_size(corpus() / "truncated.bag")) +
                                       ", its index was written at byte "},
      {corpus() / "unindexed.bag",
       "bag is unindexed (its recording was not closed, e.g. rosbag record was killed); repair a copy with "
       "`rosbag reindex` (rosbag: Bag unindexed)"},
      {notabag, "not a ROS 1 bag (no `#ROSBAG V2.0` line at the start; 6 bytes)"},
      {tmp_dir() / "absent.bag", "no such file or folder"},
  };
  for (const auto& [bag, message] : cases) {
    SCOPED_TRACE(bag.string());
    const fs::path out = tmp_dir() / ("unreadable_" + bag.stem().string());
    auto r = run_graph("detect.json", bag, out);
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << r.out;
    if (bag.stem() != "absent") {
      EXPECT_EQ(r.out.rfind(prefix + bag.string() + ": ", 0), 0u) << r.out;
    }
    EXPECT_FALSE(fs::exists(out / "outputs.jsonl"));
  }
}

TEST(RosBag, SimWritesABagDirectly) {
  // `sim --bag` keeps the rendered depth as float metres, where a TUM folder rounds it to 1/5000 m: the
  // same frames, stamps and grasp modes, grasp points within 1 mm of the folder's.
  const std::string world = kSrc + "/examples/worlds/two_cylinders.json --frames 12 --seed 5";
  const fs::path bag = tmp_dir() / "simdirect.bag", dir = tmp_dir() / "simdirect";
  ASSERT_EQ(run_shell(kBin + " sim " + world + " --bag " + bag.string() + " 2>&1").code, 0);
  ASSERT_EQ(run_shell(kBin + " sim " + world + " --out " + dir.string() + " 2>&1").code, 0);
  ASSERT_EQ(run_graph("top_grasp.json", bag, tmp_dir() / "simdirect_bag").code, 0);
  ASSERT_EQ(run_graph("top_grasp.json", dir, tmp_dir() / "simdirect_tum").code, 0);
  const auto a = lines(tmp_dir() / "simdirect_bag" / "outputs.jsonl");
  const auto b = lines(tmp_dir() / "simdirect_tum" / "outputs.jsonl");
  ASSERT_EQ(a.size(), 12u);
  ASSERT_EQ(b.size(), 12u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto ja = nlohmann::json::parse(a[i]), jb = nlohmann::json::parse(b[i]);
    EXPECT_EQ(ja["t"], jb["t"]) << i;
    const auto &ga = ja["outputs"]["grasp"], &gb = jb["outputs"]["grasp"];
    EXPECT_EQ(ga["mode"], "top") << i;
    EXPECT_EQ(ga["mode"], gb["mode"]) << i;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(ga["point_m"][k].get<double>(), gb["point_m"][k].get<double>(), 1e-3) << i;
  }
}
