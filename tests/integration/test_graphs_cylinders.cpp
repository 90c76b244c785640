// graphs/find_cylinders.json (issue 9): every red cylinder in simulated red clutter (cylinders lying and
// standing among red boxes and balls) seen from random viewpoints, oblique to overhead; nothing else
// reported as a cylinder; every other candidate refused with a reason. Embedded with and without a pose
// (then in the camera frame), and through `graspflow run --stream` on a TUM folder with depth in mm.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clutter.hpp"
#include "graspflow/core/list.hpp"
#include "graspflow/stages/io/image_io.hpp"
#include "graspflow/stages/io/overlay.hpp"
#include "graspflow/stages/io/tum_reader.hpp"
#include "graspflow/stages/io/tum_writer.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/world_gen.hpp"
#include "red_window.hpp"
#include "scenes.hpp"

namespace {

namespace fs = std::filesystem;
using gf::testing::match_cylinder;

Eigen::Vector3d vec3(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

struct Tally {
  int required = 0, found = 0, false_pos = 0, frames = 0;
  gf::testing::Stats radius, axis, line;
};

// The true cylinders of a world that the frame shows whole: >= 400 px, clear of the border, seen from at
// least 25 deg off their axis (end-on only the lid is visible; those are counted apart).
struct Truth {
  Eigen::Vector3d center, axis;
  double radius;
  bool required;
};
std::vector<Truth> truths(const gf::sim::World& w, const gf::sim::Frame& f,
                          const Eigen::Isometry3d& T_frame_world, int* end_on) {
  std::vector<Truth> t;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    const auto& o = w.objects[i];
    if (o.shape != gf::sim::Shape::Cylinder) continue;
    const cv::Mat m = gf::sim::object_mask(f.object_ids, int(i));
    const cv::Rect bb = cv::boundingRect(m);
    const bool whole = bb.x > 2 && bb.y > 2 && bb.br().x < m.cols - 2 && bb.br().y < m.rows - 2;
    const Eigen::Vector3d axis = gf::sim::object_axis(o);
    const Eigen::Vector3d view = (o.position - f.T_world_camera.translation()).normalized();
    const double off_axis = std::acos(std::min(1.0, std::abs(view.dot(axis)))) * 180 / 3.14159265358979;
    const bool required = whole && cv::countNonZero(m) >= 400 && off_axis >= 25;
    if (whole && off_axis < 25 && end_on) ++*end_on;
    t.push_back({T_frame_world * o.position, T_frame_world.linear() * axis, o.radius, required});
  }
  return t;
}

// Scores one frame's accepted cylinders against the truths (all in one frame). GF_FIT_LOG=1 prints every
// accepted fit (TRUE when it matches a truth) with its radius, length, inliers, share, arc, residual and
// range from `camera` (where the camera was, in the cylinders' frame), for surveys of what tells the false
// ones apart.
void score(const gf::PacketList& cyl, const std::vector<Truth>& truth, Tally& tally, const std::string& what,
           const Eigen::Vector3d& camera = Eigen::Vector3d::Zero()) {
  std::vector<bool> hit(truth.size(), false);
  for (std::size_t k = 0; k < cyl.size(); ++k) {
    const auto& c = cyl.get<gf::Cylinder>(k);
    bool matched = false;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const auto m = match_cylinder(c, truth[i].center, truth[i].axis, truth[i].radius);
      if (!m.ok()) continue;
      matched = true;
      if (!hit[i]) {
        hit[i] = true;
        tally.radius.add(m.radius_err_m);
        tally.axis.add(m.axis_err_deg);
        tally.line.add(m.line_err_m);
      }
    }
    if (std::getenv("GF_FIT_LOG"))
      std::printf(
          "  %s: fit %s r %.4f L %.4f inl %d cand %d ratio %.2f arc %.0f rms %.4f band %.4f z %.3f at %.3f "
          "%.3f %.3f\n",
          what.c_str(), matched ? "TRUE" : "FALSE", c.radius_m, c.length_m, c.inliers, c.candidates,
          c.inlier_ratio, c.arc_deg, c.rms_m, c.sphere_band_m, (c.center - camera).norm(), c.center.x(),
          c.center.y(), c.center.z());
    if (!matched) {
      ++tally.false_pos;
      std::printf("  %s: false cylinder r %.4f at (%.3f %.3f %.3f)\n", what.c_str(), c.radius_m, c.center.x(),
                  c.center.y(), c.center.z());
    }
  }
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!truth[i].required) continue;
    ++tally.required;
    tally.found += hit[i];
    if (!hit[i])
      std::printf("  %s: missed the cylinder of radius %.4f at (%.3f %.3f %.3f)\n", what.c_str(),
                  truth[i].radius, truth[i].center.x(), truth[i].center.y(), truth[i].center.z());
  }
  ++tally.frames;
}

// The overlay of what find_cylinders reported on `rgb` (its cylinders moved into the camera frame by
// T_camera_world), written to build/accuracy/<folder>/<name>.png; false when it cannot be written.
bool write_overlay(const cv::Mat& rgb, const gf::Camera& cam, const gf::Frame& out,
                   const Eigen::Isometry3d& T_camera_world, const std::string& folder,
                   const std::string& name) {
  const auto& cl = out.output("cylinders").get<gf::PacketList>();
  std::vector<gf::Cylinder> all;
  for (std::size_t k = 0; k < cl.size(); ++k) {
    gf::Cylinder c = cl.get<gf::Cylinder>(k);
    c.center = T_camera_world * c.center;
    c.axis = T_camera_world.linear() * c.axis;
    all.push_back(c);
  }
  gf::io::OverlayScene s;
  s.camera = &cam;
  s.cylinders = &all;
  s.rejected = &out.output("rejected").get<gf::Rejections>();
  cv::Mat bgr;
  cv::cvtColor(gf::io::draw_overlay(rgb, s), bgr, cv::COLOR_RGB2BGR);
  const fs::path dir = fs::path(GF_BINARY_DIR) / "accuracy" / folder;
  fs::create_directories(dir);
  return cv::imwrite((dir / (name + ".png")).string(), bgr);
}

}  // namespace

// 30 random scenes (two red cylinders, a red box, a red ball each), each seen from a random viewpoint with
// the simulator's Kinect noise: every required cylinder is found within the tolerances, nothing
// else is accepted, and every blob is either accepted or refused with a reason.
TEST(FindCylinders, RandomClutterRandomViews) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(9);
  Tally with_pose, no_pose;
  int end_on = 0;
  for (int i = 0; i < 30; ++i) {
    const gf::sim::World w = gf::testing::red_clutter(rng, 2, 1, 1);
    gf::sim::Simulator sim(w, 40 + unsigned(i));
    const gf::sim::Frame f = sim.render(gf::testing::random_clutter_view(rng), 1'000'000'000);
    auto in = gf::testing::graph_inputs(f, sim.camera());
    const gf::Frame out = g.run(in, f.rgb_ts_ns);
    const auto& cyl = out.output("cylinders").get<gf::PacketList>();
    const auto& rej = out.output("rejected").get<gf::Rejections>();
    const auto& blobs = out.output("blobs").get<gf::Blobs>();
    EXPECT_EQ(cyl.size() + rej.items.size(), blobs.items.size()) << "scene " << i;
    for (const auto& r : rej.items) EXPECT_FALSE(r.reason.empty()) << "scene " << i;
    score(cyl, truths(w, f, Eigen::Isometry3d::Identity(), &end_on), with_pose, "scene " + std::to_string(i));
    // Without a pose: the same fits, in the camera frame.
    in.erase("pose");
    const gf::Frame cam_out = g.run(in, f.rgb_ts_ns);
    score(cam_out.output("cylinders").get<gf::PacketList>(),
          truths(w, f, f.T_world_camera.inverse(), nullptr), no_pose,
          "scene " + std::to_string(i) + " (camera frame)");
  }
  for (const Tally* t : {&with_pose, &no_pose})
    std::printf(
        "find_cylinders: %d frames, %d/%d required cylinders found, %d false, radius err max %.2f mm, axis "
        "max "
        "%.2f deg, line max %.2f mm (%d end-on views not required)\n",
        t->frames, t->found, t->required, t->false_pos, t->radius.max() * 1e3, t->axis.max(),
        t->line.max() * 1e3, end_on);
  gf::testing::write_results("find_cylinders_sim", {{"frames", with_pose.frames},
                                                    {"required", with_pose.required},
                                                    {"found", with_pose.found},
                                                    {"false_cylinders", with_pose.false_pos},
                                                    {"radius_err_mm", with_pose.radius.to_json(1000)},
                                                    {"axis_err_deg", with_pose.axis.to_json()},
                                                    {"line_err_mm", with_pose.line.to_json(1000)}});
  EXPECT_GE(with_pose.required, 30);
  EXPECT_EQ(with_pose.found, with_pose.required);
  EXPECT_EQ(with_pose.false_pos, 0);
  EXPECT_EQ(no_pose.found, no_pose.required);
  EXPECT_EQ(no_pose.false_pos, 0);
  // The radius from depth and colour outline together (outline_fit): 1.04 and 1.11 mm at most (from
  // depth alone, before outline_fit: 3.94 mm).
  EXPECT_LE(with_pose.radius.max(), 0.002);
  EXPECT_LE(no_pose.radius.max(), 0.002);
}

