// World-file parser: every problem collected as `file:/pointer: what`, then one WorldError.
// Depends on nlohmann-json, Eigen and the world header only (the fuzz target compiles this file alone).
#include "graspflow/stages/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace gf::sim {

using nlohmann::json;

static std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += (s.empty() ? "" : "\n") + l;
  return s;
}

WorldError::WorldError(std::vector<std::string> problems)
    : std::runtime_error(join_lines(problems)), problems_(std::move(problems)) {}

const char* to_string(DepthNoise n) {
  return n == DepthNoise::Kinect ? "kinect" : "none";
}
const char* to_string(JitterKind j) {
  return j == JitterKind::Gaussian ? "gaussian" : "uniform";
}
const char* to_string(Shape s) {
  return s == Shape::Box         ? "box"
         : s == Shape::Sphere    ? "sphere"
         : s == Shape::Ellipsoid ? "ellipsoid"
                                 : "cylinder";
}

namespace {

std::string escape_key(const std::string& k) {
  std::string r;
  for (char c : k) r += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
  return r;
}

const char* type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::number_float:
      return "a number";
    default:
      return "an integer";
  }
}

std::string num_str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Reads values out of a JSON tree, recording every problem with its pointer; a bad value keeps the default.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  void problem(const std::string& ptr, const std::string& what) {
    problems_.push_back(file_ + ":" + (ptr.empty() ? "/" : ptr) + ": " + what);
  }
  std::vector<std::string>& problems() { return problems_; }

  // True when j is an object; reports keys outside `valid`, listing the valid ones.
  bool object(const json& j, const std::string& ptr, const std::vector<std::string>& valid) {
    if (!j.is_object()) {
      problem(ptr, std::string("expected an object, got ") + type_name(j));
      return false;
    }
    for (const auto& [k, v] : j.items()) {
      if (std::find(valid.begin(), valid.end(), k) != valid.end()) continue;
      std::string list;
      for (const auto& s : valid) list += (list.empty() ? "" : ", ") + s;
      problem(ptr + "/" + escape_key(k), "unknown key `" + k + "`; valid keys: " + list);
    }
    return true;
  }

  void number(const json& j, const std::string& ptr, const char* key, double& out, double lo, double hi,
              bool open_lo = false) {
    if (!j.contains(key)) return;
    const json& v = j[key];
    std::string p = ptr + "/" + key;
    if (!v.is_number()) return problem(p, std::string("expected a number, got ") + type_name(v));
    double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi || (open_lo && x == lo))
      return problem(p, num_str(x) + " is out of range " + (open_lo ? "(" : "[") + num_str(lo) + ", " +
                            num_str(hi) + "]");
    out = x;
  }

  void integer(const json& j, const std::string& ptr, const char* key, int& out, int lo, int hi) {
    if (!j.contains(key)) return;
    const json& v = j[key];
    std::string p = ptr + "/" + key;
    if (!v.is_number()) return problem(p, std::string("expected an integer, got ") + type_name(v));
    double x = v.get<double>();
    if (x != std::floor(x)) return problem(p, "expected an integer, got " + num_str(x));
    if (x < lo || x > hi)
      return problem(
          p, num_str(x) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out = int(x);
  }

  void boolean(const json& j, const std::string& ptr, const char* key, bool& out) {
    if (!j.contains(key)) return;
    if (!j[key].is_boolean())
      return problem(ptr + "/" + key, std::string("expected true or false, got ") + type_name(j[key]));
    out = j[key].get<bool>();
  }

  // Returns the index of the chosen string in `choices`, or -1 (absent or bad, reported).
  int choice(const json& j, const std::string& ptr, const char* key,
             const std::vector<std::string>& choices) {
    if (!j.contains(key)) return -1;
    const json& v = j[key];
    std::string p = ptr + "/" + key;
    std::string list;
    for (const auto& s : choices) list += (list.empty() ? "" : ", ") + s;
    if (!v.is_string()) {
      problem(p, std::string("expected a string (one of: ") + list + "), got " + type_name(v));
      return -1;
    }
    auto it = std::find(choices.begin(), choices.end(), v.get<std::string>());
    if (it == choices.end()) {
      problem(p, "`" + v.get<std::string>() + "` is not one of: " + list);
      return -1;
    }
    return int(it - choices.begin());
  }

  // A fixed-length array of numbers in [lo, hi]; false (and reported) when bad.
  template <std::size_t N>
  bool numbers(const json& j, const std::string& ptr, const char* key, std::array<double, N>& out, double lo,
               double hi, bool open_lo = false) {
    if (!j.contains(key)) return false;
    const json& v = j[key];
    std::string p = ptr + "/" + key;
    if (!v.is_array() || v.size() != N) {
      problem(p, "expected an array of " + std::to_string(N) + " numbers, got " +
                     (v.is_array() ? "an array of " + std::to_string(v.size()) : std::string(type_name(v))));
      return false;
    }
    std::array<double, N> tmp{};
    bool ok = true;
    for (std::size_t i = 0; i < N; ++i) {
      std::string pi = p + "/" + std::to_string(i);
      if (!v[i].is_number()) {
        problem(pi, std::string("expected a number, got ") + type_name(v[i]));
        ok = false;
        continue;
      }
      double x = v[i].get<double>();
      if (!std::isfinite(x) || x < lo || x > hi || (open_lo && x == lo)) {
        problem(pi, num_str(x) + " is out of range " + (open_lo ? "(" : "[") + num_str(lo) + ", " +
                        num_str(hi) + "]");
        ok = false;
        continue;
      }
      tmp[i] = x;
    }
    if (ok) out = tmp;
    return ok;
  }

  bool vec3(const json& j, const std::string& ptr, const char* key, Eigen::Vector3d& out, double lo = -1e4,
            double hi = 1e4, bool open_lo = false) {
    std::array<double, 3> a{out.x(), out.y(), out.z()};
    if (!numbers(j, ptr, key, a, lo, hi, open_lo)) return false;
    out = {a[0], a[1], a[2]};
    return true;
  }

  void color(const json& j, const std::string& ptr, Color& out) {
    if (!j.contains("color")) return;
    const json& v = j["color"];
    std::string p = ptr + "/color";
    if (!v.is_array() || v.size() != 3) {
      problem(p, "expected [r, g, b] (integers 0-255), got " +
                     (v.is_array() ? "an array of " + std::to_string(v.size()) : std::string(type_name(v))));
      return;
    }
    Color c = out;
    bool ok = true;
    for (std::size_t i = 0; i < 3; ++i) {
      std::string pi = p + "/" + std::to_string(i);
      double x = v[i].is_number() ? v[i].get<double>() : -1;
      if (!v[i].is_number() || x != std::floor(x)) {
        problem(pi, "expected an integer 0-255, got " + (v[i].is_number() ? num_str(x) : type_name(v[i])));
        ok = false;
      } else if (x < 0 || x > 255) {
        problem(pi, num_str(x) + " is out of range [0, 255]");
        ok = false;
      } else {
        c[i] = int(x);
      }
    }
    if (ok) out = c;
  }

  void require(const json& j, const std::string& ptr, const char* key, const char* what) {
    if (!j.contains(key)) problem(ptr, std::string("missing `") + key + "` (" + what + ")");
  }

 private:
  std::string file_;
  std::vector<std::string> problems_;
};

