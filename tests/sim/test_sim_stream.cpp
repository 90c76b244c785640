// `graspflow sim` writes a stream in the TUM RGB-D layout (files, header lines, counts, depth scale,
// ground truth), rejects a bad world with its JSON pointer, and the `sim_source` plugin stage streams
// frames that `sync` pairs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "graspflow/core/graspflow.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace fs = std::filesystem;
namespace sim = gf::sim;

namespace {

const std::string kBin = std::string(GF_BINARY_DIR) + "/bin/graspflow";

int run(const std::string& args, std::string* err = nullptr) {
  std::string log = (fs::temp_directory_path() / "gf_sim_stderr.txt").string();
  int rc = std::system((kBin + " " + args + " 2>" + log + " >/dev/null").c_str());
  if (err) {
    std::ifstream f(log);
    std::stringstream s;
    s << f.rdbuf();
    *err = s.str();
  }
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> v;
  for (std::string l; std::getline(f, l);) v.push_back(l);
  return v;
}

std::vector<std::string> fields(const std::string& l) {
  std::istringstream s(l);
  std::vector<std::string> v;
  for (std::string x; s >> x;) v.push_back(x);
  return v;
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(GF_BINARY_DIR) / "tests" / name;
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(SimStream, WritesTheTumLayout) {
  fs::path out = fresh_dir("sim_stream_tum");
  std::string world = std::string(GF_SOURCE_DIR) + "/examples/worlds/mission.json";
  ASSERT_EQ(run("sim " + world + " --out " + out.string() + " --frames 7 --seed 3"), 0);
  for (const char* f : {"rgb.txt", "depth.txt", "groundtruth.txt", "camera.json", "objects.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  auto rgb = lines(out / "rgb.txt"), depth = lines(out / "depth.txt"), gt = lines(out / "groundtruth.txt");
  ASSERT_EQ(rgb.size(), 3u + 7u);
  ASSERT_EQ(depth.size(), 3u + 7u);
  ASSERT_EQ(gt.size(), 3u + 7u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(rgb[std::size_t(i)][0], '#');
    EXPECT_EQ(depth[std::size_t(i)][0], '#');
    EXPECT_EQ(gt[std::size_t(i)][0], '#');
  }
  int n_rgb = 0, n_depth = 0;
  for (auto& e : fs::directory_iterator(out / "rgb")) n_rgb += e.path().extension() == ".png";
  for (auto& e : fs::directory_iterator(out / "depth")) n_depth += e.path().extension() == ".png";
  EXPECT_EQ(n_rgb, 7);
  EXPECT_EQ(n_depth, 7);

  sim::World w = sim::load_world(world);
  const double period = 1.0 / w.camera.rate_hz;
  for (std::size_t k = 0; k < 7; ++k) {
    auto r = fields(rgb[3 + k]), d = fields(depth[3 + k]), g = fields(gt[3 + k]);
    ASSERT_EQ(r.size(), 2u);
    ASSERT_EQ(d.size(), 2u);
    ASSERT_EQ(g.size(), 8u);
    double tr = std::stod(r[0]), td = std::stod(d[0]);
    EXPECT_NEAR(tr, double(k) * period, 1e-6);
    EXPECT_NEAR(td - tr, w.camera.depth_delay_ms * 1e-3,
                w.camera.depth_jitter_ms * 1e-3 + 1e-6);  // own clock
    EXPECT_EQ(g[0], r[0]);
    EXPECT_TRUE(fs::exists(out / r[1]));
    EXPECT_TRUE(fs::exists(out / d[1]));
    EXPECT_EQ(r[1].rfind("rgb/", 0), 0u);
    EXPECT_EQ(d[1].rfind("depth/", 0), 0u);
    // Hovering above the scan area's centre at scan_altitude_m, the identity quaternion would look up.
    Eigen::Isometry3d hover = sim::CameraPath::hover(w).at(0);
    EXPECT_NEAR(std::stod(g[1]), hover.translation().x(), 1e-6);
    EXPECT_NEAR(std::stod(g[3]), w.drone.scan_altitude_m, 1e-6);
  }
  // Depth PNG: 16 bit, 5000 per metre, 0 = missing; the centre pixel sees the floor 1.8 m below (+- noise).
  cv::Mat d16 = cv::imread((out / fields(depth[3])[1]).string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d16.type(), CV_16UC1);
  ASSERT_EQ(d16.size(), cv::Size(640, 480));
  sim::Simulator s(w, 0);
  sim::Frame exact = s.render_exact(sim::CameraPath::hover(w).at(0), 0);
  int compared = 0;
  for (int v = 0; v < 480; v += 7)
    for (int u = 0; u < 640; u += 7) {
      uint16_t raw = d16.at<uint16_t>(v, u);
      if (raw == 0) continue;
      double z = exact.depth.at<float>(v, u);
      EXPECT_NEAR(raw / 5000.0, z, 5 * s.kinect().sigma_m(z) + 1e-4);
      ++compared;
    }
  EXPECT_GT(compared, 5000);
  cv::Mat rgb0 = cv::imread((out / fields(rgb[3])[1]).string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(rgb0.type(), CV_8UC3);

  std::ifstream cf(out / "camera.json");
  nlohmann::json cam = nlohmann::json::parse(cf);
  EXPECT_EQ(cam["fx"], 525.0);
  EXPECT_EQ(cam["depth_scale"], 5000.0);
  EXPECT_TRUE(cam.contains("T_body_camera"));
  std::ifstream of(out / "objects.json");
  nlohmann::json objs = nlohmann::json::parse(of);
  ASSERT_EQ(objs.size(), w.objects.size());
  EXPECT_EQ(objs, sim::objects_json(w));
  EXPECT_EQ(objs[0]["id"], "floor_a");
}

TEST(SimStream, PathAndExactAndSeedsAreHonoured) {
  fs::path a = fresh_dir("sim_stream_a"), b = fresh_dir("sim_stream_b");
  std::string path = std::string(GF_SOURCE_DIR) + "/examples/worlds/flyover_path.json";
  ASSERT_EQ(run("sim builtin:shelf --out " + a.string() + " --frames 4 --exact --path " + path), 0);
  ASSERT_EQ(run("sim builtin:shelf --out " + b.string() + " --frames 4 --exact --path " + path + " --seed 9"),
            0);
  auto ga = lines(a / "groundtruth.txt"), gb = lines(b / "groundtruth.txt");
  ASSERT_EQ(ga.size(), 3u + 4u);
  EXPECT_EQ(std::vector<std::string>(ga.begin() + 3, ga.end()),
            std::vector<std::string>(gb.begin() + 3, gb.end()));
  auto g0 = fields(ga[3]);
  EXPECT_NEAR(std::stod(g0[1]), 0.8, 1e-6);
  EXPECT_NEAR(std::stod(g0[2]), -0.6, 1e-6);
  // --exact: no jitter, the depth clock is exactly depth_delay_ms behind, and any seed gives the same images
  auto da = lines(a / "depth.txt");
  EXPECT_NEAR(std::stod(fields(da[4])[0]) - std::stod(fields(lines(a / "rgb.txt")[4])[0]), 0.010, 1e-6);
  cv::Mat x = cv::imread((a / fields(da[5])[1]).string(), cv::IMREAD_UNCHANGED);
  cv::Mat y = cv::imread((b / fields(lines(b / "depth.txt")[5])[1]).string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::countNonZero(x != y), 0);
}

TEST(SimStream, BadWorldExitsOneWithThePointer) {
  fs::path dir = fresh_dir("sim_stream_bad");
  fs::create_directories(dir);
  std::ofstream(dir / "bad.json")
      << R"({"camera": {"fx": "525"}, "objects": [{"id": "a", "shape": "cone"}]})";
  std::string err;
  EXPECT_EQ(run("sim " + (dir / "bad.json").string() + " --out " + (dir / "out").string(), &err), 1);
  EXPECT_NE(err.find("bad.json:/camera/fx: expected a number, got a string"), std::string::npos) << err;
  EXPECT_NE(err.find("bad.json:/objects/0/shape: `cone` is not one of: cylinder, box, sphere, ellipsoid"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_EQ(run("sim /nonexistent.json --out " + (dir / "out").string(), &err), 1);
  EXPECT_NE(err.find("/nonexistent.json: cannot open"), std::string::npos) << err;
  EXPECT_EQ(run("sim builtin:mission --out " + (dir / "out").string() + " --frames 0", &err), 2);
  EXPECT_EQ(run("sim --help", &err), 0);
}

TEST(SimSource, StreamsFramesThatSyncPairs) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(GF_BINARY_DIR "/plugins");
  fs::path dir = fresh_dir("sim_source_graph");
  fs::create_directories(dir);
  std::string world = std::string(GF_SOURCE_DIR) + "/examples/worlds/two_cylinders.json";
  std::ofstream(dir / "g.json") << R"({
    "name": "sim_sync", "plugins": ["sim", "io"],
    "nodes": [
      { "id": "source", "stage": "sim_source", "params": { "path": ")" +
                                       world + R"(", "frames": 12, "seed": 4 } },
      { "id": "sync", "stage": "sync",
        "in": { "rgb": "source.rgb", "depth": "source.depth", "camera": "source.camera", "pose": "source.pose" } }
    ],
    "outputs": { "rgb": "sync.rgb", "depth": "sync.depth", "pose": "sync.pose", "camera": "sync.camera" }
  })";
  gf::Graph g = gf::Graph::load((dir / "g.json").string(), l);
  std::vector<int64_t> stamps;
  int paired = 0;
  auto summary = g.stream({}, [&](const gf::Frame& f) {
    if (!f.has("depth") || f.output("depth").empty()) return;
    ++paired;
    stamps.push_back(f.output("rgb").timestamp_ns());
    const auto& depth = f.output("depth").get<gf::DepthImage>().mat;
    EXPECT_EQ(depth.type(), CV_32FC1);
    EXPECT_NEAR(depth.at<float>(240, 0), 1.5, 0.05);  // the floor 1.5 m below the hovering camera
    EXPECT_EQ(f.output("camera").get<gf::Camera>().fx, 525);
    EXPECT_NEAR(f.output("pose").get<gf::Pose>().T_world_camera.translation().z(), 1.5, 1e-12);
  });
  EXPECT_EQ(summary.frames, 12u);
  EXPECT_EQ(paired, 12);  // 10 +- 2 ms apart, within sync's 20 ms: every frame pairs
  for (std::size_t k = 1; k < stamps.size(); ++k) EXPECT_GT(stamps[k], stamps[k - 1]);
}