namespace {

std::string run_command(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return "popen failed";
  std::array<char, 4096> buf;
  while (fgets(buf.data(), int(buf.size()), p)) out += buf.data();
  status = pclose(p);
  return out;
}

}  // namespace

// `graspflow run graphs/find_cylinders.json --stream DIR` on TUM folders with camera.json and depth in mm
// (depth_scale 1000, and the metres-per-unit spelling 0.001): with groundtruth.txt the cylinders come in
// the world frame, without it in the camera frame.
TEST(FindCylinders, StreamTumFolderDepthInMillimetres) {
  std::mt19937 rng(10);
  const gf::sim::World w = gf::testing::red_clutter(rng, 2, 1, 1);
  gf::sim::Simulator sim(w, 3);
  std::vector<gf::sim::Frame> frames;
  for (int i = 0; i < 3; ++i)
    frames.push_back(sim.render(gf::testing::random_clutter_view(rng), (i + 1) * 100'000'000LL));
  for (const double scale : {1000.0, 0.001})
    for (const bool with_pose : {true, false}) {
      SCOPED_TRACE("depth_scale " + std::to_string(scale) + (with_pose ? ", pose" : ", no pose"));
      const fs::path dir =
          fs::path(GF_BINARY_DIR) / "tmp" /
          ("find_cylinders_tum_" + std::to_string(int(scale * 1000)) + (with_pose ? "_pose" : ""));
      fs::remove_all(dir);
      gf::Camera cam = sim.camera();
      cam.depth_scale = 1000;
      {
        gf::io::TumWriter wr(dir.string(), cam);
        for (const auto& f : frames) {
          wr.write_rgb(f.rgb_ts_ns, f.rgb);
          wr.write_depth(f.rgb_ts_ns + 5'000'000, f.depth);
          if (with_pose) wr.write_pose(f.rgb_ts_ns, f.T_world_camera);
        }
        wr.close();
      }
      if (!with_pose) fs::remove(dir / "groundtruth.txt");
      if (scale < 1) {  // rewrite camera.json with the metres-per-unit spelling
        auto j = gf::io::camera_to_json(cam);
        j["depth_scale"] = scale;
        std::ofstream(dir / "camera.json") << j.dump();
      }
      int status = 0;
      const std::string out =
          run_command(std::string(GF_BINARY_DIR "/bin/graspflow run --plugin-path ") +
                          GF_BINARY_DIR "/plugins " GF_SOURCE_DIR "/graphs/find_cylinders.json --stream " +
                          dir.string() + " --out " + (dir / "run").string(),
                      status);
      ASSERT_EQ(status, 0) << out;
      std::ifstream lines(dir / "run" / "outputs.jsonl");
      std::string line;
      Tally t;
      std::size_t k = 0;
      while (std::getline(lines, line)) {
        ASSERT_LT(k, frames.size());
        const auto j = nlohmann::json::parse(line);
        gf::PacketList cyl{"cylinder", {}, {}};
        for (const auto& c : j["outputs"]["cylinders"]) {
          gf::Cylinder x;
          x.valid = c["valid"];
          x.radius_m = c["radius_m"];
          x.center = vec3(c["center_m"]);
          x.axis = vec3(c["axis"]);
          cyl.push(gf::Packet::make(x, 0));
        }
        const auto& f = frames[k++];
        score(cyl,
              truths(w, f, with_pose ? Eigen::Isometry3d::Identity() : f.T_world_camera.inverse(), nullptr),
              t, "tum frame " + std::to_string(k));
      }
      EXPECT_EQ(k, frames.size());
      EXPECT_EQ(t.found, t.required);
      EXPECT_EQ(t.false_pos, 0);
    }
}