void read_camera(Reader& r, const json& j, CameraConfig& c) {
  const std::string p = "/camera";
  if (!r.object(j, p,
                {"width", "height", "fx", "fy", "cx", "cy", "rate_hz", "depth_delay_ms", "depth_jitter_ms",
                 "depth_jitter", "depth_noise", "depth_quantization", "rgb_noise", "grazing_limit_deg",
                 "depth_range_m"}))
    return;
  r.integer(j, p, "width", c.width, 8, 8192);
  r.integer(j, p, "height", c.height, 8, 8192);
  r.number(j, p, "fx", c.fx, 1, 1e5);
  r.number(j, p, "fy", c.fy, 1, 1e5);
  r.number(j, p, "cx", c.cx, -1e4, 1e4);
  r.number(j, p, "cy", c.cy, -1e4, 1e4);
  r.number(j, p, "rate_hz", c.rate_hz, 0, 1000, true);
  r.number(j, p, "depth_delay_ms", c.depth_delay_ms, -100, 100);
  r.number(j, p, "depth_jitter_ms", c.depth_jitter_ms, 0, 50);
  if (int k = r.choice(j, p, "depth_jitter", {"uniform", "gaussian"}); k >= 0) c.depth_jitter = JitterKind(k);
  if (int k = r.choice(j, p, "depth_noise", {"none", "kinect"}); k >= 0) c.depth_noise = DepthNoise(k);
  r.boolean(j, p, "depth_quantization", c.depth_quantization);
  r.number(j, p, "rgb_noise", c.rgb_noise, 0, 50);
  r.number(j, p, "grazing_limit_deg", c.grazing_limit_deg, 45, 90);
  std::array<double, 2> range = c.depth_range_m;
  if (r.numbers(j, p, "depth_range_m", range, 0, 100)) {
    if (range[0] >= range[1])
      r.problem(p + "/depth_range_m", "expected [min, max] with min < max");
    else
      c.depth_range_m = range;
  }
}

