// World files: defaults as issue 3 states them, every problem reported at once with its JSON pointer,
// the shipped example worlds, camera paths, and the ground-truth helpers.
#include <gtest/gtest.h>

#include <cmath>

#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/world.hpp"

namespace sim = gf::sim;

namespace {

std::vector<std::string> problems_of(const std::string& text) {
  try {
    sim::parse_world(text, "w.json");
  } catch (const sim::WorldError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n') == std::string::npos, e.problems().size() == 1);
    return e.problems();
  }
  return {};
}

bool has(const std::vector<std::string>& v, const std::string& needle) {
  for (const auto& s : v)
    if (s.find(needle) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(SimWorld, EmptyWorldHasTheIssueDefaults) {
  sim::World w = sim::parse_world("{}", "w.json");
  EXPECT_EQ(w.camera.width, 640);
  EXPECT_EQ(w.camera.height, 480);
  EXPECT_EQ(w.camera.fx, 525);
  EXPECT_EQ(w.camera.fy, 525);
  EXPECT_EQ(w.camera.cx, 319.5);
  EXPECT_EQ(w.camera.cy, 239.5);
  EXPECT_EQ(w.camera.rate_hz, 30);
  EXPECT_NEAR(w.light.direction.norm(), 1.0, 1e-12);
  EXPECT_TRUE(w.objects.empty());
  EXPECT_TRUE(w.shelves.empty());
}

TEST(SimWorld, ParsesEveryKey) {
  sim::World w = sim::parse_world(R"({
    "camera": {"width": 320, "height": 240, "fx": 300, "fy": 301, "cx": 160, "cy": 120, "rate_hz": 15,
               "depth_delay_ms": -4, "depth_jitter_ms": 1.5, "depth_jitter": "gaussian", "depth_noise": "none",
               "depth_quantization": true, "rgb_noise": 2, "grazing_limit_deg": 80, "depth_range_m": [0.5, 4]},
    "light": {"direction": [0, 0, -2], "ambient": 0.5, "intensity": 0.8},
    "floor": {"color": [10, 20, 30]},
    "shelves": [{"center": [1, 2, 0.4], "size": [0.5, 1, 0.8], "yaw_deg": 90, "color": [1, 2, 3]}],
    "objects": [{"id": "c", "shape": "cylinder", "position": [0, 0, 0.1], "orientation": "standing", "radius": 0.05,
                 "length": 0.3, "yaw_deg": 10, "color": [0, 255, 0]},
                {"id": "b", "shape": "box", "position": [1, 0, 0.05], "size": [0.1, 0.2, 0.1]},
                {"id": "s", "shape": "sphere", "position": [2, 0, 0.05], "radius": 0.05},
                {"id": "e", "shape": "ellipsoid", "orientation": "standing", "position": [3, 0, 0.03],
                 "radius": 0.04, "length": 0.06}],
    "drone": {"start": [0.5, 0.5, 0], "scan_altitude_m": 2.5, "scan_area": [0, 0, 4, 3]}
  })",
                                  "w.json");
  EXPECT_EQ(w.camera.width, 320);
  EXPECT_EQ(w.camera.fy, 301);
  EXPECT_EQ(w.camera.depth_delay_ms, -4);
  EXPECT_EQ(w.camera.depth_jitter, sim::JitterKind::Gaussian);
  EXPECT_EQ(w.camera.depth_noise, sim::DepthNoise::None);
  EXPECT_TRUE(w.camera.depth_quantization);
  EXPECT_EQ(w.camera.depth_range_m[1], 4);
  EXPECT_NEAR(w.light.direction.z(), -1.0, 1e-12);
  EXPECT_EQ(w.floor.color[2], 30);
  ASSERT_EQ(w.shelves.size(), 1u);
  EXPECT_EQ(w.shelves[0].yaw_deg, 90);
  ASSERT_EQ(w.objects.size(), 4u);
  EXPECT_TRUE(w.objects[0].standing);
  EXPECT_EQ(w.objects[0].length, 0.3);
  EXPECT_EQ(w.objects[1].shape, sim::Shape::Box);
  EXPECT_EQ(w.objects[1].size.y(), 0.2);
  EXPECT_EQ(w.objects[2].shape, sim::Shape::Sphere);
  EXPECT_EQ(w.objects[3].shape, sim::Shape::Ellipsoid);
  EXPECT_TRUE(w.objects[3].standing);
  EXPECT_EQ(w.objects[3].length, 0.06);
  EXPECT_EQ(sim::object_axis(w.objects[3]), Eigen::Vector3d::UnitZ());
  const auto j = sim::objects_json(w);
  EXPECT_EQ(j[3]["shape"], "ellipsoid");
  EXPECT_EQ(j[3]["orientation"], "standing");
  EXPECT_EQ(j[3]["length"], 0.06);
  EXPECT_EQ(w.drone.scan_area[3], 3);
  EXPECT_EQ(w.drone.scan_altitude_m, 2.5);
}

TEST(SimWorld, UnknownKeyNamesThePointerAndTheValidKeys) {
  auto p = problems_of(R"({"camera": {"widht": 640}, "lights": {}})");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_TRUE(has(p, "w.json:/camera/widht: unknown key `widht`; valid keys: width, height, fx"));
  EXPECT_TRUE(has(
      p, "w.json:/lights: unknown key `lights`; valid keys: camera, light, floor, shelves, objects, drone"));
}

TEST(SimWorld, WrongTypesAndRangesAreAllReported) {
  auto p = problems_of(R"({
    "camera": {"width": "640", "fx": -5, "depth_noise": "gazebo", "height": 480.5},
    "floor": {"color": [300, 0]},
    "objects": [{"id": "a", "shape": "cylinder", "position": [0, 0, "x"], "radius": 0},
                {"id": "a", "shape": "sphere", "position": [1, 0, 0], "length": 0.2},
                {"shape": "cone", "position": [0, 0, 0]}],
    "drone": {"scan_area": [1, 0, 0, 1]}
  })");
  EXPECT_TRUE(has(p, "w.json:/camera/width: expected an integer, got a string"))
      << ::testing::PrintToString(p);
  EXPECT_TRUE(has(p, "w.json:/camera/height: expected an integer, got 480.5"));
  EXPECT_TRUE(has(p, "w.json:/camera/fx: -5 is out of range [1, 100000]"));
  EXPECT_TRUE(has(p, "w.json:/camera/depth_noise: `gazebo` is not one of: none, kinect"));
  EXPECT_TRUE(has(p, "w.json:/floor/color: expected [r, g, b]"));
  EXPECT_TRUE(has(p, "w.json:/objects/0/position/2: expected a number, got a string"));
  EXPECT_TRUE(has(p, "w.json:/objects/0/radius: 0 is out of range (0, 100]"));
  EXPECT_TRUE(has(p, "w.json:/objects/1/id: duplicate object id `a`"));
  EXPECT_TRUE(has(p,
                  "w.json:/objects/1/length: unknown key `length`; valid keys: id, shape, color, position, "
                  "yaw_deg, radius"));
  EXPECT_TRUE(has(p, "w.json:/objects/2/shape: `cone` is not one of: cylinder, box, sphere, ellipsoid"));
  EXPECT_TRUE(has(p, "w.json:/objects/2: missing `id`"));
  EXPECT_TRUE(has(p, "w.json:/drone/scan_area: expected [xmin, ymin, xmax, ymax] with xmin < xmax"));
  EXPECT_EQ(p.size(), 12u) << ::testing::PrintToString(p);
}