// graphs/find_cylinders_overlay.json (find_cylinders.json as a subgraph, and overlay_sink) through
// `graspflow run --stream REC --out DIR` on a real frame: the same cylinders and refusals as
// find_cylinders.json, and one picture per frame in DIR/draw/, of the colour image's size, that differs from
// the colour image where the fit and the reasons are drawn, and only there (under a tenth of it).
TEST(FindCylinders, OverlayGraphDrawsEachFrame) {
  const fs::path rec = fs::path(GF_TEST_DATA) / "ycbv_0050_soup";
  auto run = [&](const char* graph, const fs::path& out) {
    fs::remove_all(out);
    int status = 0;
    const std::string log = run_command(std::string(GF_BINARY_DIR "/bin/graspflow run --plugin-path ") +
                                            GF_BINARY_DIR "/plugins " GF_SOURCE_DIR "/graphs/" + graph +
                                            " --stream " + rec.string() + " --out " + out.string(),
                                        status);
    EXPECT_EQ(status, 0) << log;
    std::ifstream f(out / "outputs.jsonl");
    std::string line;
    std::getline(f, line);
    return nlohmann::json::parse(line)["outputs"];
  };
  const fs::path tmp = fs::path(GF_BINARY_DIR) / "tmp";
  const auto plain = run("find_cylinders.json", tmp / "overlay_graph_plain");
  const auto drawn = run("find_cylinders_overlay.json", tmp / "overlay_graph_drawn");
  EXPECT_EQ(drawn["cylinders"], plain["cylinders"]);
  EXPECT_EQ(drawn["rejected"], plain["rejected"]);
  ASSERT_EQ(plain["cylinders"].size(), 1u);  // the soup can
  std::vector<fs::path> pngs;
  for (const auto& e : fs::directory_iterator(tmp / "overlay_graph_drawn" / "draw"))
    if (e.path().extension() == ".png") pngs.push_back(e.path());
  ASSERT_EQ(pngs.size(), 1u);
  const gf::io::TumSequence seq = gf::io::open_tum(rec.string());
  const auto rgb = gf::io::load_tum_rgb(seq, 0);
  ASSERT_TRUE(rgb.ok()) << rgb.message;
  cv::Mat png = cv::imread(pngs[0].string(), cv::IMREAD_COLOR), want;
  ASSERT_FALSE(png.empty()) << pngs[0];
  EXPECT_EQ(png.size(), rgb.mat.size());
  cv::cvtColor(rgb.mat, want, cv::COLOR_RGB2BGR);
  cv::Mat diff;
  cv::absdiff(png, want, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  const int drawn_px = cv::countNonZero(diff > 40);
  EXPECT_GT(drawn_px, 200) << "nothing drawn";
  EXPECT_LT(drawn_px, diff.total() / 10) << "the picture is not the colour image drawn on";
}

// Real frames in tests/data (README.txt and LICENSE.txt beside each: YCB-Video and two grasping projects'
// examples, MIT), through graphs/find_cylinders.json as `graspflow run --stream` would: Asus Xtion and
// RealSense cameras, oblique views of tabletop clutter with red cans, mugs, boxes, a drill, a bowl.
//   - ycbv_*: truth.json (YCB-Video's object poses, radii from the object models): every red cylinder whole
//     in view is found within the bounds (radius 6 mm, axis 6 deg, axis line 1.5 cm), nothing else;
//   - the others have no pose truth: the YCB soup can's radius (33.1 mm) where it stands in view, and how
//     many cylinders each frame holds (0 for the box alone and the blue mug).
// Cases that do not hold yet are listed with what they measured (kOpen): they are run and their figures
// written to build/accuracy/find_cylinders_real.json, but not asserted; one that starts to hold says so.
// ycbv_0000_mug was held out (nobody looked at it while building) until session 14 looked into why it was
// refused; the later frames of its video, outside tests/data, are still run only as a held-out check.
struct RealCase {
  const char* set;
  int cylinders;     // expected number reported (-1: from truth.json)
  double radius_m;   // > 0: one of them has this radius (size truth only)
  const char* open;  // not empty: known not to hold yet, and why
};
const RealCase kReal[] = {
    // The part-hidden can: 40.3 mm from its Xtion depth (flatter than the can; a 70-degree arc cannot
    // tell), 33.6 mm (true 33.1) with its limbs by outline_fit; 34.1 mm with the axis from its whole wall
    // (depth_grow: 2.8 -> 1.4 deg).
    {"ycbv_0050_soup", -1, 0, ""},
    {"ycbv_0001_chefcan", -1, 0, ""},  // the box's rounded edge (a 17.9 mm fit) refused by tangent_faces
    {"ycbv_0049_bowl", -1, 0, ""},
    // The mug, partly hidden by a red foam brick, is 0.36 of its region: the brick's second and
    // third faces are each smaller than the mug's tangent strip, so they are sought off the mug's fit.
    {"ycbv_0000_mug", -1, 0, ""},
    // The orange drill's motor housing (29.3 mm from depth) is refused by outline_fit: its colour outline
    // sits 2.9 px from any cylinder through its depth.
    {"uois_image_0000", 1, 0.0331, ""},
    {"uois_image_0003", 1, 0.0331, "the soup can standing on another can is refused (inlier share 0.42)"},
    // Later frames of two of those videos, run once each by session 13 (the camera moved a little).
    {"ycbv_0000_mug_f15", -1, 0, ""},
    // The soup can half hidden by the mustard bottle, red on its upper half only: fitted to its red band
    // alone, its axis was 8.9 deg off (70 degrees of it show); depth_grow refits it on its whole wall
    // (the white half too): 2.6 deg, radius 32.9 mm (true 33.1).
    {"ycbv_0050_soup_f10", -1, 0, ""},
    // Frames 9 and 19 of the same video and frame 18 of scene 0002, looked at by session 16 for their
    // false cylinders, refused by silhouette_check: the drill's front housing fitted 61.6 mm (the depth
    // sees through 53 % of its silhouette's core), the pudding box's red front 40.6 mm (52 %), the
    // banana's brown end 25.1 mm (17 % of its visible surface red).
    {"ycbv_0050_soup_f09", -1, 0, ""},
    {"ycbv_0050_soup_f19", -1, 0,
     "the drill's front housing, red around its black chuck, is reported as a 31.3 mm cylinder"},
    {"ycbv_0002_f18", -1, 0, ""},
    // Red things that are not cylinders, from the ARC 2017 and APC 2016 systems' RealSense cameras (run
    // blind by session 16): a red tote whose panel at the image border fitted a 70.8 mm cylinder on the
    // sliver that shows (refused: 4 % of its silhouette's core in the image); red totes and flat
    // packages; a red book on a shelf.
    {"arc_tote_parallel0", 0, 0, ""},
    {"arc_tote_suction", 0, 0, ""},
    {"apc_shelf_redbook", 0, 0, ""},
    // TUM RGB-D frames (Kinect v1, CC BY 4.0) found by a helper that ran no detector, run blind by
    // session 16: two views of the fr2 desk with two standing Coca-Cola cans (r 33 mm), one 1.3 m away
    // (27 px across) and one 1.9 m away; the fr3 office with red things that are not cylinders.
    {"tum_fr2desk_slambook_1", 2, 0.033,
     "the near can's Kinect depth shows no curvature its normals measure (refused as flat faces); the far "
     "one "
     "covers 30 deg of normals"},
    {"tum_fr2desk_slambook_2", 2, 0.033,
     "the near can is refused as a box's rounded edge (tangent_faces, 4 of 5 cross-sections); the far one "
     "makes a blob of 110 px, under min_area_px"},
    {"tum_fr3office_1341847980", 0, 0, ""},
    {"nv6dof_red_mug", 1, 0, ""},
    {"nv6dof_cylinder", 1, 0, ""},
    {"nv6dof_cheezit", 0, 0, ""},
    {"nv6dof_blue_mug", 0, 0, ""},
};

TEST(FindCylinders, RealFramesOfRedCylinders) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  nlohmann::json report = nlohmann::json::object();
  int asserted = 0, open_now_holds = 0;
  for (const RealCase& rc : kReal) {
    SCOPED_TRACE(rc.set);
    const fs::path dir = fs::path(GF_TEST_DATA) / rc.set;
    const gf::io::TumSequence seq = gf::io::open_tum(dir.string());
    ASSERT_FALSE(seq.rgb.empty()) << dir;
    const auto rgb = gf::io::load_tum_rgb(seq, 0), depth = gf::io::load_tum_depth(seq, 0);
    ASSERT_TRUE(rgb.ok() && depth.ok()) << rc.set << ": " << rgb.message << depth.message;
    const gf::Frame out = g.run({{"rgb", gf::Packet::make(gf::RgbImage{rgb.mat}, 0)},
                                 {"depth", gf::Packet::make(gf::DepthImage{depth.mat}, 0)},
                                 {"camera", gf::Packet::make(seq.camera, 0)}},
                                0);
    const auto& cyl = out.output("cylinders").get<gf::PacketList>();
    Tally t;
    std::vector<Truth> truths;
    if (rc.cylinders < 0) {
      const auto truth = nlohmann::json::parse(std::ifstream(dir / "truth.json"));
      for (const auto& o : truth["frames"][0]["objects"])
        if (o["class"] == "cylinder" && o["colour"] == "red")
          truths.push_back({vec3(o["center_m"]), vec3(o["axis"]), o["radius_m"].get<double>(),
                            !o["touches_border"].get<bool>()});
      score(cyl, truths, t, rc.set);
    }
    nlohmann::json fits = nlohmann::json::array();
    bool radius_found = rc.radius_m <= 0;
    for (std::size_t k = 0; k < cyl.size(); ++k) {
      const auto& c = cyl.get<gf::Cylinder>(k);
      nlohmann::json f{{"radius_m", c.radius_m}, {"inlier_ratio", c.inlier_ratio}, {"arc_deg", c.arc_deg}};
      for (const auto& tr : truths) {
        const auto m = match_cylinder(c, tr.center, tr.axis, tr.radius);
        f["radius_err_mm"] = m.radius_err_m * 1e3;
        f["axis_err_deg"] = m.axis_err_deg;
        f["line_err_mm"] = m.line_err_m * 1e3;
      }
      radius_found = radius_found || std::abs(c.radius_m - rc.radius_m) <= 0.006;
      fits.push_back(f);
    }
    nlohmann::json rejected = nlohmann::json::array();
    for (const auto& r : out.output("rejected").get<gf::Rejections>().items) rejected.push_back(r.reason);
    // The overlay of what the graph reported, to look at: build/accuracy/real/<frame>.png.
    EXPECT_TRUE(write_overlay(rgb.mat, seq.camera, out, Eigen::Isometry3d::Identity(), "real", rc.set));
    const bool holds = rc.cylinders < 0 ? t.found == t.required && t.false_pos == 0
                                        : int(cyl.size()) == rc.cylinders && radius_found;
    report[rc.set] = {{"holds", holds}, {"open", rc.open}, {"cylinders", fits}, {"rejected", rejected}};
    if (rc.cylinders < 0) {
      report[rc.set]["required"] = t.required;
      report[rc.set]["found"] = t.found;
      report[rc.set]["false_cylinders"] = t.false_pos;
    }
    std::printf("  %-18s %s: %zu cylinder(s)%s%s\n", rc.set, holds ? "holds" : "does NOT hold", cyl.size(),
                *rc.open ? "; known open: " : "", rc.open);
    if (*rc.open) {
      if (holds) {
        ++open_now_holds;
        std::printf("  %-18s now holds: take it off the open list\n", rc.set);
      }
      continue;
    }
    ++asserted;
    EXPECT_TRUE(holds) << rc.set << ": " << report[rc.set].dump();
  }
  // The soup can of uois_image_0000 (the red half of its label is a band a sphere fits as well) is found
  // at its radius, whatever else the frame reports.
  gf::testing::write_results("find_cylinders_real", report);
  EXPECT_TRUE(report["uois_image_0000"]["cylinders"].is_array());
  bool can = false;
  for (const auto& f : report["uois_image_0000"]["cylinders"])
    can = can || std::abs(f["radius_m"].get<double>() - 0.0331) <= 0.006;
  EXPECT_TRUE(can) << "the soup can of uois_image_0000 is not found at 33.1 +- 6 mm";
  EXPECT_GE(asserted, 17);  // the seventeen that hold today
  EXPECT_EQ(open_now_holds, 0) << "a case on the open list holds now: update kReal";
}