void read_light(Reader& r, const json& j, Light& l) {
  const std::string p = "/light";
  if (!r.object(j, p, {"direction", "ambient", "intensity"})) return;
  Eigen::Vector3d d = l.direction;
  if (r.vec3(j, p, "direction", d, -1e3, 1e3)) {
    if (d.norm() < 1e-9)
      r.problem(p + "/direction", "the direction must not be the zero vector");
    else
      l.direction = d;
  }
  r.number(j, p, "ambient", l.ambient, 0, 1);
  r.number(j, p, "intensity", l.intensity, 0, 10);
}

void read_shelf(Reader& r, const json& j, const std::string& p, Shelf& s) {
  if (!r.object(j, p, {"center", "size", "yaw_deg", "color"})) return;
  r.require(j, p, "center", "box centre [x, y, z], m");
  r.require(j, p, "size", "box extents [sx, sy, sz], m");
  r.vec3(j, p, "center", s.center);
  r.vec3(j, p, "size", s.size, 0, 1e3, true);
  r.number(j, p, "yaw_deg", s.yaw_deg, -360, 360);
  r.color(j, p, s.color);
}

void read_object(Reader& r, const json& j, const std::string& p, Object& o) {
  static const std::vector<std::string> common{"id", "shape", "color", "position", "yaw_deg"};
  if (!j.is_object()) {
    r.object(j, p, {});
    return;
  }
  int shape = r.choice(j, p, "shape", {"cylinder", "box", "sphere", "ellipsoid"});
  if (!j.contains("shape")) r.problem(p, "missing `shape` (one of: cylinder, box, sphere, ellipsoid)");
  std::vector<std::string> valid = common;
  if (shape >= 0) o.shape = Shape(shape);
  if (shape < 0 || o.shape == Shape::Cylinder || o.shape == Shape::Ellipsoid)
    valid.insert(valid.end(), {"orientation", "radius", "length"});
  if (shape < 0 || o.shape == Shape::Box) valid.push_back("size");
  if (shape < 0 || o.shape == Shape::Sphere) valid.push_back("radius");
  r.object(j, p, valid);
  if (!j.contains("id")) {
    r.problem(p, "missing `id` (a unique name)");
  } else if (!j["id"].is_string() || j["id"].get<std::string>().empty()) {
    r.problem(p + "/id", std::string("expected a non-empty string, got ") +
                             (j["id"].is_string() ? "an empty string" : type_name(j["id"])));
  } else {
    o.id = j["id"].get<std::string>();
  }
  r.require(j, p, "position", "the object's centre [x, y, z], m");
  r.vec3(j, p, "position", o.position);
  r.color(j, p, o.color);
  r.number(j, p, "yaw_deg", o.yaw_deg, -360, 360);
  const bool axial = o.shape == Shape::Cylinder || o.shape == Shape::Ellipsoid;
  if (axial || o.shape == Shape::Sphere) r.number(j, p, "radius", o.radius, 0, 100, true);
  if (axial) {
    r.number(j, p, "length", o.length, 0, 100, true);
    if (int k = r.choice(j, p, "orientation", {"lying", "standing"}); k >= 0) o.standing = k == 1;
  }
  if (o.shape == Shape::Box) r.vec3(j, p, "size", o.size, 0, 1e3, true);
}

