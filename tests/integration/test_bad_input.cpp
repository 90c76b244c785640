// Bad and hard input at graph level (issue 4): each case gives an explicit refused result whose reason
// reaches the graph output, never a crash or a silent wrong answer. Through the shipped graphs, on
// simulated frames doctored where the case needs it (depth removed under the blob, ...).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/imgproc.hpp>

#include "scenes.hpp"

namespace {

using gf::testing::floor_world;
using gf::testing::look_down;

constexpr int64_t kTs = 1'000'000'000;

struct Case {
  gf::sim::World world = floor_world(gf::sim::DepthNoise::Kinect);
  Eigen::Isometry3d T = look_down({1.0, 1.0, 0.9}, 0);
  gf::sim::Frame frame;
  gf::Camera camera;
  void render() {
    gf::sim::Simulator sim(world, 5);
    frame = sim.render(T, kTs);
    camera = sim.camera();
  }
  // A Frame refers to its graph's output names: the graphs live as long as the test binary.
  gf::Frame run(const std::string& graph) {
    static std::map<std::string, gf::Graph> graphs;
    auto it = graphs.find(graph);
    if (it == graphs.end()) it = graphs.emplace(graph, gf::testing::load_graph(graph)).first;
    return it->second.run(gf::testing::graph_inputs(frame, camera), kTs);
  }
};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

#define EXPECT_REFUSED(grasp, part)                                \
  do {                                                             \
    EXPECT_EQ((grasp).mode, gf::Grasp::None);                      \
    EXPECT_TRUE(contains((grasp).reason, part)) << (grasp).reason; \
  } while (0)

TEST(BadInput, EmptyMask) {
  Case c;  // the floor only: nothing red
  c.render();
  for (const char* graph : {"graphs/top_grasp.json", "graphs/side_grasp.json"}) {
    SCOPED_TRACE(graph);
    const gf::Frame out = c.run(graph);
    EXPECT_EQ(out.output("blobs").get<gf::Blobs>().reason, "empty mask");
    EXPECT_EQ(out.output("class").get<gf::BlobClass>().kind, gf::BlobClass::Unknown);
    EXPECT_FALSE(out.output("verdict").get<gf::Verdict>().ok);
    EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "empty mask");
  }
  // detect: no blob, no point, and it says why.
  const gf::Frame d = c.run("graphs/detect.json");
  EXPECT_TRUE(d.output("blobs").get<gf::Blobs>().items.empty());
  EXPECT_TRUE(d.output("points").get<gf::Points>().xyz.empty());
  EXPECT_EQ(d.output("points").get<gf::Points>().reason, "empty mask");
}

TEST(BadInput, NoBlobLargeEnough) {
  Case c;
  gf::sim::Object tiny = gf::testing::lying_cylinder(1.0, 1.0, 0);
  tiny.radius = 0.006;
  tiny.length = 0.02;
  tiny.position.z() = tiny.radius;
  c.world.objects.push_back(tiny);
  c.T = look_down({1.0, 1.0, 1.5}, 0);
  c.render();
  const gf::Frame out = c.run("graphs/top_grasp.json");
  const auto& blobs = out.output("blobs").get<gf::Blobs>();
  EXPECT_TRUE(blobs.items.empty());
  EXPECT_TRUE(contains(blobs.reason, "no blob >= 150 px")) << blobs.reason;
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "no blob >= 150 px");
}

TEST(BadInput, SeveralBlobsPlanOnTheLargestOnly) {
  Case c;
  c.world.objects.push_back(gf::testing::lying_cylinder(1.00, 1.00, 20, "near"));
  gf::sim::Object small = gf::testing::lying_cylinder(1.12, 1.18, -50, "small");
  small.radius = 0.03;
  small.length = 0.12;
  small.position.z() = small.radius;
  c.world.objects.push_back(small);
  c.render();
  const gf::Frame out = c.run("graphs/top_grasp.json");
  EXPECT_EQ(out.output("blobs").get<gf::Blobs>().items.size(), 2u);
  const auto& grasp = out.output("grasp").get<gf::Grasp>();
  ASSERT_EQ(grasp.mode, gf::Grasp::Top) << grasp.reason;
  // On the largest blob's object, not between the two.
  EXPECT_LT((grasp.point - c.world.objects[0].position).norm(), 0.01);
  const auto& cyl = out.output("cylinder").get<gf::Cylinder>();
  EXPECT_NEAR(cyl.radius_m, 0.04, 0.003);
}