// examples/graphs/green_cylinders.json (one JSON file, stages mapped over the blobs): the green cylinders
// of a scene with green and red cylinders, a green box and a green ball are found, and only they.
TEST(FindCylinders, GreenExampleFindsGreenCylindersOnly) {
  gf::Graph g = gf::testing::load_graph("examples/graphs/green_cylinders.json");
  std::mt19937 rng(12);
  Tally t;
  for (int i = 0; i < 10; ++i) {
    gf::sim::World w = gf::testing::red_clutter(rng, 3, 1, 1);
    for (std::size_t k = 0; k < w.objects.size(); ++k)
      if (k != 2) w.objects[k].color = {w.objects[k].color[1], w.objects[k].color[0], w.objects[k].color[2]};
    gf::sim::Simulator sim(w, 70 + unsigned(i));
    const gf::sim::Frame f = sim.render(gf::testing::random_clutter_view(rng), 1'000'000'000);
    const gf::Frame out = g.run(gf::testing::graph_inputs(f, sim.camera()), f.rgb_ts_ns);
    auto truth = truths(w, f, Eigen::Isometry3d::Identity(), nullptr);
    truth.erase(truth.begin() + 2);  // the red cylinder is not looked for: a find would be a false one
    score(out.output("cylinders").get<gf::PacketList>(), truth, t, "green scene " + std::to_string(i));
  }
  std::printf("green_cylinders: %d/%d found, %d false\n", t.found, t.required, t.false_pos);
  EXPECT_GE(t.required, 12);
  EXPECT_EQ(t.found, t.required);
  EXPECT_LE(t.false_pos, 8);
}

// A real TUM frame (tests/data/o3d_tum_frame, Kinect v1, CC BY 4.0): none of its red things (a toy
// plane, a striped board, a dark-red chair) is a cylinder, and each red candidate is refused with a reason.
// The overlay of the red and green searches is written to build/accuracy/find_cylinders_o3d_tum.png (the
// README's picture, docs/find_cylinders_o3d_tum.png).
TEST(FindCylinders, RealTumFrameHasNoRedCylinder) {
  const std::string dir = GF_TEST_DATA "/o3d_tum_frame/";
  const auto rgb = gf::io::load_rgb_png(dir + "TUM_color.png");
  const auto depth = gf::io::load_depth_png(dir + "TUM_depth.png", 5000);
  ASSERT_TRUE(rgb.ok() && depth.ok()) << rgb.message << depth.message;
  const gf::Camera cam;  // TUM's generic intrinsics
  const std::map<std::string, gf::Packet> in{{"rgb", gf::Packet::make(gf::RgbImage{rgb.mat}, 0)},
                                             {"depth", gf::Packet::make(gf::DepthImage{depth.mat}, 0)},
                                             {"camera", gf::Packet::make(cam, 0)}};
  gf::Graph red = gf::testing::load_graph("graphs/find_cylinders.json");
  gf::Graph green = gf::testing::load_graph("examples/graphs/green_cylinders.json");
  const gf::Frame r = red.run(in, 0), g = green.run(in, 0);
  const auto& rc = r.output("cylinders").get<gf::PacketList>();
  const auto& rej = r.output("rejected").get<gf::Rejections>();
  for (const auto& x : rej.items)
    std::printf("  red candidate %d at (%.0f, %.0f): %s\n", x.index, x.center_px.x, x.center_px.y,
                x.reason.c_str());
  EXPECT_EQ(rc.size(), 0u);
  EXPECT_GE(rej.items.size(), 1u);
  for (const auto& x : rej.items) EXPECT_FALSE(x.reason.empty());
  // The overlay: accepted cylinders of both searches, every refusal of both.
  std::vector<gf::Cylinder> all;
  gf::Rejections refused = rej;
  const auto& gc = g.output("cylinders").get<gf::PacketList>();
  for (std::size_t k = 0; k < gc.size(); ++k) {
    const auto& c = gc.get<gf::Cylinder>(k);
    all.push_back(c);
    std::printf("  green cylinder: r %.4f m, L %.3f m, axis (%.2f %.2f %.2f), inlier ratio %.2f\n",
                c.radius_m, c.length_m, c.axis.x(), c.axis.y(), c.axis.z(), c.inlier_ratio);
  }
  for (const auto& x : g.output("rejected").get<gf::Rejections>().items) refused.items.push_back(x);
  gf::io::OverlayScene s;
  s.camera = &cam;
  s.cylinders = &all;
  s.rejected = &refused;
  cv::Mat bgr;
  cv::cvtColor(gf::io::draw_overlay(rgb.mat, s), bgr, cv::COLOR_RGB2BGR);
  fs::create_directories(fs::path(GF_BINARY_DIR) / "accuracy");
  EXPECT_TRUE(cv::imwrite(GF_BINARY_DIR "/accuracy/find_cylinders_o3d_tum.png", bgr));
}

// A red can for the touching scenes.
static gf::sim::Object red_can(const char* id, double radius, double length, bool standing) {
  gf::sim::Object can;
  can.id = id;
  can.shape = gf::sim::Shape::Cylinder;
  can.color = {190, 22, 22};
  can.radius = radius;
  can.length = length;
  can.standing = standing;
  return can;
}

// A red box resting on the floor at `xy`.
static gf::sim::Object red_box(const std::string& id, const Eigen::Vector3d& size, double yaw_deg,
                               const Eigen::Vector2d& xy) {
  gf::sim::Object box;
  box.id = id;
  box.shape = gf::sim::Shape::Box;
  box.color = {200, 25, 25};
  box.size = size;
  box.yaw_deg = yaw_deg;
  box.position = {xy.x(), xy.y(), size.z() / 2};
  return box;
}

// A red ball resting on the floor at `xy`.
static gf::sim::Object red_ball(const std::string& id, double radius, const Eigen::Vector2d& xy,
                                gf::sim::Color color = {200, 30, 25}) {
  gf::sim::Object ball;
  ball.id = id;
  ball.shape = gf::sim::Shape::Sphere;
  ball.color = color;
  ball.radius = radius;
  ball.position = {xy.x(), xy.y(), radius};
  return ball;
}

// A generated scene's name in printouts, overlays and GF_DUMP_DIR: <what>_seed<seed>_<i>_standing|_lying.
static std::string scene_name(const char* what, unsigned seed, int i, bool standing) {
  return std::string(what) + "_seed" + std::to_string(seed) + "_" + std::to_string(i) +
         (standing ? "_standing" : "_lying");
}

// A suite of generated scenes over seeds. With the environment variable `env` set to n, seed n alone with
// its refusals and overlays printed (true: the caller returns); else the seeds summed, each printed.
template <class Run>
static bool seed_from_env(const char* env, const char* name, Run run) {
  const char* v = std::getenv(env);
  if (!v) return false;
  const Tally t = run(unsigned(std::atoi(v)), true);
  std::printf("%s (seed %s): %d/%d found, %d false\n", name, v, t.found, t.required, t.false_pos);
  return true;
}
template <class Run>
static Tally over_seeds(std::initializer_list<unsigned> seeds, const char* name, Run run) {
  Tally sum;
  for (unsigned seed : seeds) {
    const Tally t = run(seed, false);
    std::printf("%s (seed %u): %d/%d found, %d false\n", name, seed, t.found, t.required, t.false_pos);
    sum.found += t.found, sum.required += t.required, sum.false_pos += t.false_pos;
  }
  std::printf("%s: %d/%d found, %d false\n", name, sum.found, sum.required, sum.false_pos);
  return sum;
}

// A suite's figures against its bounds: at least `required` cylinders in full view, at least `found` of
// them found, at most `false_pos` other things reported as cylinders.
static void expect_figures(const Tally& t, int required, int found, int false_pos) {
  EXPECT_GE(t.required, required);
  EXPECT_GE(t.found, found);
  EXPECT_LE(t.false_pos, false_pos);
}

// One simulated scene through find_cylinders from a random viewpoint (raised by lift_m), scored into `t`;
// with `print`, its
// overlay (build/accuracy/touch/<name>.png) and every refusal (with `overlay`, the overlay alone), and with
// GF_DUMP_DIR=dir also its frame as a TUM folder dir/<name> (camera.json, rgb, depth, pose), to run
// `graspflow run
// --stream` on it. Returns the graph's outputs.
static gf::Frame run_scene(gf::Graph& g, const gf::sim::World& w, unsigned sim_seed, std::mt19937& rng,
                           const std::string& name, bool print, Tally& t, bool overlay = false,
                           double lift_m = 0) {
  gf::sim::Simulator sim(w, sim_seed);
  Eigen::Isometry3d view = gf::testing::random_clutter_view(rng);
  view.pretranslate(Eigen::Vector3d(0, 0, lift_m));  // the scene on a table of that height
  const gf::sim::Frame f = sim.render(view, 1'000'000'000);
  gf::Frame out = g.run(gf::testing::graph_inputs(f, sim.camera()), f.rgb_ts_ns);
  score(out.output("cylinders").get<gf::PacketList>(), truths(w, f, Eigen::Isometry3d::Identity(), nullptr),
        t, name, f.T_world_camera.translation());
  if (!print && !overlay) return out;
  if (const char* d = std::getenv("GF_DUMP_DIR")) {
    gf::io::TumWriter tw(std::string(d) + "/" + name, sim.camera());
    tw.write_rgb(f.rgb_ts_ns, f.rgb);
    tw.write_depth(f.rgb_ts_ns, f.depth);
    tw.write_pose(f.rgb_ts_ns, f.T_world_camera);
    tw.close();
  }
  write_overlay(f.rgb, sim.camera(), out, f.T_world_camera.inverse(), "touch", name);
  if (print)
    for (const auto& r : out.output("rejected").get<gf::Rejections>().items)
      std::printf("   %s: %s\n", name.c_str(), r.reason.c_str());
  return out;
}

// A red can touching a red box (1 mm apart: one red region, no depth jump between them where they meet),
// standing (60 %) or lying along the box's face, 30 scenes from random viewpoints with Kinect noise.
static Tally cans_touching_red_boxes(unsigned seed, bool print) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> yaw(-180, 180), rad(0.025, 0.045), len(0.08, 0.16), side(0.08, 0.16),
      coin(0, 1);
  Tally t;
  for (int i = 0; i < 30; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    const Eigen::Vector3d size{side(rng), side(rng), side(rng) * 1.5};  // braces: drawn in this order
    const gf::sim::Object box = red_box("box", size, yaw(rng), {0, 0});
    const double radius = rad(rng), length = len(rng);
    gf::sim::Object can = red_can("can", radius, length, coin(rng) < 0.6);
    const double y = box.yaw_deg * 3.14159265358979 / 180;
    const Eigen::Vector3d ax(std::cos(y), std::sin(y), 0);
    const Eigen::Vector3d c = (box.size.x() / 2 + can.radius + 0.001) * ax;  // against the +x face
    can.yaw_deg = box.yaw_deg + 90;                                          // lying: along that face
    can.position = {c.x(), c.y(), can.standing ? can.length / 2 : can.radius};
    w.objects = {box, can};
    run_scene(g, w, 70 + unsigned(i), rng, scene_name("touch", seed, i, can.standing), print, t);
  }
  return t;
}

// Nine seeds of 30 scenes (168 cans in full view). Before cylinder_ransac took faces out (max_faces 0):
// 65 found, 3 false (wrong fits of touching cans, at 23.8, 73.1 and 25.3 mm). With max_faces 3: 129 found,
// 4 false (those three and a 43.7 mm fit to what one face left of a box). With the inlier extent parted at
// gaps and the first fit refined again on what the faces leave: 132 found, the same 4 false (15 seeds
// nobody scored while building, 100-1500: 211 -> 215 of 290 found, 6 false before and after; with a
// second fit per region, 216 found, 7 false: a box's top and front beside a can fitted as a second
// cylinder of 47 mm, its arc at min_arc_deg, its share mostly the top counted as a lid). Most cans
// still missed are hidden behind their box but for a strip (the visible arc under min_arc_deg). With
// outline_fit: 133 found, 3 false; on the 15 seeds, 219 found, 2 false (3 measured again in session 14).
// With a plane's normal turn sloped over its 5-95 % extent only (far points on the plane set it before):
// 135 found, 3 false; on the 15 seeds 223, 3 false (221 before). With depth_grow (axis and radius from the
// whole wall in depth): 136 found, 2 false; on the 15 seeds 223, 3 false. With silhouette_check: 136
// found, 0 false (the 73.1 mm fit seen through at 43 % of its silhouette, the 43.7 mm one through its
// middle); on the 15 seeds the same 223, 3 false. With faces taken out after a radius refusal too (a fit
// through a can and its box, 137 mm: seed 1, scene 4): 137 found, 0 false; on the 15 seeds 224, 3 false;
// seeds 3001-3005 80 of 97 (79). Open:
// nothing else may be reported as a cylinder; the bounds hold today's figures so that neither gets worse.
// GF_TOUCH_SEED=n runs one other seed's 30 scenes, prints every refusal and writes each scene's overlay
// to build/accuracy/touch/.
TEST(FindCylinders, CansTouchingRedBoxes) {
  if (seed_from_env("GF_TOUCH_SEED", "touching", cans_touching_red_boxes)) return;
  const Tally t =
      over_seeds({31, 4242, 977, 1, 2, 3, 4, 5, 6}, "cans touching red boxes", cans_touching_red_boxes);
  // Found: 65 before faces were taken out, 129 before the gap-parted extent, 132 before outline_fit (4
  // false before), 133 before the trimmed normal turn, 135/3 before depth_grow, 2 false before
  // silhouette_check. With concave_cut (session 20): 142 found (137 before) and 1 false, a red box's face
  // parted from its can and fitted at 81.7 mm with a 60 deg arc (seed 3, scene 19: the small-box weakness).
  expect_figures(t, 150, 142, 1);
}

// Every candidate is considered, however many red things a frame holds: 20 scenes of one small red can
// (radius 22-28 mm, 70-90 mm long, standing or lying) among 30 red boxes of 5-9 cm scattered around it on
// the floor (none within 8 cm of the can or touching another), from random viewpoints. The can is smaller
// than most boxes, so with blob_detect keeping the 16 largest it was often never a candidate. Every can in
// full view must be found, and no blob dropped (blobs.dropped). Measured (session 16): 15 of 15 cans found,
// every scene holding more than 16 blobs (25-31), none dropped. Open: 8 of the 600 boxes are reported as
// cylinders (radius 30-51 mm, arc 60-100 deg, share 0.54-0.59): a 5-9 cm box seen 1.0-1.6 m away shows two
// faces that a quarter cylinder through them fits within the Kinect noise there (2-3 mm), and its normals
// (over 8 mm) are too noisy to show the faces flat. Neither a two-plane fit of the inliers (real cans'
// narrow arcs fit two planes as well: ratio 0.84-1.40 on YCB-Video) nor the structure of the residuals
// across the arc (real depth's biases structure them more than the boxes') tells them apart. The bound
// holds today's figure so that it does not get worse.
TEST(FindCylinders, ASmallCanAmongThirtyRedBoxesIsACandidate) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(808);
  std::uniform_real_distribution<double> U(0, 1);
  Tally t;
  int scenes_over_16 = 0, dropped = 0;
  for (int i = 0; i < 20; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    gf::sim::Object can = red_can("can", 0.022 + 0.006 * U(rng), 0.07 + 0.02 * U(rng), U(rng) < 0.6);
    can.yaw_deg = 360 * U(rng);
    can.position = {0, 0, can.standing ? can.length / 2 : can.radius};
    w.objects.push_back(can);
    std::vector<Eigen::Vector2d> placed;
    while (placed.size() < 30) {
      const double a = 2 * 3.14159265358979 * U(rng), d = 0.12 + 0.45 * U(rng);
      const Eigen::Vector2d p(d * std::cos(a), d * std::sin(a));
      bool clear = true;
      for (const auto& q : placed) clear = clear && (p - q).norm() > 0.14;
      if (!clear) continue;
      placed.push_back(p);
      const Eigen::Vector3d size{0.05 + 0.04 * U(rng), 0.05 + 0.04 * U(rng), 0.05 + 0.04 * U(rng)};
      w.objects.push_back(red_box("box" + std::to_string(placed.size()), size, 360 * U(rng), p));
    }
    const gf::Frame out =
        run_scene(g, w, 900 + unsigned(i), rng, "many_boxes_" + std::to_string(i), false, t, true);
    const auto& blobs = out.output("blobs").get<gf::Blobs>();
    scenes_over_16 += blobs.items.size() > 16;
    dropped += blobs.dropped;
  }
  std::printf(
      "a small can among 30 red boxes: %d/%d found, %d false; %d of 20 scenes hold more than 16 blobs, "
      "%d blobs dropped\n",
      t.found, t.required, t.false_pos, scenes_over_16, dropped);
  EXPECT_GE(t.required, 10);
  EXPECT_GE(scenes_over_16, 5);  // the test reaches past the old cap
  EXPECT_EQ(dropped, 0);
  EXPECT_EQ(t.found, t.required);
  // 8 before concave_cut parted boxes touching boxes, 9 after it; 1 since the two-faces test (session 21).
  EXPECT_LE(t.false_pos, 1);
}