void read_drone(Reader& r, const json& j, Drone& d) {
  const std::string p = "/drone";
  if (!r.object(j, p, {"start", "scan_altitude_m", "scan_area"})) return;
  r.vec3(j, p, "start", d.start);
  r.number(j, p, "scan_altitude_m", d.scan_altitude_m, 0, 100, true);
  std::array<double, 4> a = d.scan_area;
  if (r.numbers(j, p, "scan_area", a, -1e4, 1e4)) {
    if (a[0] >= a[2] || a[1] >= a[3])
      r.problem(p + "/scan_area", "expected [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax");
    else
      d.scan_area = a;
  }
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // e.byte is the 1-based offset of the offending character; turn it into line:column.
    std::size_t upto = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < upto; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    if (auto k = what.find("]: "); k != std::string::npos) what = what.substr(k + 3);
    throw WorldError(
        {file + ":" + std::to_string(line) + ":" + std::to_string(col) + ": not valid JSON: " + what});
  } catch (const json::exception& e) {  // e.g. out_of_range 406: a number too large for a double
    std::string what = e.what();
    if (auto k = what.find("] "); k != std::string::npos) what = what.substr(k + 2);
    throw WorldError({file + ": not valid JSON: " + what});
  }
}

World parse_world(const std::string& text, const std::string& file) {
  json root = parse_json_text(text, file);
  World w;
  w.file = file;
  Reader r(file);
  if (!r.object(root, "", {"camera", "light", "floor", "shelves", "objects", "drone"}))
    throw WorldError(r.problems());
  if (root.contains("camera")) read_camera(r, root["camera"], w.camera);
  if (root.contains("light")) read_light(r, root["light"], w.light);
  w.light.direction.normalize();
  if (root.contains("floor") && r.object(root["floor"], "/floor", {"color"}))
    r.color(root["floor"], "/floor", w.floor.color);
  auto list = [&](const char* key, auto&& each) {
    if (!root.contains(key)) return;
    const json& a = root[key];
    if (!a.is_array())
      return r.problem(std::string("/") + key, std::string("expected an array, got ") + type_name(a));
    for (std::size_t i = 0; i < a.size(); ++i) each(a[i], std::string("/") + key + "/" + std::to_string(i));
  };
  list("shelves", [&](const json& j, const std::string& p) {
    Shelf s;
    read_shelf(r, j, p, s);
    w.shelves.push_back(s);
  });
  std::set<std::string> ids;
  list("objects", [&](const json& j, const std::string& p) {
    Object o;
    read_object(r, j, p, o);
    if (!o.id.empty() && !ids.insert(o.id).second) r.problem(p + "/id", "duplicate object id `" + o.id + "`");
    w.objects.push_back(o);
  });
  if (root.contains("drone")) read_drone(r, root["drone"], w.drone);
  if (!r.problems().empty()) throw WorldError(r.problems());
  return w;
}

World load_world(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw WorldError({path + ": cannot open the world file"});
  std::stringstream s;
  s << f.rdbuf();
  return parse_world(s.str(), path);
}

Eigen::Vector3d object_axis(const Object& o) {
  double y = o.yaw_deg * M_PI / 180.0;
  if ((o.shape != Shape::Box && o.standing) || o.shape == Shape::Sphere) return Eigen::Vector3d::UnitZ();
  return {std::cos(y), std::sin(y), 0.0};
}

