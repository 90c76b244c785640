// Every graph file shipped in graphs/ and examples/graphs/ validates (through the library and through
// `graspflow validate`) and runs: graphs with a source node stream their first frames, the others run
// embedded on a simulated frame with inputs chosen by port type. The grasp graphs are then checked on the
// built-in worlds: two lying cylinders (top grasp) and the shelf (side grasp near the edge, refused past
// d_max).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <random>

#include "scenes.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<std::string> shipped_graphs() {
  std::vector<std::string> files;
  for (const char* dir : {"graphs", "examples/graphs"}) {
    const fs::path p = fs::path(GF_SOURCE_DIR) / dir;
    if (!fs::exists(p)) continue;
    for (const auto& e : fs::directory_iterator(p))
      if (e.path().extension() == ".json") files.push_back(fs::relative(e.path(), GF_SOURCE_DIR).string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string run_command(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return "popen failed";
  std::array<char, 4096> buf;
  while (fgets(buf.data(), int(buf.size()), p)) out += buf.data();
  status = pclose(p);
  return out;
}

// A frame of the two-cylinder world seen from 0.9 m above the first cylinder.
const gf::sim::Frame& sample_frame(gf::Camera& cam) {
  static gf::sim::Simulator sim(gf::sim::builtin_world("two_cylinders"), 1);
  static const gf::sim::Frame f = sim.render(
      gf::testing::look_down(sim.world().objects[0].position + Eigen::Vector3d(0, 0, 0.9), 0), 1'000'000'000);
  cam = sim.camera();
  return f;
}

TEST(ShippedGraphs, ThereAreGraphsToCheck) {
  const auto files = shipped_graphs();
  for (const char* must : {"graphs/detect.json", "graphs/top_grasp.json", "graphs/side_grasp.json"})
    EXPECT_NE(std::find(files.begin(), files.end(), must), files.end()) << must;
}

TEST(ShippedGraphs, EveryGraphValidatesWithTheCli) {
  for (const auto& file : shipped_graphs()) {
    int status = 0;
    const std::string out = run_command(std::string(GF_BINARY_DIR "/bin/graspflow validate --plugin-path ") +
                                            GF_BINARY_DIR "/plugins " + GF_SOURCE_DIR "/" + file,
                                        status);
    EXPECT_EQ(status, 0) << file << ":\n" << out;
    EXPECT_NE(out.find(": ok"), std::string::npos) << file << ":\n" << out;
  }
}

TEST(ShippedGraphs, EveryGraphRuns) {
  gf::Camera cam;
  const gf::sim::Frame& f = sample_frame(cam);
  auto by_type = gf::testing::graph_inputs(f, cam);
  // Graphs over one candidate (map bodies) take the candidate blobs of the frame.
  by_type["blobs"] =
      gf::testing::load_graph("graphs/detect_red.json")
          .run({{"rgb", by_type.at("rgb")}, {"depth", by_type.at("depth")}, {"camera", by_type.at("camera")}},
               f.rgb_ts_ns)
          .output("blobs");
  // Where the object is expected (side_grasp's and side_forward's optional `target`): the first object.
  by_type["point"] = gf::Packet::make(
      gf::WorldPoint{gf::sim::builtin_world("two_cylinders").objects[0].position, true, 1, ""}, f.rgb_ts_ns);
  const std::map<std::string, std::string> input_of_type = {{"rgb_image", "rgb"},     {"point", "point"},
                                                            {"depth_image", "depth"}, {"camera", "camera"},
                                                            {"pose", "pose"},         {"blobs", "blobs"}};
  for (const auto& file : shipped_graphs()) {
    SCOPED_TRACE(file);
    gf::Graph g = gf::testing::load_graph(file);
    if (g.has_source()) {
      gf::StreamOptions so;
      std::atomic<bool> stop{false};
      so.cancel = &stop;
      int frames = 0;
      g.stream(so, [&](const gf::Frame& fr) {
        ++frames;
        for (std::size_t i = 0; i < fr.outputs.size(); ++i)
          EXPECT_FALSE(fr.outputs[i].empty()) << "output " << (*fr.names)[i] << " is empty";
        if (frames >= 3) stop = true;
      });
      EXPECT_GE(frames, 1);
      continue;
    }
    std::map<std::string, gf::Packet> in;
    for (const auto& [name, type] : g.spec().inputs) {
      auto it = input_of_type.find(type);
      ASSERT_NE(it, input_of_type.end()) << "no test input for type " << type;
      in[name] = by_type.at(it->second);
    }
    const gf::Frame out = g.run(in, f.rgb_ts_ns);
    for (const auto& name : g.output_names()) EXPECT_TRUE(out.has(name) && !out.output(name).empty()) << name;
  }
}

TEST(ShippedGraphs, TopGraspOnTheTwoCylinderWorld) {
  gf::Camera cam;
  const gf::sim::Frame& f = sample_frame(cam);
  gf::Graph g = gf::testing::load_graph("graphs/top_grasp.json");
  const gf::Frame out = g.run(gf::testing::graph_inputs(f, cam), f.rgb_ts_ns);
  const auto& grasp = out.output("grasp").get<gf::Grasp>();
  ASSERT_EQ(grasp.mode, gf::Grasp::Top) << grasp.reason;
  // A copy: builtin_world() returns a temporary, a reference into it would dangle (ASan: use after free).
  const gf::sim::Object o = gf::sim::builtin_world("two_cylinders").objects[0];
  EXPECT_LT((grasp.point - o.position).norm(), 0.01);
  double dyaw = std::fmod(std::abs(grasp.yaw_deg - o.yaw_deg), 180.0);
  EXPECT_LT(std::min(dyaw, 180 - dyaw), 0.5);
}

TEST(ShippedGraphs, SideGraspOnTheShelfWorld) {
  gf::sim::Simulator sim(gf::sim::builtin_world("shelf"), 1);
  gf::Graph g = gf::testing::load_graph("graphs/side_grasp.json");
  for (const auto& o : sim.world().objects) {
    SCOPED_TRACE(o.id);
    const auto f =
        sim.render(gf::testing::look_down(o.position + Eigen::Vector3d(0, 0, 0.8), 0), 1'000'000'000);
    const gf::Frame out = g.run(gf::testing::graph_inputs(f, sim.camera()), f.rgb_ts_ns);
    const auto& grasp = out.output("grasp").get<gf::Grasp>();
    const auto& edge = out.output("plane_edge").get<gf::PlaneEdge>();
    const double d = gf::sim::distance_to_shelf_edge(sim.world().shelves[0], o.position);
    EXPECT_EQ(out.output("class").get<gf::BlobClass>().kind, gf::BlobClass::Standing);
    if (d <= 0.15) {
      ASSERT_EQ(grasp.mode, gf::Grasp::Side) << grasp.reason;
      EXPECT_LT((grasp.point - o.position).norm(), 0.01);
      // The approach stands 0.7 m out from the edge at the grasp height.
      EXPECT_NEAR((grasp.approach.translation() - edge.edge_point).head<2>().norm(), 0.7, 0.01);
      EXPECT_NEAR(grasp.approach.translation().z(), grasp.point.z(), 1e-9);
    } else {
      EXPECT_EQ(grasp.mode, gf::Grasp::None);
      EXPECT_NE(grasp.reason.find("infeasible"), std::string::npos) << grasp.reason;
    }
  }
}

// A camera at p looking along +x (image x along -y, image y down): the drone's forward view.
Eigen::Isometry3d looking_along_x(const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = -Eigen::Vector3d::UnitY();
  T.linear().col(1) = -Eigen::Vector3d::UnitZ();
  T.linear().col(2) = Eigen::Vector3d::UnitX();
  T.translation() = p;
  return T;
}

}  // namespace

// side_forward.json, the drone's forward view at object height: with two red cylinders in view (the shelf
// world's, 0.6 m apart), the one whose expected position is given as `target` is taken, whichever is
// nearer the image centre; its centroid lies on it. Without a target, the one nearer the centre.
TEST(ShippedGraphs, SideForwardTakesTheCylinderAtTheTarget) {
  gf::sim::Simulator sim(gf::sim::builtin_world("shelf"), 1);
  const auto& objs = sim.world().objects;
  gf::Graph g = gf::testing::load_graph("graphs/side_forward.json");
  const Eigen::Isometry3d T = looking_along_x({1.0, 0.05, 0.9});
  const gf::sim::Frame f = sim.render(T, 1'000'000'000);
  auto in = gf::testing::graph_inputs(f, sim.camera());
  in["pose"] = gf::Packet::make(gf::Pose{T}, f.rgb_ts_ns);
  auto centroid_with = [&](const gf::sim::Object* target) {
    auto i = in;
    if (target) i["target"] = gf::Packet::make(gf::WorldPoint{target->position, true, 1, ""}, f.rgb_ts_ns);
    const gf::WorldPoint c =
        g.run(i, f.rgb_ts_ns).output("centroid").get<gf::WorldPoint>();  // a copy: the Frame is a temporary
    EXPECT_TRUE(c.valid) << c.reason;
    return c.p;
  };
  auto nearest = [&](const Eigen::Vector3d& p) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < objs.size(); ++k)
      if ((objs[k].position - p).head<2>().norm() < (objs[best].position - p).head<2>().norm()) best = k;
    return best;
  };
  for (std::size_t k = 0; k < objs.size(); ++k) {
    SCOPED_TRACE(objs[k].id);
    const Eigen::Vector3d c = centroid_with(&objs[k]);
    EXPECT_EQ(nearest(c), k);
    EXPECT_LT((c - objs[k].position).head<2>().norm(), objs[k].radius + 0.01);
  }
  // No target: the blob nearer the image centre (the camera is 5 cm towards +y: `past_d_max`, at y 0.30,
  // is 0.25 m off the optical axis, `near_edge` 0.35 m).
  EXPECT_EQ(objs[nearest(centroid_with(nullptr))].id, "past_d_max");
}

// A cylinder standing 0.23 m behind the target and 6 cm aside shows a sliver beside it, whose centre
// projects nearer to an estimate of the target that is 4 cm off towards it (a track's error) than the
// target's own blob does; the forward view compares the blobs' centroids with the target in 3-D and takes
// the target (it took the sliver by its projection, and the mission refused the target for the sliver's
// fit).
TEST(ShippedGraphs, SideForwardTakesTheTargetNotTheCylinderBehindIt) {
  gf::sim::World w = gf::sim::builtin_world("shelf");
  w.objects.resize(2);
  w.objects[0].id = "front";
  w.objects[0].position = {1.82, 0.0, 0.90};
  w.objects[1].id = "behind";
  w.objects[1].position = {2.05, 0.06, 0.90};
  gf::sim::Simulator sim(w, 1);
  gf::Graph g = gf::testing::load_graph("graphs/side_forward.json");
  const Eigen::Isometry3d T = looking_along_x({1.0, 0.0, 0.9});
  const gf::sim::Frame f = sim.render(T, 1'000'000'000);
  auto in = gf::testing::graph_inputs(f, sim.camera());
  in["pose"] = gf::Packet::make(gf::Pose{T}, f.rgb_ts_ns);
  const Eigen::Vector3d estimate = w.objects[0].position + Eigen::Vector3d(0, 0.04, 0);
  in["target"] = gf::Packet::make(gf::WorldPoint{estimate, true, 1, ""}, f.rgb_ts_ns);
  const gf::Frame out = g.run(in, f.rgb_ts_ns);
  const auto& c = out.output("centroid").get<gf::WorldPoint>();
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_LT((c.p - w.objects[0].position).head<2>().norm(), w.objects[0].radius + 0.01)
      << "took the centroid at " << c.p.transpose();
  const auto& cyl = out.output("cylinder").get<gf::Cylinder>();
  EXPECT_TRUE(cyl.valid) << cyl.reason;
  EXPECT_NEAR(cyl.radius_m, 0.04, 0.006);
}

namespace {
// A red thing that is no cylinder, resting at (x, 0) on a support top at height `base`: fruit (an
// ellipsoid 25-45 mm across; lying 2.3-3.6 radii long, or standing 1.4-3.2 radii tall) or a box of a can's
// size (lying 80-220 x 40-90 x 40-90 mm; standing 40-90 x 40-90 x 80-160 mm), at any yaw.
gf::sim::Object non_cylinder(std::mt19937& rng, bool fruit, bool standing, double x, double base) {
  std::uniform_real_distribution<double> U(0, 1);
  gf::sim::Object o;
  o.id = "thing";
  o.color = {int(175 + 40 * U(rng)), int(15 + 25 * U(rng)), int(15 + 20 * U(rng))};
  o.yaw_deg = 360 * U(rng);
  if (fruit) {
    o.shape = gf::sim::Shape::Ellipsoid;
    o.radius = 0.025 + 0.02 * U(rng);
    o.standing = standing;
    o.length = o.radius * (standing ? 1.4 + 1.8 * U(rng) : 2.3 + 1.3 * U(rng));
    o.position = {x, 0, base + (standing ? o.length / 2 : o.radius)};
  } else {
    o.shape = gf::sim::Shape::Box;
    const Eigen::Vector3d across(0.04 + 0.05 * U(rng), 0.04 + 0.05 * U(rng), 0.08 + 0.08 * U(rng));
    o.size = standing ? across : Eigen::Vector3d(across.z() + 0.06 * U(rng), across.x(), across.y());
    o.position = {x, 0, base + o.size.z() / 2};
  }
  return o;
}

// Of n fruit then n boxes (scene i < n is fruit), how many `grasped(rng, is_fruit, i)` says get a grasp.
template <class Scene>
std::pair<int, int> count_over_non_cylinders(int n, unsigned seed, Scene grasped) {
  std::mt19937 rng(seed);
  int fruit = 0, boxes = 0;
  for (int i = 0; i < 2 * n; ++i) {
    const bool is_fruit = i < n;
    if (grasped(rng, is_fruit, i)) (is_fruit ? fruit : boxes) += 1;
  }
  return {fruit, boxes};
}

// What top_grasp.json makes of non_cylinder()s lying alone on the floor under the camera (0.8-1.5 m above,
// up to 0.1 m aside): how many of n fruit and of n boxes get a top grasp planned.
std::pair<int, int> top_grasps_on_non_cylinders(int n, unsigned seed) {
  gf::Graph g = gf::testing::load_graph("graphs/top_grasp.json");
  return count_over_non_cylinders(n, seed, [&](std::mt19937& rng, bool is_fruit, int i) {
    std::uniform_real_distribution<double> U(0, 1);
    gf::sim::World w;
    w.objects = {non_cylinder(rng, is_fruit, false, 0, 0)};
    gf::sim::Simulator sim(w, 300 + unsigned(i));
    const double h = 0.8 + 0.7 * U(rng), a = 2 * 3.14159265358979 * U(rng), off = 0.1 * U(rng);
    const Eigen::Vector3d eye(off * std::cos(a), off * std::sin(a), h);
    const gf::sim::Frame f = sim.render(gf::testing::look_down(eye, 360 * U(rng)), 1'000'000'000);
    const gf::Frame out = g.run(gf::testing::graph_inputs(f, sim.camera()), f.rgb_ts_ns);
    return out.output("grasp").get<gf::Grasp>().mode != gf::Grasp::None;
  });
}
}  // namespace

// Nothing but a cylinder gets a top grasp: 60 lying fruit and 60 boxes, none (measured: the fruit is
// mostly classified standing, round enough from above, and has no shelf edge; the boxes are flat faces).
TEST(ShippedGraphs, TopGraspPlansNoGraspOnFruitOrBoxes) {
  const auto [fruit, boxes] = top_grasps_on_non_cylinders(60, 9);
  std::printf("top grasps planned: %d of 60 fruit, %d of 60 boxes\n", fruit, boxes);
  EXPECT_EQ(fruit, 0);
  EXPECT_EQ(boxes, 0);
}

namespace {
// side_forward.json at object height (the drone rolled, 0.35-0.8 m in front, up to 5 cm aside) on
// non_cylinder()s standing alone on a shelf, 5-14 cm from its edge: how many of n fruit and of n boxes give
// the fit the mission grasps, a valid cylinder within the planner's radius tolerance of 0.04 m.
std::pair<int, int> forward_fits_on_non_cylinders(int n, unsigned seed) {
  gf::Graph g = gf::testing::load_graph("graphs/side_forward.json");
  return count_over_non_cylinders(n, seed, [&](std::mt19937& rng, bool is_fruit, int i) {
    std::uniform_real_distribution<double> U(0, 1);
    gf::sim::World w;
    w.shelves = {gf::testing::shelf(2.0, 0, 0)};
    const double x = 2.0 - w.shelves[0].size.x() / 2 + 0.05 + 0.09 * U(rng);
    const gf::sim::Object o = non_cylinder(rng, is_fruit, true, x, w.shelves[0].size.z());
    w.objects = {o};
    gf::sim::Simulator sim(w, 500 + unsigned(i));
    const Eigen::Isometry3d T =
        looking_along_x({x - 0.35 - 0.45 * U(rng), 0.1 * U(rng) - 0.05, o.position.z()});
    const gf::sim::Frame f = sim.render(T, 1'000'000'000);
    auto in = gf::testing::graph_inputs(f, sim.camera());
    in["pose"] = gf::Packet::make(gf::Pose{T}, f.rgb_ts_ns);
    in["target"] = gf::Packet::make(gf::WorldPoint{o.position, true, 1, ""}, f.rgb_ts_ns);
    const gf::Frame out = g.run(in, f.rgb_ts_ns);
    const auto& c = out.output("cylinder").get<gf::Cylinder>();
    return c.valid && std::abs(c.radius_m - 0.04) <= 0.01;
  });
}
}  // namespace

// The mission grasps a standing object only on the forward view's cylinder fit (side_grasp.json from above
// falls back on the cap or the centroid, which a ball, an apple or a box's top give as well): 60 standing
// fruit and 60 boxes, no fit it would grasp.
TEST(ShippedGraphs, SideForwardFitsNoCylinderOnFruitOrBoxes) {
  const auto [fruit, boxes] = forward_fits_on_non_cylinders(60, 11);
  std::printf("forward fits: %d of 60 fruit, %d of 60 boxes\n", fruit, boxes);
  EXPECT_EQ(fruit, 0);
  EXPECT_EQ(boxes, 0);
}