// A red spheroid of 25-45 mm radius, its position left to the caller: drawn out and lying on its side (a
// pepper, a plum, a mango: length 2.3-3.6 radii, 40 %), squashed and standing (an apple, a tomato: 1.4-1.85
// radii, 35 %), or drawn out and standing (a pear, an egg: 2.3-3.2 radii); `standing` forces it upright.
static gf::sim::Object red_fruit(const std::string& id, std::mt19937& rng, bool standing) {
  std::uniform_real_distribution<double> U(0, 1);
  gf::sim::Object f;
  f.id = id;
  f.shape = gf::sim::Shape::Ellipsoid;
  f.color = {int(170 + 45 * U(rng)), int(15 + 25 * U(rng)), int(15 + 20 * U(rng))};
  f.radius = 0.025 + 0.02 * U(rng);
  const double kind = U(rng);
  f.standing = kind >= 0.4 || standing;
  f.length = f.radius * (kind < 0.4    ? 2.3 + 1.3 * U(rng)
                         : kind < 0.75 ? 1.4 + 0.45 * U(rng)
                                       : 2.3 + 0.9 * U(rng));
  f.yaw_deg = 360 * U(rng);
  return f;
}

// Red fruit around a red can: 30 scenes from random viewpoints with Kinect noise, each a can (standing or
// lying, 25-45 mm) among five red spheroids apart from it and from each other: drawn out and lying on their
// side (a pepper, a plum, a mango: length 2.3-3.6 radii), squashed and standing (an apple, a tomato: 1.4-1.85
// radii), or drawn out and standing (a pear, an egg). A spheroid's cross-section is a circle, so a band of
// it fits a cylinder; its radius changes along the axis. The can must be found and no fruit reported.
// Measured (three seeds, 450 fruit): before cylinder_ransac compared a curved profile (`profile_ratio`)
// 78/78 cans found and 39 fruit reported as cylinders (drawn-out ones lying or standing, squashed ones
// standing: the sphere test refuses only what a sphere explains, the taper test sees the middle of the band);
// with it 78/78 and 3 (squashed fruit seen at 1.3-1.5 m, 60-130 points, whose cylinder fit is 5 mm off the
// radius: the profile about that axis gains little); with the short band that a sphere explains as well
// refused by depth_grow unless its wall goes on in depth (Cylinder::sphere_band_m), 0. With one fruit
// standing 1 mm from the can (seeds 51-53; GF_FRUIT_TOUCH=1 with GF_FRUIT_SEED=n): 72/76 cans found with
// and without either test (the four missed are refused for other reasons), fruit reported 36 before, 4
// with the profile, 2 with both. The bounds hold today's figures.
// GF_FRUIT_SEED=n runs one other seed, prints every refusal and writes each scene's overlay to
// build/accuracy/touch/.
static Tally red_fruit_around_a_can(unsigned seed, bool print, bool touching = false) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Tally t;
  for (int i = 0; i < 30; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    gf::sim::Object can = red_can("can", 0.025 + 0.02 * U(rng), 0.08 + 0.08 * U(rng), U(rng) < 0.5);
    can.yaw_deg = 360 * U(rng);
    can.position = {0, 0, can.standing ? can.length / 2 : can.radius};
    w.objects.push_back(can);
    std::vector<std::pair<Eigen::Vector2d, double>> placed{
        {{0, 0}, 0.5 * std::max(can.length, 2 * can.radius)}};
    while (w.objects.size() < 6) {
      const bool against = touching && w.objects.size() == 1;  // the first fruit touches the can
      gf::sim::Object f = red_fruit("fruit" + std::to_string(w.objects.size()), rng, against);
      const double extent = 0.5 * std::max(f.length, 2 * f.radius);
      double a = 2 * 3.14159265358979 * U(rng), d = 0.1 + 0.2 * U(rng);
      if (against) {  // beside the can, 1 mm from it (across a lying can's axis)
        d = can.radius + f.radius + 0.001;
        if (!can.standing) a = (can.yaw_deg + (U(rng) < 0.5 ? 90 : -90)) * 3.14159265358979 / 180;
      }
      const Eigen::Vector2d p(d * std::cos(a), d * std::sin(a));
      bool clear = true;
      for (const auto& [q, e] : placed) clear = clear && (against || (p - q).norm() > extent + e + 0.02);
      if (!clear) continue;
      placed.push_back({p, extent});
      f.position = {p.x(), p.y(), f.standing ? f.length / 2 : f.radius};
      w.objects.push_back(f);
      if (print)
        std::printf("    fruit_seed%u_%d %s: %s r %.4f L/2r %.2f at (%.3f %.3f %.3f)\n", seed, i,
                    f.id.c_str(), f.standing ? "standing" : "lying", f.radius, f.length / (2 * f.radius),
                    f.position.x(), f.position.y(), f.position.z());
    }
    run_scene(g, w, 400 + unsigned(i), rng, "fruit_seed" + std::to_string(seed) + "_" + std::to_string(i),
              print, t);
  }
  return t;
}