TEST(BadInput, BlobCutByTheImageBorder) {
  Case c;
  c.world.objects.push_back(gf::testing::lying_cylinder(1.0, 1.0, 90));
  // The footprint at 0.9 m is about 0.82 m x 1.1 m: put the object across the image's right border.
  c.T = look_down({1.0, 1.0 + 0.55, 0.9}, 0);
  c.render();
  const gf::Frame out = c.run("graphs/top_grasp.json");
  const auto& blobs = out.output("blobs").get<gf::Blobs>();
  ASSERT_FALSE(blobs.items.empty());
  EXPECT_TRUE(blobs.items[0].touches_border);
  const auto& v = out.output("verdict").get<gf::Verdict>();
  EXPECT_FALSE(v.ok);
  EXPECT_TRUE(contains(v.reason, "border")) << v.reason;
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "verify: blob touches the");
}

TEST(BadInput, DepthMissingUnderTheBlob) {
  Case c;
  c.world.objects.push_back(gf::testing::lying_cylinder(1.0, 1.0, 10));
  c.render();
  cv::Mat depth = c.frame.depth.clone();
  cv::Mat grown;
  cv::dilate(gf::sim::object_mask(c.frame.object_ids, 0), grown, cv::Mat(), {-1, -1}, 3);
  depth.setTo(std::numeric_limits<float>::quiet_NaN(), grown);
  c.frame.depth = depth;
  const gf::Frame out = c.run("graphs/top_grasp.json");
  EXPECT_TRUE(out.output("verdict").get<gf::Verdict>().ok);  // the blob itself is fine
  EXPECT_FALSE(out.output("centroid").get<gf::WorldPoint>().valid);
  EXPECT_FALSE(out.output("cylinder").get<gf::Cylinder>().valid);
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "cylinder: ");
  const gf::Frame d = c.run("graphs/detect.json");
  const auto& pts = d.output("points").get<gf::Points>();
  ASSERT_EQ(pts.valid.size(), 1u);
  EXPECT_FALSE(pts.valid[0]);
  EXPECT_FALSE(pts.reason.empty());
}

TEST(BadInput, TooFewPointsForAFit) {
  Case c;
  c.world.objects.push_back(gf::testing::lying_cylinder(1.0, 1.0, 10));
  c.render();
  // Keep depth on a 4 x 4 patch of the object only (16 pixels, 4 after the cloud's stride).
  const cv::Mat m = gf::sim::object_mask(c.frame.object_ids, 0);
  const cv::Moments mo = cv::moments(m, true);
  const int u = int(mo.m10 / mo.m00), v = int(mo.m01 / mo.m00);
  cv::Mat depth(c.frame.depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  c.frame.depth(cv::Rect(u - 2, v - 2, 4, 4)).copyTo(depth(cv::Rect(u - 2, v - 2, 4, 4)));
  c.frame.depth = depth;
  const gf::Frame out = c.run("graphs/top_grasp.json");
  const auto& cyl = out.output("cylinder").get<gf::Cylinder>();
  EXPECT_FALSE(cyl.valid);
  EXPECT_TRUE(contains(cyl.reason, "too few points")) << cyl.reason;
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "too few points");
}

TEST(BadInput, ARedBoxIsNotACylinder) {
  Case c;
  gf::sim::Object box;
  box.id = "box";
  box.shape = gf::sim::Shape::Box;
  box.color = {200, 30, 30};
  box.size = {0.20, 0.08, 0.08};  // the cylinder's footprint: lying by circularity
  box.yaw_deg = 25;
  box.position = {1.0, 1.0, 0.04};
  c.world.objects.push_back(box);
  c.render();
  const gf::Frame out = c.run("graphs/top_grasp.json");
  EXPECT_EQ(out.output("class").get<gf::BlobClass>().kind, gf::BlobClass::Lying);
  EXPECT_FALSE(out.output("cylinder").get<gf::Cylinder>().valid)
      << out.output("cylinder").get<gf::Cylinder>().radius_m;
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "cylinder");
}