TEST(SimWorld, NotJsonGivesLineAndColumn) {
  auto p = problems_of("{\n  \"camera\": {\n    \"width\": 640,\n  }\n}\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(has(p, "w.json:4:3: not valid JSON")) << p[0];
  p = problems_of("[1, 2]");
  EXPECT_TRUE(has(p, "w.json:/: expected an object, got an array"));
}

TEST(SimWorld, MissingFileIsAWorldError) {
  EXPECT_THROW(sim::load_world("/nonexistent/world.json"), sim::WorldError);
}

TEST(SimWorld, ShippedWorldsParseAndMatchTheBuiltIns) {
  for (const auto& name : sim::builtin_world_names()) {
    std::string path = std::string(GF_SOURCE_DIR) + "/examples/worlds/" + name + ".json";
    sim::World file = sim::load_world(path), built = sim::builtin_world(name);
    EXPECT_EQ(sim::objects_json(file), sim::objects_json(built)) << name;
    EXPECT_EQ(file.shelves.size(), built.shelves.size());
  }
  EXPECT_THROW(sim::builtin_world("nope"), sim::WorldError);
  sim::World m = sim::builtin_world("mission");
  int lying = 0, standing = 0, red = 0;
  for (const auto& o : m.objects) {
    if (o.shape != sim::Shape::Cylinder) continue;
    (o.standing ? standing : lying)++;
    red += o.color[0] > 150 && o.color[1] < 80;
    EXPECT_EQ(o.radius, 0.04);
    EXPECT_EQ(o.length, 0.20);
    if (!o.standing) {
      EXPECT_DOUBLE_EQ(o.position.z(), o.radius) << o.id << " must rest on the floor";
    }
  }
  EXPECT_EQ(lying, 2);
  EXPECT_EQ(standing, 3);
  EXPECT_EQ(red, 5);
  // Two standing cylinders within 15 cm of a shelf edge, one farther than that from every edge.
  int near_edge = 0, far = 0;
  for (const auto& o : m.objects) {
    if (o.shape != sim::Shape::Cylinder || !o.standing) continue;
    for (const auto& s : m.shelves)
      if (std::abs(o.position.z() - o.length / 2 - sim::shelf_top_z(s)) < 1e-9) {
        double d = sim::distance_to_shelf_edge(s, o.position);
        near_edge += d <= 0.15;
        far += d > 0.30;
      }
  }
  EXPECT_EQ(near_edge, 2);
  EXPECT_EQ(far, 1);
}

TEST(SimWorld, ObjectGroundTruth) {
  sim::World w = sim::parse_world(R"({"objects": [
    {"id": "l", "shape": "cylinder", "position": [1, 2, 0.04], "yaw_deg": 90},
    {"id": "s", "shape": "cylinder", "position": [0, 0, 0.1], "orientation": "standing"}]})",
                                  "w.json");
  EXPECT_TRUE(sim::object_axis(w.objects[0]).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  EXPECT_TRUE(sim::object_axis(w.objects[1]).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  EXPECT_EQ(sim::object_index(w, "s"), 1);
  EXPECT_EQ(sim::object_index(w, "x"), -1);
  auto j = sim::objects_json(w);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["id"], "l");
  EXPECT_EQ(j[0]["orientation"], "lying");
  EXPECT_NEAR(j[0]["axis"][1].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(j[1]["radius"], 0.04);
  EXPECT_EQ(j[1]["length"], 0.2);
  sim::Shelf s;
  s.center = {2, 0, 0.4};
  s.size = {0.5, 1.2, 0.8};
  Eigen::Vector3d e;
  EXPECT_NEAR(sim::distance_to_shelf_edge(s, {1.82, -0.3, 0.9}, &e), 0.07, 1e-12);
  EXPECT_TRUE(e.isApprox(Eigen::Vector3d(1.75, -0.3, 0.8), 1e-12));
}

TEST(SimWorld, CameraPathInterpolatesAndHovers) {
  sim::CameraPath p = sim::CameraPath::parse(R"([
    {"t": 0, "position": [0, 0, 1], "rpy_deg": [0, 0, 0]},
    {"t": 2, "position": [2, 0, 1], "rpy_deg": [0, 0, 90]}])",
                                             "p.json");
  Eigen::Isometry3d mid = p.at(1.0);
  EXPECT_TRUE(mid.translation().isApprox(Eigen::Vector3d(1, 0, 1), 1e-12));
  Eigen::Isometry3d expect = sim::camera_pose({1, 0, 1}, {0, 0, 45});
  EXPECT_TRUE(mid.linear().isApprox(expect.linear(), 1e-9));
  EXPECT_TRUE(p.at(-1).isApprox(p.at(0)));
  EXPECT_TRUE(p.at(5).isApprox(sim::camera_pose({2, 0, 1}, {0, 0, 90})));
  // Looking straight down: the optical axis is world -z.
  EXPECT_TRUE(p.at(0).linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  sim::World w = sim::builtin_world("two_cylinders");
  Eigen::Isometry3d h = sim::CameraPath::hover(w).at(3.0);
  EXPECT_TRUE(h.translation().isApprox(Eigen::Vector3d(1, 1, 1.5), 1e-12));

  try {
    sim::CameraPath::parse(
        R"([{"t": 1, "position": [0, 0]}, {"t": 0.5, "position": [0, 0, 1], "rpy": [0, 0, 0]}])", "p.json");
    FAIL() << "expected a WorldError";
  } catch (const sim::WorldError& e) {
    EXPECT_TRUE(has(e.problems(), "p.json:/0/position: expected an array of 3 numbers"));
    EXPECT_TRUE(has(e.problems(), "p.json:/1/rpy: unknown key `rpy`; valid keys: t, position, rpy_deg"));
  }
}