// A jar's top on `body` (a can whose base is at `base`, its axis `ax`): a red rounded shoulder rising `rise`
// above the body (the top half of a squashed spheroid of the body's radius) and a gold cap on it.
static std::pair<gf::sim::Object, gf::sim::Object> jar_top(const gf::sim::Object& body,
                                                           const Eigen::Vector3d& base,
                                                           const Eigen::Vector3d& ax, double rise) {
  gf::sim::Object shoulder = body;
  shoulder.id = body.id + "_shoulder";
  shoulder.shape = gf::sim::Shape::Ellipsoid;
  shoulder.length = 2 * rise;
  shoulder.position = base + (body.length - 0.001) * ax;  // its lower half inside the body
  gf::sim::Object cap = shoulder;
  cap.id = body.id + "_cap";
  cap.color = {200, 170, 60};
  cap.radius = 0.6 * body.radius;
  cap.length = 0.5 * body.radius;
  cap.position = base + (body.length + 0.9 * rise) * ax;
  return {shoulder, cap};
}

// A red jar: a cylindrical body, a rounded shoulder (the top half of a squashed spheroid of the body's
// radius) and a gold cap on it, standing or lying, among a red box and a red ball, 30 scenes per seed from
// random viewpoints. The body must be found: its shoulder is the same colour and curls in above it.
// Measured (seeds 61-63, 70 jars in full view): 69 found and 1 false (a ball) without the curved-profile
// test, 68 and 0 with it. The jar it refuses is seen from above, mostly shoulder: a curved profile explains
// 71 % of the points, the cylinder with its lids 59 %. Open. (Requiring the band itself to be curved as
// well, the quadratic's rms on the cylinder's inliers against the cylinder's, would keep that jar, 0.88,
// but refused fruit measure 0.46-0.93 on it: not taken.) The bounds hold today's figures.
static Tally red_jars(unsigned seed, bool print) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Tally t;
  for (int i = 0; i < 30; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    gf::sim::Object body = red_can("jar", 0.025 + 0.02 * U(rng), 0.07 + 0.08 * U(rng), U(rng) < 0.6);
    body.yaw_deg = 360 * U(rng);
    const double y = body.yaw_deg * 3.14159265358979 / 180;
    const Eigen::Vector3d ax =
        body.standing ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(std::cos(y), std::sin(y), 0);
    const Eigen::Vector3d base = body.standing ? Eigen::Vector3d(0, 0, 0)
                                               : Eigen::Vector3d(0, 0, body.radius) - 0.5 * body.length * ax;
    body.position = base + 0.5 * body.length * ax;
    const double rise = body.radius * (0.3 + 0.4 * U(rng));  // the shoulder's height above the body
    const auto [shoulder, cap] = jar_top(body, base, ax, rise);
    const Eigen::Vector3d size{0.06 + 0.04 * U(rng), 0.06 + 0.04 * U(rng), 0.06 + 0.06 * U(rng)};
    const double box_yaw = 360 * U(rng), a = 2 * 3.14159265358979 * U(rng);
    const gf::sim::Object box = red_box("box", size, box_yaw, {0.25 * std::cos(a), 0.25 * std::sin(a)});
    const gf::sim::Object ball =
        red_ball("ball", 0.03 + 0.015 * U(rng), {-0.25 * std::cos(a), -0.25 * std::sin(a)});
    w.objects = {body, shoulder, cap, box, ball};
    run_scene(g, w, 600 + unsigned(i), rng, scene_name("jar", seed, i, body.standing), print, t);
  }
  return t;
}

TEST(FindCylinders, RedJarsWithARoundedShoulder) {
  if (seed_from_env("GF_JAR_SEED", "red jars", red_jars)) return;
  const Tally t = over_seeds({61, 62, 63}, "red jars", red_jars);
  expect_figures(t, 50, 68, 0);
}

TEST(FindCylinders, RedFruitIsNotACylinder) {
  const bool touch_env = std::getenv("GF_FRUIT_TOUCH") != nullptr;
  if (seed_from_env("GF_FRUIT_SEED", "red fruit", [&](unsigned seed, bool print) {
        return red_fruit_around_a_can(seed, print, touch_env);
      }))
    return;
  struct Case {
    const char* name;
    bool touching;
    std::initializer_list<unsigned> seeds;
    int found, false_pos;  // today's figures: neither may get worse
  };
  const Case cases[] = {{"red fruit around a can", false, {41, 42, 43}, 78, 0},
                        // 72 found before concave_cut (session 20); 2 false before max_wall_tilt (session 21)
                        {"red fruit around a can, one fruit touching it", true, {51, 52, 53}, 76, 1}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Tally t = over_seeds(c.seeds, c.name, [&](unsigned seed, bool print) {
      return red_fruit_around_a_can(seed, print, c.touching);
    });
    expect_figures(t, 50, c.found, c.false_pos);
  }
}

// The shipped example: a standing can among red fruit and a ball (examples/worlds/red_fruit.json), seen
// along examples/worlds/red_fruit_path.json (an arc 1.06 m from the can, 49 deg above the floor), as the
// README runs it: the can in every frame, nothing else.
TEST(FindCylinders, ExampleRedFruitWorldFindsTheCanOnly) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  const gf::sim::World w = gf::sim::load_world(GF_SOURCE_DIR "/examples/worlds/red_fruit.json");
  const gf::sim::CameraPath path =
      gf::sim::CameraPath::load(GF_SOURCE_DIR "/examples/worlds/red_fruit_path.json");
  gf::sim::Simulator sim(w, 5);
  Tally t;
  for (int k = 0; k <= 10; ++k) {
    const double ts = 0.3 * k;
    const gf::sim::Frame f = sim.render(path.at(ts), int64_t(ts * 1e9));
    const gf::Frame out = g.run(gf::testing::graph_inputs(f, sim.camera()), f.rgb_ts_ns);
    score(out.output("cylinders").get<gf::PacketList>(), truths(w, f, Eigen::Isometry3d::Identity(), nullptr),
          t, "red_fruit_t" + std::to_string(k));
  }
  std::printf("examples/worlds/red_fruit.json: %d/%d found, %d false\n", t.found, t.required, t.false_pos);
  EXPECT_EQ(t.required, 11);
  EXPECT_EQ(t.found, 11);
  EXPECT_EQ(t.false_pos, 0);
}