TEST(BadInput, SupportPlaneNotFound) {
  Case c;
  c.world.shelves.push_back(gf::testing::shelf(2.0, 0.0));
  const gf::sim::Object o = gf::testing::standing_cylinder(1.85, 0.0, 0.8);
  c.world.objects.push_back(o);
  c.T = look_down(o.position + Eigen::Vector3d(0, 0, 0.8), 0);
  c.render();
  // Depth only on the object: no support anywhere around it.
  cv::Mat depth(c.frame.depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  c.frame.depth.copyTo(depth, gf::sim::object_mask(c.frame.object_ids, 0));
  c.frame.depth = depth;
  const gf::Frame out = c.run("graphs/side_grasp.json");
  EXPECT_EQ(out.output("class").get<gf::BlobClass>().kind, gf::BlobClass::Standing);
  const auto& edge = out.output("plane_edge").get<gf::PlaneEdge>();
  EXPECT_FALSE(edge.valid);
  EXPECT_FALSE(edge.reason.empty());
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "plane edge: " + edge.reason);
}

TEST(BadInput, EdgeTooFarIsInfeasible) {
  Case c;
  c.world.shelves.push_back(gf::testing::shelf(2.0, 0.0));
  const gf::sim::Object o = gf::testing::standing_cylinder(1.98, 0.0, 0.8);  // 0.23 m from the front edge
  c.world.objects.push_back(o);
  c.T = look_down(o.position + Eigen::Vector3d(0, 0, 0.8), 0);
  c.render();
  const gf::Frame out = c.run("graphs/side_grasp.json");
  const auto& edge = out.output("plane_edge").get<gf::PlaneEdge>();
  ASSERT_TRUE(edge.valid) << edge.reason;
  EXPECT_NEAR(edge.distance_m, 0.23, 0.005);
  EXPECT_FALSE(edge.feasible);
  EXPECT_REFUSED(out.output("grasp").get<gf::Grasp>(), "infeasible");
}

// The refusals reach the JSON Lines of `graspflow run` (sim_source stream, sync in front of the graph).
TEST(BadInput, ReasonsReachTheJsonLinesOfGraspflowRun) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(GF_BINARY_DIR) / "test_bad_input_run";
  fs::remove_all(dir);
  fs::create_directories(dir);
  struct World {
    const char* name;
    const char* objects;
    const char* reason;
  };
  const World worlds[] = {
      {"red_box",
       R"([{"id": "box", "shape": "box", "color": [200, 30, 30], "position": [1.0, 1.0, 0.04],
            "size": [0.20, 0.08, 0.08], "yaw_deg": 25}])",
       "cylinder"},
      {"nothing_red", "[]", "empty mask"}};
  for (const World& w : worlds) {
    SCOPED_TRACE(w.name);
    const fs::path world = dir / (std::string(w.name) + ".json");
    std::ofstream(world) << R"({"objects": )" << w.objects
                         << R"(, "drone": {"scan_altitude_m": 0.9, "scan_area": [0.8, 0.8, 1.2, 1.2]}})";
    const fs::path out = dir / w.name;
    const std::string cmd = std::string(GF_BINARY_DIR "/bin/graspflow run --plugin-path ") + GF_BINARY_DIR +
                            "/plugins " + GF_SOURCE_DIR + "/graphs/top_grasp.json --stream " +
                            world.string() + " --set source.frames=3 -q --out " + out.string() + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string log;
    std::array<char, 4096> buf;
    while (fgets(buf.data(), int(buf.size()), p)) log += buf.data();
    ASSERT_EQ(pclose(p), 0) << cmd << "\n" << log;
    std::ifstream lines(out / "outputs.jsonl");
    std::string line;
    int n = 0;
    while (std::getline(lines, line)) {
      const auto j = nlohmann::json::parse(line);
      const auto& grasp = j.at("outputs").at("grasp");
      EXPECT_EQ(grasp.at("mode"), "none") << line;
      EXPECT_TRUE(contains(grasp.value("reason", ""), w.reason)) << line;
      ++n;
    }
    EXPECT_GE(n, 1) << log;
  }
}

}  // namespace