Eigen::Isometry3d object_pose(const Object& o) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = o.position;
  T.linear() = Eigen::AngleAxisd(o.yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

int object_index(const World& w, const std::string& id) {
  for (std::size_t i = 0; i < w.objects.size(); ++i)
    if (w.objects[i].id == id) return int(i);
  return -1;
}

double shelf_top_z(const Shelf& s) {
  return s.center.z() + 0.5 * s.size.z();
}

double distance_to_shelf_edge(const Shelf& s, const Eigen::Vector3d& p, Eigen::Vector3d* edge_point) {
  double y = s.yaw_deg * M_PI / 180.0, c = std::cos(y), sn = std::sin(y);
  Eigen::Vector2d d = p.head<2>() - s.center.head<2>();
  Eigen::Vector2d local{c * d.x() + sn * d.y(), -sn * d.x() + c * d.y()};  // in the shelf's frame
  double hx = 0.5 * s.size.x(), hy = 0.5 * s.size.y();
  // Distances to the four edges of the top rectangle (negative outside); the nearest wins.
  double dist[4] = {hx - local.x(), hx + local.x(), hy - local.y(), hy + local.y()};
  int k = int(std::min_element(dist, dist + 4) - dist);
  Eigen::Vector2d e = local;
  if (k == 0) e.x() = hx;
  if (k == 1) e.x() = -hx;
  if (k == 2) e.y() = hy;
  if (k == 3) e.y() = -hy;
  if (edge_point) {
    Eigen::Vector2d wxy =
        s.center.head<2>() + Eigen::Vector2d{c * e.x() - sn * e.y(), sn * e.x() + c * e.y()};
    *edge_point = {wxy.x(), wxy.y(), shelf_top_z(s)};
  }
  return dist[k];
}

json objects_json(const World& w) {
  json a = json::array();
  for (const auto& o : w.objects) {
    Eigen::Isometry3d T = object_pose(o);
    Eigen::Quaterniond q(T.linear());
    Eigen::Vector3d ax = object_axis(o);
    json j{{"id", o.id},
           {"shape", to_string(o.shape)},
           {"color", o.color},
           {"position", {o.position.x(), o.position.y(), o.position.z()}},
           {"yaw_deg", o.yaw_deg},
           {"axis", {ax.x(), ax.y(), ax.z()}},
           {"pose",
            {{"t", {o.position.x(), o.position.y(), o.position.z()}},
             {"q_xyzw", {q.x(), q.y(), q.z(), q.w()}}}}};
    if (o.shape == Shape::Cylinder || o.shape == Shape::Ellipsoid) {
      j["orientation"] = o.standing ? "standing" : "lying";
      j["radius"] = o.radius;
      j["length"] = o.length;
    } else if (o.shape == Shape::Sphere) {
      j["radius"] = o.radius;
    } else {
      j["size"] = {o.size.x(), o.size.y(), o.size.z()};
    }
    a.push_back(j);
  }
  return a;
}

json world_json(const World& w) {
  auto v3 = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  const CameraConfig& c = w.camera;
  json j;
  j["camera"] = {{"width", c.width},
                 {"height", c.height},
                 {"fx", c.fx},
                 {"fy", c.fy},
                 {"cx", c.cx},
                 {"cy", c.cy},
                 {"rate_hz", c.rate_hz},
                 {"depth_delay_ms", c.depth_delay_ms},
                 {"depth_jitter_ms", c.depth_jitter_ms},
                 {"depth_jitter", to_string(c.depth_jitter)},
                 {"depth_noise", to_string(c.depth_noise)},
                 {"depth_quantization", c.depth_quantization},
                 {"rgb_noise", c.rgb_noise},
                 {"grazing_limit_deg", c.grazing_limit_deg},
                 {"depth_range_m", c.depth_range_m}};
  j["light"] = {
      {"direction", v3(w.light.direction)}, {"ambient", w.light.ambient}, {"intensity", w.light.intensity}};
  j["floor"] = {{"color", w.floor.color}};
  j["shelves"] = json::array();
  for (const auto& s : w.shelves)
    j["shelves"].push_back(
        {{"center", v3(s.center)}, {"size", v3(s.size)}, {"yaw_deg", s.yaw_deg}, {"color", s.color}});
  j["objects"] = json::array();
  for (const auto& o : w.objects) {
    json e{{"id", o.id},
           {"shape", to_string(o.shape)},
           {"color", o.color},
           {"position", v3(o.position)},
           {"yaw_deg", o.yaw_deg}};
    if (o.shape == Shape::Cylinder || o.shape == Shape::Ellipsoid) {
      e["orientation"] = o.standing ? "standing" : "lying";
      e["radius"] = o.radius;
      e["length"] = o.length;
    } else if (o.shape == Shape::Sphere) {
      e["radius"] = o.radius;
    } else {
      e["size"] = v3(o.size);
    }
    j["objects"].push_back(e);
  }
  j["drone"] = {{"start", v3(w.drone.start)},
                {"scan_altitude_m", w.drone.scan_altitude_m},
                {"scan_area", w.drone.scan_area}};
  return j;
}

}  // namespace gf::sim