TEST(SimWorld, MutatedWorldsNeverCrashTheParser) {
  // A smoke version of the fuzz target: byte flips, truncations and insertions of the mission world.
  std::string base = R"({"camera": {"width": 64, "height": 48, "depth_range_m": [0.1, 5]},
    "shelves": [{"center": [1, 2, 0.4], "size": [0.5, 1, 0.8]}],
    "objects": [{"id": "a", "shape": "cylinder", "position": [0, 0, 0.04], "color": [200, 30, 30]},
                {"id": "b", "shape": "box", "position": [1, 0, 0.05], "size": [0.1, 0.2, 0.1]}],
    "drone": {"scan_area": [0, 0, 2, 2]}})";
  const std::string alphabet = "{}[]\",:0123456789.-eE truefalsnul\\/";
  uint64_t x = 12345;
  auto next = [&] { return (x = x * 6364136223846793005ull + 1442695040888963407ull) >> 33; };
  int parsed = 0, rejected = 0;
  for (int i = 0; i < 3000; ++i) {
    std::string t = base;
    for (int k = 0, n = int(1 + next() % 4); k < n; ++k) {
      std::size_t at = next() % t.size();
      switch (next() % 3) {
        case 0:
          t[at] = alphabet[next() % alphabet.size()];
          break;
        case 1:
          t.erase(at, 1 + next() % 8);
          break;
        default:
          t.insert(at, 1, alphabet[next() % alphabet.size()]);
      }
      if (t.empty()) t.push_back('{');
    }
    try {
      sim::parse_world(t, "m.json");
      ++parsed;
    } catch (const sim::WorldError& e) {
      ASSERT_FALSE(e.problems().empty());
      for (const auto& p : e.problems()) ASSERT_EQ(p.rfind("m.json:", 0), 0u) << p;
      ++rejected;
    }
  }
  EXPECT_GT(parsed, 50);
  EXPECT_GT(rejected, 1000);
}
