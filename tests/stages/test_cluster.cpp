// cluster (stages/geometry/cluster.hpp): plane removal + largest Euclidean cluster, and the tabletop graph
// (graphs/tabletop_cylinder.json) through the plugins on synthetic depth and on PCL's table scene.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "geometry_synth.hpp"
#include "graspflow/core/graspflow.hpp"
#include "graspflow/plugins/types.hpp"
#include "graspflow/stages/geometry/cluster.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/plane_fit.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

struct Tabletop {
  Camera cam;
  Eigen::Isometry3d T;
  synth::Render r;
  synth::Cyl cyl{{0.05, 0.0, 0.10}, {0, 0, 1}, 0.04, 0.20};
};

Tabletop tabletop() {
  Tabletop t;
  synth::Scene s;
  s.cylinders.push_back(t.cyl);
  s.boxes.push_back({{-0.25, 0.05, 0.02}, {0.02, 0.02, 0.02}, 0.2});  // a small box 30 cm away
  t.T = synth::look_at({0.05, -0.6, 0.7}, {0, 0, 0.05}, Eigen::Vector3d::UnitZ());
  t.r = synth::render(s, t.cam, t.T);
  return t;
}

}  // namespace

// The standing cylinder is the largest cluster above the floor; every kept point lies on it, and nearly all
// of its points are kept.
TEST(Cluster, LargestObjectAboveThePlane) {
  const Tabletop t = tabletop();
  const Points cloud = masked_cloud(t.r.depth, t.cam, cv::Mat(), t.T);
  PlaneConfig pc;
  pc.viewpoint = t.T.translation();
  const Plane plane = fit_plane(cloud, pc);
  ASSERT_TRUE(plane.valid);
  const Points obj = largest_cluster(cloud, &plane);
  ASSERT_FALSE(obj.xyz.empty()) << obj.reason;
  ASSERT_EQ(obj.normals.size(), obj.xyz.size());
  for (const auto& p : obj.xyz) {
    const Eigen::Vector2d radial(p.x() - t.cyl.center.x(), p.y() - t.cyl.center.y());
    ASSERT_LE(radial.norm(), t.cyl.radius + 1e-4);
    ASSERT_GE(p.z(), 0.01 - 1e-9);
  }
  int cyl_px = 0;
  for (int v = 0; v < 480; v += 2)
    for (int u = 0; u < 640; u += 2) cyl_px += t.r.ids.at<int>(v, u) == 10;
  EXPECT_GE(int(obj.xyz.size()), int(0.9 * cyl_px));
}

// Tolerance: two boxes 1 cm apart join at 2 cm and separate at 5 mm; points below the plane never count.
TEST(Cluster, ToleranceAndBelowPlane) {
  Points cloud;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      cloud.xyz.emplace_back(i * 0.004, j * 0.004, 0.05);          // 8 cm patch A, 400 points
      cloud.xyz.emplace_back(0.086 + i * 0.003, j * 0.003, 0.05);  // patch B, 1 cm from A, 400 points, denser
    }
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) cloud.xyz.emplace_back(i * 0.01, j * 0.01, -0.2);  // below: 900 points
  cloud.xyz.emplace_back(std::nan(""), 0, 0);  // non-finite points are ignored
  Plane floor;
  floor.valid = true;
  const Points joined = largest_cluster(cloud, &floor, {0.02, 10, 0.01});
  EXPECT_EQ(joined.xyz.size(), 800u);
  const Points split = largest_cluster(cloud, &floor, {0.005, 10, 0.01});
  EXPECT_EQ(split.xyz.size(), 400u);
  // Without a plane nothing is removed: the 900 points below win (1 cm spacing, linked at 1.05 cm).
  const Points no_plane = largest_cluster(cloud, nullptr, {0.0105, 10, 0.01});
  EXPECT_EQ(no_plane.xyz.size(), 900u);
  EXPECT_TRUE(no_plane.normals.empty());
}

TEST(Cluster, Refusals) {
  Plane floor;
  floor.valid = true;
  Points empty;
  empty.reason = "empty mask";
  EXPECT_EQ(largest_cluster(empty, &floor).reason, "empty mask");
  Points flat;
  for (int i = 0; i < 100; ++i) flat.xyz.emplace_back(i * 0.01, 0, 0.002);
  EXPECT_EQ(largest_cluster(flat, &floor).reason, "no point above the support plane");
  Points few;
  for (int i = 0; i < 10; ++i) few.xyz.emplace_back(i * 0.01, 0, 0.1);
  const Points r = largest_cluster(few, &floor);
  EXPECT_TRUE(r.xyz.empty());
  EXPECT_NE(r.reason.find("min_cluster_points"), std::string::npos) << r.reason;
  EXPECT_THROW(largest_cluster(few, &floor, {0, 1, 0}), std::invalid_argument);
}

