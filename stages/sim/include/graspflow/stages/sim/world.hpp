// World files: the JSON description of a simulated scene (issue 3), parsed into plain values.
//
// Top-level keys, all optional, nothing else allowed:
//   camera   width, height, fx, fy, cx, cy (640, 480, 525, 525, 319.5, 239.5), rate_hz (30),
//            depth_delay_ms (10: depth stamp = rgb stamp + this), depth_jitter_ms (2), depth_jitter
//            ("uniform": +-jitter, or "gaussian": sigma = jitter), depth_noise ("kinect" or "none"),
//            depth_quantization (false: Kinect disparity steps of 1/8 px), rgb_noise (0: sigma, 0-255 units),
//            grazing_limit_deg (78: depth missing beyond this angle between ray and normal),
//            depth_range_m ([0.1, 10]: outside it depth is missing; kinect noise only)
//   light    direction ([0.3, 0.2, -1]: the way the light travels, world frame), ambient (0.35, 0-1),
//            intensity (1: scales the whole image)
//   floor    color ([140, 140, 140])
//   shelves  [{center [x,y,z] (box centre), size [sx,sy,sz], yaw_deg (0), color ([170,150,120])}]
//   objects  [{id, shape "cylinder"|"box"|"sphere"|"ellipsoid", color ([200,30,30]), position [x,y,z]
//             (centre), yaw_deg (0), and per shape: cylinder orientation "lying"|"standing" ("lying"), radius
//             (0.04), length (0.20); box size ([0.1,0.1,0.1]); sphere radius (0.04); ellipsoid (a spheroid:
//             fruit, a ball squashed or drawn out) the cylinder's three, its cross-section a circle of
//             `radius` and `length` its extent along its axis (longer than 2 radius: a lemon, a pepper;
//             shorter: an apple, a tomato)}]
//   drone    start ([0,0,0]), scan_altitude_m (1.5), scan_area [xmin, ymin, xmax, ymax] ([-1,-1,1,1])
// World frame: x, y on the floor (z = 0), z up, metres; colours RGB 0-255. A lying cylinder's axis is
// horizontal at yaw_deg from +x; a standing one's is vertical. Rendering takes what is given: a lying
// cylinder rests on the floor when position.z == radius, which is the world author's job.
//
// parse_world() reports EVERY problem at once in one WorldError, one line each, as
// `file:/json/pointer: what` (unknown keys with the valid ones, wrong types, values out of range, duplicate
// object ids), or `file:line:column: not valid JSON: ...`. This file depends on nlohmann-json, Eigen and
// types.hpp only, so a fuzzer can compile world.cpp alone.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace gf::sim {

// Every problem of a world (or camera path) file, one `file:/pointer: what` line each.
class WorldError : public std::runtime_error {
 public:
  explicit WorldError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

using Color = std::array<int, 3>;  // RGB 0-255

enum class DepthNoise { None, Kinect };
enum class JitterKind { Uniform, Gaussian };
enum class Shape { Cylinder, Box, Sphere, Ellipsoid };
const char* to_string(DepthNoise n);
const char* to_string(JitterKind j);
const char* to_string(Shape s);

struct CameraConfig {
  int width = 640, height = 480;
  double fx = 525, fy = 525, cx = 319.5, cy = 239.5;
  double rate_hz = 30;
  double depth_delay_ms = 10;
  double depth_jitter_ms = 2;
  JitterKind depth_jitter = JitterKind::Uniform;
  DepthNoise depth_noise = DepthNoise::Kinect;
  bool depth_quantization = false;
  double rgb_noise = 0;
  double grazing_limit_deg = 78;
  std::array<double, 2> depth_range_m{0.1, 10.0};
};

struct Light {
  Eigen::Vector3d direction{0.3, 0.2, -1.0};  // unit after parsing
  double ambient = 0.35;
  double intensity = 1.0;
};

struct Floor {
  Color color{140, 140, 140};
};

struct Shelf {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // box centre
  Eigen::Vector3d size{1.0, 0.4, 0.8};               // full extents along the shelf's own x, y, z
  double yaw_deg = 0;
  Color color{170, 150, 120};
};

struct Object {
  std::string id;
  Shape shape = Shape::Cylinder;
  Color color{200, 30, 30};
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // centre
  bool standing = false;                               // cylinders: axis vertical
  double yaw_deg = 0;
  double radius = 0.04;                 // cylinder, sphere, ellipsoid (m)
  double length = 0.20;                 // cylinder, ellipsoid: extent along the axis (m)
  Eigen::Vector3d size{0.1, 0.1, 0.1};  // box (m)
};

struct Drone {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  double scan_altitude_m = 1.5;
  std::array<double, 4> scan_area{-1, -1, 1, 1};  // xmin, ymin, xmax, ymax
};

struct World {
  std::string file;  // where it came from ("" when built in code)
  CameraConfig camera;
  Light light;
  Floor floor;
  std::vector<Shelf> shelves;
  std::vector<Object> objects;
  Drone drone;
};

// Parse a world from JSON text; `file` names it in errors. Throws WorldError listing every problem.
World parse_world(const std::string& text, const std::string& file);
// Read and parse a world file (a missing file is a WorldError too).
World load_world(const std::string& path);
// JSON text to a tree; a syntax error is a WorldError `file:line:column: not valid JSON: ...`.
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

// Ground truth of one object. Object frame: origin at the centre, rotated by yaw_deg about world z.
// The axis: a lying cylinder's or ellipsoid's (cos yaw, sin yaw, 0); a standing one's, a sphere's (0, 0, 1);
// a box's own x axis.
Eigen::Vector3d object_axis(const Object& o);
Eigen::Isometry3d object_pose(const Object& o);  // T_world_object
// Index of the object with this id in world.objects, or -1.
int object_index(const World& w, const std::string& id);

// The top face of a shelf and the horizontal distance from a point (inside the top face, seen from above)
// to the face's nearest edge; `edge_point` receives that edge point (at the top height).
double shelf_top_z(const Shelf& s);
double distance_to_shelf_edge(const Shelf& s, const Eigen::Vector3d& p,
                              Eigen::Vector3d* edge_point = nullptr);

// objects.json content (an array): per object id, shape, color, position, yaw_deg, axis, pose
// {t, q_xyzw}, and the shape's fields (radius, length, orientation / size).
nlohmann::json objects_json(const World& w);

// The world as a world file's JSON (every key written, defaults included): parse_world() of its dump gives
// the same world back (the light direction is stored unit length, so it comes back within 1 ulp).
nlohmann::json world_json(const World& w);

// The worlds of examples/worlds/, compiled in: "two_cylinders" (the default), "shelf", "mission".
World builtin_world(const std::string& name);
std::vector<std::string> builtin_world_names();

}  // namespace gf::sim