// Two red objects touching (1 mm apart) side by side, 30 scenes from random viewpoints per seed: two cans
// standing, two cans lying (parallel), a standing can and a red ball, a lying can and a ball. Each can in
// full view must be found and the ball never reported. Measured (three seeds, 90 scenes each):
//   - cans standing side by side: 86/108 found, 0 false; lying: 170/179 found, 2 false. Two cans that
//     make one red region gave one fit before cylinder_ransac fitted what the first leaves
//     (max_cylinders 2): 56 and 111 found, 1 false; 78 and 148 with the second fit only after a first that
//     holds (not also after one refused for its share alone, which the pair explains). Open: the rest;
//   - a can and a ball: 145/147 found. The ball, part-hidden by the can, was reported as a cylinder in 16
//     of 180 scenes while the sphere test needed the normals to tilt at least half as fast as on a sphere
//     (a part-hidden ball's tilt measures 0.2-0.5); with a sphere that explains 1.2 x the cylinder's points
//     0.2 suffices: 7 of 180 (can label bands: sphere/cylinder at most 1.05 on 30 simulated, 1.04 on the
//     real uois soup can). With a band shorter than a sphere can be told from (the longest a sphere of 1.4
//     radii holds within the distance threshold) that a sphere explains as well refused by depth_grow
//     unless the wall goes on in depth past it (a can's label band; a ball curls away): 0 of 180, the
//     cans unchanged; on seeds 21-24, 777, 4040 and 55555 14 -> 5 false, no can lost.
// GF_PAIR_SEED=n runs one other seed, prints every refusal and writes each scene's overlay to
// build/accuracy/touch/.
enum class Pair { StandingCans, LyingCans, StandingCanAndBall, LyingCanAndBall };
// With `one_height`, two standing cans are as tall as each other within 4 mm: their lids lie in one plane
// within the fit's distance threshold.
static Tally touching_pairs(unsigned seed, Pair kind, bool print, bool one_height = false) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> yaw(-180, 180), rad(0.025, 0.045), len(0.08, 0.16);
  const bool standing = kind == Pair::StandingCans || kind == Pair::StandingCanAndBall;
  const bool ball = kind == Pair::StandingCanAndBall || kind == Pair::LyingCanAndBall;
  Tally t;
  for (int i = 0; i < 30; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    const double y = yaw(rng);
    const Eigen::Vector3d side(std::cos(y * 3.14159265358979 / 180), std::sin(y * 3.14159265358979 / 180), 0);
    const double radius = rad(rng), length = len(rng);
    gf::sim::Object a = red_can("a", radius, length, standing);
    a.yaw_deg = y + 90;  // lying: across `side`, so that two lying cans lie parallel
    a.position = {0, 0, standing ? a.length / 2 : a.radius};
    gf::sim::Object b = a;
    b.id = "b";
    b.radius = rad(rng);
    if (ball) {
      b.shape = gf::sim::Shape::Sphere;
      b.color = {200, 30, 25};
    } else {
      b.length =
          one_height ? a.length + 0.004 * (2 * std::generate_canonical<double, 32>(rng) - 1) : len(rng);
      b.color = {195, 25, 20};
    }
    const Eigen::Vector3d c = (a.radius + b.radius + 0.001) * side;
    b.position = {c.x(), c.y(), ball ? b.radius : (standing ? b.length / 2 : b.radius)};
    w.objects = {a, b};
    run_scene(g, w, 170 + unsigned(i), rng,
              "pair" + std::to_string(int(kind)) + "_seed" + std::to_string(seed) + "_" + std::to_string(i),
              print, t);
  }
  return t;
}

TEST(FindCylinders, CansTouchingCansAndBalls) {
  const char* names[] = {"cans standing side by side", "cans lying side by side", "a standing can and a ball",
                         "a lying can and a ball"};
  struct Bound {
    int found, false_pos;  // today's figures: neither may get worse
  };
  // Balls {2, 5} before session 17; pairs {87, 0} and {170, 2} before concave_cut (session 20).
  const Bound bounds[] = {{93, 0}, {174, 1}, {57, 0}, {90, 0}};
  const char* env = std::getenv("GF_PAIR_SEED");
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(names[k]);
    if (env) {
      const Tally t = touching_pairs(unsigned(std::atoi(env)), Pair(k), true);
      std::printf("%s (seed %s): %d/%d found, %d false\n", names[k], env, t.found, t.required, t.false_pos);
      continue;
    }
    int found = 0, required = 0, false_pos = 0;
    for (unsigned seed : {11u, 12u, 13u}) {
      const Tally t = touching_pairs(seed, Pair(k), false);
      found += t.found, required += t.required, false_pos += t.false_pos;
    }
    std::printf("%s: %d/%d found, %d false\n", names[k], found, required, false_pos);
    EXPECT_GE(required, 50);
    EXPECT_GE(found, bounds[k].found);
    EXPECT_LE(false_pos, bounds[k].false_pos);
  }
}

// Two cans of one height standing together (lids within 4 mm: one plane to the search for flat faces),
// 30 scenes per seed from random viewpoints. Their region's first fit is refused for flat faces (the
// lids), the search takes both lids out as one face, and each wall alone holds less than min_inlier_ratio
// of what the face left. Seeds 31-33: 76/106 found before side_by_side was also sought there, 78/106 after
// (0 false either way); on MixedRedTabletops 8801-8840 1706 -> 1712 of 1765. Most of the cans still missed
// stand behind the other, their wall hidden but for a sliver (open). GF_PAIR_SEED=n runs one other seed
// with its refusals and overlays.
TEST(FindCylinders, TwoCansOfOneHeightStandingTogether) {
  if (seed_from_env("GF_PAIR_SEED", "cans of one height standing together", [](unsigned s, bool print) {
        return touching_pairs(s, Pair::StandingCans, print, true);
      }))
    return;
  const Tally t =
      over_seeds({31u, 32u, 33u}, "cans of one height standing together",
                 [](unsigned s, bool print) { return touching_pairs(s, Pair::StandingCans, print, true); });
  expect_figures(t, 100, 78, 0);
}

static std::string vec_mm(const Eigen::Vector3d& v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.0fx%.0fx%.0f mm", v.x() * 1e3, v.y() * 1e3, v.z() * 1e3);
  return b;
}