// The shipped graph, embedded, on the synthetic tabletop: its pcd_source node is replaced by graph inputs
// of the same names, so every other node runs as shipped (through the geometry plugin).
TEST(Cluster, TabletopGraphThroughPlugins) {
  ensure_port_types_registered();  // the inputs below name port types before any plugin is loaded
  Registry reg;
  PluginLoader loader(reg);
  loader.add_search_path(GF_BINARY_DIR "/plugins");
  std::ifstream in(GF_SOURCE_DIR "/graphs/tabletop_cylinder.json");
  Json doc = Json::parse(in);
  doc["plugins"] = Json::array({"geometry"});
  doc["inputs"] = {{"depth", "depth_image"}, {"camera", "camera"}, {"pose", "pose"}};
  Json nodes = Json::array();
  for (auto n : doc["nodes"]) {
    if (n["stage"] == "pcd_source") continue;
    for (auto& [port, src] : n["in"].items())
      if (src.get<std::string>().rfind("pcd.", 0) == 0) src = src.get<std::string>().substr(4);
    nodes.push_back(n);
  }
  doc["nodes"] = nodes;
  std::vector<Diagnostic> diags;
  GraphSpec spec = parse_graph_json(doc, "tabletop_cylinder.json (embedded)", diags);
  load_plugins(spec, loader, diags);
  ASSERT_TRUE(diags.empty()) << diags.front().message;
  Graph g = Graph::compile(spec, reg);
  const Tabletop t = tabletop();
  Frame f = g.run({{"depth", Packet::make(DepthImage{t.r.depth}, 1)},
                   {"camera", Packet::make(t.cam, 1)},
                   {"pose", Packet::make(Pose{t.T}, 1)}},
                  1);
  const Cylinder& c = f.output("cylinder").get<Cylinder>();
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_NEAR(c.radius_m, 0.04, 0.001);
  EXPECT_LE(synth::axis_angle_deg(c.axis, Eigen::Vector3d::UnitZ()), 0.5);
  EXPECT_LE((c.center - t.cyl.center).head<2>().norm(), 0.002);
  const Plane& p = f.output("plane").get<Plane>();
  EXPECT_LE(synth::angle_deg(p.normal, Eigen::Vector3d::UnitZ()), 0.1);
}

// graphs/tabletop_cylinder.json as shipped (pcd_source -> ... -> cylinder_ransac), streamed over PCL's
// table scene: the mug radius 0.0388-0.0396 m +- 1.5 mm, axis within 2 deg of the table normal.
TEST(Cluster, TabletopGraphOnPclTableScene) {
  Registry reg;
  PluginLoader loader(reg);
  loader.add_search_path(GF_BINARY_DIR "/plugins");
  if (loader.find("io").empty()) GTEST_SKIP() << "plugin io (pcd_source) not built";
  Graph g =
      Graph::load(GF_SOURCE_DIR "/graphs/tabletop_cylinder.json", loader,
                  {"pcd.path=\"" GF_TEST_DATA "/pcl_table_scene_mug/table_scene_mug_stereo_textured.pcd\""});
  int frames = 0;
  g.stream({}, [&](const Frame& f) {
    ++frames;
    const Cylinder& c = f.output("cylinder").get<Cylinder>();
    const Plane& p = f.output("plane").get<Plane>();
    std::printf("graph: table n (%.4f %.4f %.4f) d %.4f, %d inliers; mug radius %.4f m, axis %.2f deg off\n",
                p.normal.x(), p.normal.y(), p.normal.z(), p.d, p.inliers, c.radius_m,
                synth::axis_angle_deg(c.axis, p.normal));
    ASSERT_TRUE(p.valid) << p.reason;
    ASSERT_TRUE(c.valid) << c.reason;
    EXPECT_GE(c.radius_m, 0.0388 - 0.0015);
    EXPECT_LE(c.radius_m, 0.0396 + 0.0015);
    EXPECT_LE(synth::axis_angle_deg(c.axis, p.normal), 2.0);
  });
  EXPECT_EQ(frames, 1);
}

// Every geometry stage's contract: defaults inside their ranges, a doc per port and param, a unit suffix on
// params that have a unit, and a stage constructed from its defaults.
TEST(Cluster, GeometryPluginContracts) {
  Registry reg;
  PluginLoader loader(reg);
  loader.add_search_path(GF_BINARY_DIR "/plugins");
  const LoadedPlugin& p = loader.load("geometry");
  const std::vector<std::string> expected = {
      "back_project",  "centroid",         "masked_cloud", "cylinder_ransac", "plane_ransac",
      "plane_contour", "cluster",          "depth_cut",    "tangent_faces",   "outline_fit",
      "depth_grow",    "silhouette_check", "support_cut",  "concave_cut"};
  for (const auto& name : expected) {
    const StageEntry* e = reg.find(name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_EQ(e->plugin, "geometry");
    EXPECT_FALSE(e->contract.doc.empty()) << name;
    for (const auto& port : e->contract.inputs) EXPECT_FALSE(port.doc.empty()) << name << "." << port.name;
    for (const auto& port : e->contract.outputs) EXPECT_FALSE(port.doc.empty()) << name << "." << port.name;
    for (const auto& spec : e->contract.params) {
      EXPECT_EQ(spec.check(spec.default_value), "") << name << "." << spec.name;
      EXPECT_FALSE(spec.doc.empty()) << name << "." << spec.name;
      if (!spec.unit.empty()) {
        const std::string suffix = "_" + spec.unit;
        EXPECT_TRUE(spec.name.size() > suffix.size() &&
                    spec.name.compare(spec.name.size() - suffix.size(), suffix.size(), suffix) == 0)
            << name << "." << spec.name << " has unit " << spec.unit;
      }
    }
    EXPECT_NE(e->factory(Params(e->contract, Json::object())), nullptr) << name;
  }
  EXPECT_EQ(p.stages.size(), expected.size());
}