// Everything at once, as a real red tabletop holds it: one or two cans (20-45 mm, standing or lying),
// sometimes a jar with its rounded shoulder, one to three red boxes, one to three red fruit and sometimes a
// ball, scattered over a 0.6 m square; each object after the first lies against one already placed (1-10
// mm apart: one red region) three times in ten, else at least 3 cm from all. 30 scenes per seed from
// random viewpoints with Kinect noise. Every can and jar body in full view must be found and nothing else
// reported. Measured (session 18, seeds 81-83, 90 scenes): 146/152 found, 6 false: four boxes of 5-11 cm
// seen 1.1-1.4 m away, one face and the top or two faces that a cylinder fits within the noise there (as
// in ASmallCanAmongThirtyRedBoxesIsACandidate; one of them, a 42 mm face seen head-on, fits 45 mm in depth
// and 22 mm on its outline, both within the noise), a drawn-out fruit lying (about 100 points: the curved
// profile explains 1.13 x the cylinder's, under profile_ratio), and a jar touching a box fitted off its
// axis. Most cans missed touch a box (see CansTouchingRedBoxes). On seeds nobody looked at while building,
// 84-86 and 7101-7104: 120/128 with 3 false and 158/162 with 5. The bounds hold today's figures.
// GF_MIX_SEED=n runs one other seed, prints every refusal and writes each scene's overlay to
// build/accuracy/touch/.
static Tally mixed_tabletops(unsigned seed, bool print) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Tally t;
  for (int i = 0; i < 30; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    // The footprints placed so far (yawed boxes; a jar's spans its shoulder and cap).
    struct Placed {
      Eigen::Vector3d c, h;
      double yaw;
    };
    std::vector<Placed> placed;
    // Puts `o` (its height set, its footprint centred on its position) on the table; false when no place
    // is found in 200 tries.
    auto place = [&](gf::sim::Object& o) {
      double yaw = 0;
      const Eigen::Vector3d h = gf::sim::object_half_extents(o, &yaw);
      const double z = o.position.z();
      auto gap = [&](const Eigen::Vector2d& p, std::size_t skip) {
        double d = 1e9;
        for (std::size_t k = 0; k < placed.size(); ++k)
          if (k != skip)
            d = std::min(d, gf::sim::yawed_box_distance({p.x(), p.y(), z}, h, yaw, placed[k].c, placed[k].h,
                                                        placed[k].yaw));
        return d;
      };
      const bool against = !placed.empty() && U(rng) < 0.3;
      if (print && against) std::printf("    %s against the one placed before\n", o.id.c_str());
      for (int tries = 0; tries < 200; ++tries) {
        Eigen::Vector2d p(0.6 * U(rng) - 0.3, 0.6 * U(rng) - 0.3);
        if (against) {  // from the neighbour's centre outwards until 1 mm clear of it
          const std::size_t k = std::min(placed.size() - 1, std::size_t(U(rng) * placed.size()));
          const double a = 2 * 3.14159265358979 * U(rng);
          const Eigen::Vector2d q = placed[k].c.head<2>(), dir(std::cos(a), std::sin(a));
          double lo = 0, hi = 0.5;
          for (int it = 0; it < 30; ++it) {
            const double mid = 0.5 * (lo + hi);
            const Eigen::Vector3d pc(q.x() + mid * dir.x(), q.y() + mid * dir.y(), z);
            (gf::sim::yawed_box_distance(pc, h, yaw, placed[k].c, placed[k].h, placed[k].yaw) < 0.001 ? lo
                                                                                                      : hi) =
                mid;
          }
          p = q + hi * dir;
          if (gap(p, k) < 0.03) continue;
        } else if (gap(p, placed.size()) < 0.03) {
          continue;
        }
        o.position.x() = p.x(), o.position.y() = p.y();
        placed.push_back({o.position, h, yaw});
        return true;
      }
      return false;
    };
    auto can_like = [&](const char* id) {
      gf::sim::Object c = red_can(id, 0.02 + 0.025 * U(rng), 0.07 + 0.11 * U(rng), U(rng) < 0.55);
      c.color = {int(170 + 50 * U(rng)), int(15 + 20 * U(rng)), int(15 + 20 * U(rng))};
      c.yaw_deg = 360 * U(rng);
      c.position.z() = c.standing ? c.length / 2 : c.radius;
      return c;
    };
    const int cans = 1 + (U(rng) < 0.5), boxes = 1 + int(3 * U(rng)) % 3, fruit = 1 + int(3 * U(rng)) % 3;
    const bool jar = U(rng) < 0.35, ball = U(rng) < 0.5;
    for (int k = 0; k < cans; ++k) {
      gf::sim::Object c = can_like(k ? "can1" : "can0");
      if (place(c)) w.objects.push_back(c);
    }
    if (jar) {
      gf::sim::Object body = can_like("jar");
      const double rise = body.radius * (0.3 + 0.4 * U(rng));
      const Eigen::Vector3d ax = gf::sim::object_axis(body);
      gf::sim::Object span = body;  // body, shoulder and cap
      span.length = body.length + rise + 0.25 * body.radius;
      if (place(span)) {
        const Eigen::Vector3d base = span.position - 0.5 * span.length * ax;
        body.position = base + 0.5 * body.length * ax;
        const auto [shoulder, cap] = jar_top(body, base, ax, rise);
        w.objects.insert(w.objects.end(), {body, shoulder, cap});
      }
    }
    for (int k = 0; k < boxes; ++k) {
      const Eigen::Vector3d size{0.04 + 0.1 * U(rng), 0.04 + 0.1 * U(rng), 0.04 + 0.14 * U(rng)};
      gf::sim::Object b = red_box("box" + std::to_string(k), size, 360 * U(rng), {0, 0});
      if (place(b)) w.objects.push_back(b);
    }
    for (int k = 0; k < fruit; ++k) {
      gf::sim::Object f = red_fruit("fruit" + std::to_string(k), rng, false);
      f.position.z() = f.standing ? f.length / 2 : f.radius;
      if (place(f)) w.objects.push_back(f);
    }
    if (ball) {
      const gf::sim::Color shade{int(170 + 50 * U(rng)), 30, 25};  // drawn before the radius
      gf::sim::Object b = red_ball("ball", 0.025 + 0.025 * U(rng), {0, 0}, shade);
      if (place(b)) w.objects.push_back(b);
    }
    if (print)
      for (const auto& o : w.objects)
        std::printf("    mix_seed%u_%d %s: %s at (%.3f %.3f %.3f) yaw %.0f\n", seed, i, o.id.c_str(),
                    o.shape == gf::sim::Shape::Box
                        ? ("box " + vec_mm(o.size)).c_str()
                        : ((o.standing ? "standing r " : "lying r ") + std::to_string(o.radius) + " L " +
                           std::to_string(o.length))
                              .c_str(),
                    o.position.x(), o.position.y(), o.position.z(), o.yaw_deg);
    run_scene(g, w, 1000 + unsigned(i), rng, "mix_seed" + std::to_string(seed) + "_" + std::to_string(i),
              print, t);
  }
  return t;
}

TEST(FindCylinders, MixedRedTabletops) {
  if (seed_from_env("GF_MIX_SEED", "mixed red tabletops", mixed_tabletops)) return;
  const Tally t = over_seeds({81, 82, 83}, "mixed red tabletops", mixed_tabletops);
  // 146 and 6 before concave_cut (session 20); 147 and 4 before the two-faces test, 3 before max_wall_tilt
  // (session 21).
  expect_figures(t, 140, 147, 2);
}

// A red surface larger than any object under the cans: a table or the floor of a colour inside
// detect_red's window (hue within 8 of red, saturation 130-230, value 90-210: reddish wood, a red carpet),
// with one or two cans (20-45 mm, standing or lying) and sometimes a red box on it, at least 3 cm apart.
// Each can is one red region with the surface it stands or lies on, with no depth jump where they meet.
// 30 scenes per seed from random viewpoints with Kinect noise. `max_object_m` is detect_red's: 100 m
// finds no support (the graph before support_cut).
static Tally cans_on_red_surfaces(unsigned seed, bool print, const char* max_object_m) {
  gf::Graph g = gf::testing::load_graph("graphs/find_cylinders.json",
                                        {std::string("detect.max_object_m=") + max_object_m});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Tally t;
  for (int i = 0; i < 30; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    const gf::sim::Color shade = gf::test::random_red_window_color(rng);
    const bool table = U(rng) < 0.5;
    double top = 0;
    Eigen::Vector2d half(0.3, 0.3);  // where objects may stand (the table's top inset by 6 cm)
    if (table) {
      gf::sim::Shelf s;
      s.size = {0.6 + 0.6 * U(rng), 0.5 + 0.5 * U(rng), 0.35 + 0.45 * U(rng)};
      s.center = {0, 0, s.size.z() / 2};
      s.color = shade;
      w.shelves.push_back(s);
      top = s.size.z();
      half = {std::min(0.3, s.size.x() / 2 - 0.06), std::min(0.3, s.size.y() / 2 - 0.06)};
    } else {
      w.floor.color = shade;
    }
    std::vector<std::pair<Eigen::Vector2d, double>> placed;  // centre, footprint radius
    auto place = [&](gf::sim::Object& o, double reach) {
      for (int tries = 0; tries < 200; ++tries) {
        const Eigen::Vector2d p((2 * U(rng) - 1) * (half.x() - reach), (2 * U(rng) - 1) * (half.y() - reach));
        if (std::any_of(placed.begin(), placed.end(),
                        [&](const auto& q) { return (q.first - p).norm() < q.second + reach + 0.03; }))
          continue;
        o.position.x() = p.x(), o.position.y() = p.y();
        o.position.z() += top;
        placed.push_back({p, reach});
        return true;
      }
      return false;
    };
    const int cans = 1 + (U(rng) < 0.5);
    for (int k = 0; k < cans; ++k) {
      gf::sim::Object can =
          red_can(k ? "can1" : "can0", 0.02 + 0.025 * U(rng), 0.08 + 0.08 * U(rng), U(rng) < 0.5);
      can.yaw_deg = 360 * U(rng);
      can.position.z() = can.standing ? can.length / 2 : can.radius;
      if (place(can, can.standing ? can.radius : std::hypot(can.length / 2, can.radius)))
        w.objects.push_back(can);
    }
    if (U(rng) < 0.5) {
      const Eigen::Vector3d size{0.04 + 0.08 * U(rng), 0.04 + 0.08 * U(rng), 0.04 + 0.1 * U(rng)};
      gf::sim::Object b = red_box("box", size, 360 * U(rng), {0, 0});
      if (place(b, 0.5 * std::hypot(size.x(), size.y()))) w.objects.push_back(b);
    }
    if (print)
      std::printf("    support_seed%u_%d: %s RGB %d %d %d, top at %.2f m\n", seed, i,
                  table ? "table" : "floor", shade[0], shade[1], shade[2], top);
    run_scene(g, w, 2000 + unsigned(i), rng, "support_seed" + std::to_string(seed) + "_" + std::to_string(i),
              print, t, false, top);
  }
  return t;
}

// Measured (session 19, seeds 91-93, 90 scenes, 116 cans in full view): without the cut (max_object_m
// 100 m, as before support_cut) 27 found, 0 false: a can is found only where the view shows it apart from
// the surface (a can whose region reaches the image border with the surface is refused with the border's
// verdict). With the cut: 116 found, 4 false, each a red box of 4-12 cm on the table fitted as a cylinder
// (the small-box weakness of MixedRedTabletops). Seeds nobody looked at while building, 94-97 and
// 7201-7202: 206/208 found, 1 false. GF_SUPPORT_SEED=n runs one other seed, prints every refusal and writes
// each scene's overlay to build/accuracy/touch/.
TEST(FindCylinders, CansOnRedSurfaces) {
  auto cut = [](unsigned seed, bool print) { return cans_on_red_surfaces(seed, print, "0.3"); };
  auto uncut = [](unsigned seed, bool print) { return cans_on_red_surfaces(seed, print, "100"); };
  if (seed_from_env("GF_SUPPORT_SEED", "cans on red surfaces", cut)) return;
  const Tally before = over_seeds({91, 92, 93}, "cans on red surfaces, no support cut", uncut);
  const Tally t = over_seeds({91, 92, 93}, "cans on red surfaces", cut);
  EXPECT_EQ(before.required, t.required);  // the same scenes
  // 4 false before outline_fit read the mask before support_cut (session 20), 2 before the two-faces test
  // (session 21).
  expect_figures(t, 110, 116, 0);
}
