// Random worlds: furniture first (singles and pairs), then the objects on it and on the floor; every item is
// tried a bounded number of times and left out when it does not fit, so generation always ends.
#include "graspflow/stages/sim/world_gen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

namespace gf::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kTries = 60;  // placements tried per item

// SplitMix64 with explicit mappings: the same numbers from every compiler and standard library.
class Rng {
 public:
  Rng(uint64_t seed, int index) : s_(seed) {
    s_ = next() ^ (uint64_t(uint32_t(index)) * 0xD1B54A32D192ED03ull);
    next();
  }
  uint64_t next() {
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double u() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double u(double lo, double hi) { return lo + (hi - lo) * u(); }
  double u(const double (&r)[2]) { return u(r[0], r[1]); }
  int i(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }  // [lo, hi]
  int i(const int (&r)[2]) { return i(r[0], r[1]); }
  bool p(double prob) { return u() < prob; }

 private:
  uint64_t s_;
};

// v rounded to a multiple of step (1 / step an integer), as the double nearest to the decimal, so that it
// prints short: round(v * 10000) / 10000, not round(v / 1e-4) * 1e-4 (0.42260000000000003).
double round_to(double v, double step) {
  const double inv = std::round(1.0 / step);
  double r = std::round(v * inv) / inv;
  return r == 0 ? 0.0 : r;  // no -0
}
double mm(double v) {  // positions: 0.1 mm
  return round_to(v, 1e-4);
}
double size_mm(double v) {  // sizes: 1 mm, so that half a size is on the positions' grid
  return round_to(v, 1e-3);
}
double deg(double v) {
  return round_to(v, 0.01);
}

// A yawed rectangle on the floor plan (the footprint of a box or of an object).
struct Rect {
  Eigen::Vector2d c, h;  // centre, half extents along the own axes
  double yaw_deg = 0;
  Eigen::Vector2d ax() const { return {std::cos(yaw_deg * kDeg), std::sin(yaw_deg * kDeg)}; }
  Eigen::Vector2d ay() const { return {-std::sin(yaw_deg * kDeg), std::cos(yaw_deg * kDeg)}; }
  Eigen::Vector2d to_local(const Eigen::Vector2d& p) const {
    Eigen::Vector2d d = p - c;
    return {d.dot(ax()), d.dot(ay())};
  }
  Eigen::Vector2d to_world(const Eigen::Vector2d& l) const { return c + l.x() * ax() + l.y() * ay(); }
  std::array<Eigen::Vector2d, 4> corners() const {
    return {to_world({h.x(), h.y()}), to_world({-h.x(), h.y()}), to_world({-h.x(), -h.y()}),
            to_world({h.x(), -h.y()})};
  }
  // Distance from p to the rectangle (0 inside).
  double distance(const Eigen::Vector2d& p) const {
    Eigen::Vector2d l = to_local(p).cwiseAbs() - h;
    return l.cwiseMax(0.0).norm();
  }
};

// True when a and b come closer than `gap` (separating-axis test of the rectangles grown by gap / 2).
bool closer_than(const Rect& a, const Rect& b, double gap) {
  const Eigen::Vector2d d = b.c - a.c;
  for (const Eigen::Vector2d& n : {a.ax(), a.ay(), b.ax(), b.ay()}) {
    double ra = a.h.x() * std::abs(a.ax().dot(n)) + a.h.y() * std::abs(a.ay().dot(n));
    double rb = b.h.x() * std::abs(b.ax().dot(n)) + b.h.y() * std::abs(b.ay().dot(n));
    if (std::abs(d.dot(n)) >= ra + rb + gap) return false;
  }
  return true;
}

bool inside_area(const Rect& r, const std::array<double, 4>& a, double margin) {
  for (const auto& p : r.corners())
    if (p.x() < a[0] + margin || p.x() > a[2] - margin || p.y() < a[1] + margin || p.y() > a[3] - margin)
      return false;
  return true;
}

Rect footprint(const Shelf& s) {
  return {s.center.head<2>(), 0.5 * s.size.head<2>(), s.yaw_deg};
}

Rect footprint(const Object& o) {
  switch (o.shape) {
    case Shape::Box:
      return {o.position.head<2>(), 0.5 * o.size.head<2>(), o.yaw_deg};
    case Shape::Sphere:
      return {o.position.head<2>(), {o.radius, o.radius}, 0};
    case Shape::Cylinder:
    case Shape::Ellipsoid:
      break;
  }
  if (o.standing) return {o.position.head<2>(), {o.radius, o.radius}, 0};
  return {o.position.head<2>(), {0.5 * o.length, o.radius}, o.yaw_deg};
}

// z extent [bottom, top] of a thing.
std::array<double, 2> z_extent(const Object& o) {
  double half = o.shape == Shape::Box      ? 0.5 * o.size.z()
                : o.shape == Shape::Sphere ? o.radius
                : o.standing               ? 0.5 * o.length
                                           : o.radius;
  return {o.position.z() - half, o.position.z() + half};
}

bool is_reddish(const Color& c) {
  const double r = c[0], g = c[1], b = c[2];
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  if (mx <= 0 || (mx - mn) / mx < 0.4) return false;  // unsaturated: grey, beige, pastel
  double h = 0;
  if (mx == r)
    h = 60 * std::fmod((g - b) / (mx - mn) + 6, 6.0);
  else if (mx == g)
    h = 60 * ((b - r) / (mx - mn) + 2);
  else
    h = 60 * ((r - g) / (mx - mn) + 4);
  return h < 20 || h > 340;
}

Color jitter(Rng& rng, Color c, int amount) {
  for (int& v : c) v = std::clamp(v + rng.i(-amount, amount), 0, 255);
  return c;
}

Color pick(Rng& rng, std::initializer_list<Color> palette) {
  return *(palette.begin() + rng.i(0, int(palette.size()) - 1));
}

const Color kRed{200, 30, 30};

class Builder {
 public:
  Builder(uint64_t seed, int index, const WorldGenRanges& r) : rng_(seed, index), r_(r) {}

  World build(uint64_t seed, int index) {
    char name[96];
    std::snprintf(name, sizeof name, "generated: seed %llu, world %d", (unsigned long long)seed, index);
    w_.file = name;
    sensors_and_light();
    room();
    furniture();
    objects();
    return w_;
  }

 private:
  void sensors_and_light() {
    CameraConfig& c = w_.camera;
    c.depth_noise = DepthNoise::Kinect;
    c.depth_delay_ms = round_to(rng_.u(r_.depth_delay_ms), 0.1);
    c.depth_jitter_ms = round_to(rng_.u(r_.depth_jitter_ms), 0.1);
    c.depth_jitter = rng_.p(0.3) ? JitterKind::Gaussian : JitterKind::Uniform;
    w_.light.intensity = round_to(rng_.u(r_.light_intensity), 0.01);
    w_.light.ambient = round_to(rng_.u(0.25, 0.45), 0.01);
    Eigen::Vector3d d{round_to(rng_.u(-0.5, 0.5), 0.01), round_to(rng_.u(-0.5, 0.5), 0.01), -1.0};
    w_.light.direction = d.normalized();
    do {
      w_.floor.color = jitter(rng_,
                              pick(rng_, {{140, 140, 140},
                                          {100, 100, 100},
                                          {185, 185, 180},
                                          {190, 175, 150},
                                          {160, 130, 95},
                                          {110, 120, 140},
                                          {120, 140, 120}}),
                              12);
    } while (is_reddish(w_.floor.color));
  }

  void room() {
    const double sx = round_to(rng_.u(r_.room_x_m), 0.01), sy = round_to(rng_.u(r_.room_y_m), 0.01);
    const double x0 = -round_to(rng_.u(0.2, 0.6), 0.01), y0 = -round_to(rng_.u(0.2, 0.6), 0.01);
    w_.drone.start = Eigen::Vector3d::Zero();
    w_.drone.scan_area = {x0, y0, round_to(x0 + sx, 0.01), round_to(y0 + sy, 0.01)};
  }

  bool fits_furniture(const Shelf& s, int pair_of) const {
    const Rect f = footprint(s);
    if (!inside_area(f, w_.drone.scan_area, 0.0)) return false;
    if (f.distance(w_.drone.start.head<2>()) < r_.start_clear_m) return false;
    for (std::size_t k = 0; k < w_.shelves.size(); ++k) {
      const double gap = int(k) == pair_of ? r_.pair_gap_m[0] - 1e-6 : r_.furniture_gap_m;
      if (closer_than(f, footprint(w_.shelves[k]), gap)) return false;
    }
    return true;
  }

  Shelf random_piece() {
    Shelf s;
    const int kind = rng_.i(0, 2);
    if (kind == 0) {  // table
      s.size = {rng_.u(0.5, r_.size_m[1]), rng_.u(0.5, r_.size_m[1]), rng_.u(r_.height_m[0], 0.8)};
      s.color = pick(rng_, {{170, 150, 120}, {120, 90, 60}, {200, 200, 195}});
    } else if (kind == 1) {  // shelf
      s.size = {rng_.u(0.6, r_.size_m[1]), rng_.u(0.3, 0.6), rng_.u(0.7, r_.height_m[1])};
      s.color = pick(rng_, {{170, 150, 120}, {90, 90, 95}, {210, 210, 205}, {60, 80, 130}});
    } else {  // stand, cabinet
      s.size = {rng_.u(r_.size_m[0], 0.5), rng_.u(r_.size_m[0], 0.5), rng_.u(r_.height_m[0], r_.height_m[1])};
      s.color = pick(rng_, {{150, 150, 150}, {170, 150, 120}, {50, 50, 55}});
    }
    s.color = jitter(rng_, s.color, 10);
    s.size = {size_mm(s.size.x()), size_mm(s.size.y()), size_mm(s.size.z())};
    s.yaw_deg = rng_.p(0.3) ? 90.0 * rng_.i(0, 1) : deg(rng_.u(-90, 90));
    return s;
  }

  void furniture() {
    const int n = rng_.i(r_.furniture);
    while (int(w_.shelves.size()) < n) {
      Shelf s = random_piece();
      bool placed = false;
      for (int t = 0; t < kTries && !placed; ++t) {
        const auto& a = w_.drone.scan_area;
        s.center = {mm(rng_.u(a[0], a[2])), mm(rng_.u(a[1], a[3])), mm(0.5 * s.size.z())};
        placed = fits_furniture(s, -1);
      }
      if (!placed) break;
      w_.shelves.push_back(s);
      if (int(w_.shelves.size()) < n && rng_.p(r_.pair_probability)) pair_with(int(w_.shelves.size()) - 1);
    }
    // Scan altitude: a margin above the highest top (standing objects on it are 0.2 m tall).
    double top = 0;
    for (const auto& s : w_.shelves) top = std::max(top, shelf_top_z(s));
    w_.drone.scan_altitude_m = std::max(1.8, round_to(top + 0.8, 0.05));
  }

  // A second piece beside shelf k, the same yaw, a gap between their facing sides.
  void pair_with(int k) {
    const Shelf& a = w_.shelves[std::size_t(k)];
    for (int t = 0; t < kTries; ++t) {
      Shelf b = random_piece();
      b.yaw_deg = a.yaw_deg;
      const bool along_x = rng_.p(0.5);
      const double side = rng_.p(0.5) ? 1.0 : -1.0;
      const double gap = rng_.u(r_.pair_gap_m);
      const double slide = rng_.u(-0.25, 0.25);  // offset along the facing sides
      Eigen::Vector2d local =
          along_x ? Eigen::Vector2d{side * (0.5 * a.size.x() + gap + 0.5 * b.size.x()), slide}
                  : Eigen::Vector2d{slide, side * (0.5 * a.size.y() + gap + 0.5 * b.size.y())};
      Eigen::Vector2d c = footprint(a).to_world(local);
      b.center = {mm(c.x()), mm(c.y()), mm(0.5 * b.size.z())};
      if (fits_furniture(b, k)) {
        w_.shelves.push_back(b);
        return;
      }
    }
  }

  // Where an object with footprint f and z extent z may go: inside the area, clear of the start, furniture
  // (other than its support) and other objects.
  bool fits_object(const Object& o, int support) const {
    const Rect f = footprint(o);
    const auto z = z_extent(o);
    if (!inside_area(f, w_.drone.scan_area, 0.05)) return false;
    if (f.distance(w_.drone.start.head<2>()) < r_.start_clear_m) return false;
    for (std::size_t k = 0; k < w_.shelves.size(); ++k) {
      const Rect s = footprint(w_.shelves[k]);
      if (int(k) == support) {  // the whole footprint on the top face
        for (const auto& p : f.corners()) {
          Eigen::Vector2d l = s.to_local(p).cwiseAbs();
          if (l.x() > s.h.x() || l.y() > s.h.y()) return false;
        }
        continue;
      }
      if (z[0] < shelf_top_z(w_.shelves[k]) + r_.furniture_clear_m && closer_than(f, s, r_.furniture_clear_m))
        return false;
    }
    for (const auto& other : w_.objects) {
      const auto zo = z_extent(other);
      if (z[0] < zo[1] + r_.object_gap_m && zo[0] < z[1] + r_.object_gap_m &&
          closer_than(f, footprint(other), r_.object_gap_m))
        return false;
    }
    return true;
  }

  // Tries `place` (which fills position, yaw, ..., and returns the support's index, -1 for the floor or
  // kReject) until the object fits; adds it. False when it never fits.
  static constexpr int kReject = -2;
  template <class Place>
  bool add(Object o, Place&& place) {
    for (int t = 0; t < kTries; ++t) {
      const int support = place(o);
      if (support == kReject) continue;
      o.position = {mm(o.position.x()), mm(o.position.y()), mm(o.position.z())};
      o.yaw_deg = deg(o.yaw_deg);
      if (fits_object(o, support)) {
        w_.objects.push_back(o);
        return true;
      }
    }
    return false;
  }

  std::string next_id(const std::string& kind) {
    int n = 0;
    for (const auto& o : w_.objects)
      if (o.id.rfind(kind + "_", 0) == 0) ++n;
    return kind + "_" + std::to_string(n);
  }

  Object red_cylinder(const std::string& kind, bool standing) {
    Object o;
    o.shape = Shape::Cylinder;
    o.id = next_id(kind);
    o.color = {rng_.i(180, 220), rng_.i(20, 45), rng_.i(20, 45)};
    o.radius = 0.04;
    o.length = 0.20;
    o.standing = standing;
    return o;
  }

  // A point anywhere on the floor of the scan area.
  Eigen::Vector2d anywhere() {
    const auto& a = w_.drone.scan_area;
    return {rng_.u(a[0], a[2]), rng_.u(a[1], a[3])};
  }

  // A point on the top of shelf k whose nearest edge is `d` away (d <= the top's half width).
  Eigen::Vector2d on_top(int k, double d) {
    const Rect s = footprint(w_.shelves[std::size_t(k)]);
    const int edge = rng_.i(0, 3);
    const double hx = s.h.x(), hy = s.h.y();
    Eigen::Vector2d l;
    if (edge < 2)
      l = {(edge == 0 ? 1 : -1) * (hx - d), rng_.u(-(hy - d), hy - d)};
    else
      l = {rng_.u(-(hx - d), hx - d), (edge == 2 ? 1 : -1) * (hy - d)};
    return s.to_world(l);
  }

  void objects() {
    const int n_shelves = int(w_.shelves.size());
    const int lying = rng_.i(r_.lying);
    for (int i = 0; i < lying; ++i) {
      const bool near = n_shelves > 0 && rng_.p(0.3);
      add(red_cylinder(near ? "near" : "lying", false), [&](Object& o) {
        o.yaw_deg = rng_.u(-90, 90);
        Eigen::Vector2d p = anywhere();
        if (near) {  // 0.3-0.6 m out from a side face of a piece of furniture
          const Rect s = footprint(w_.shelves[std::size_t(rng_.i(0, n_shelves - 1))]);
          const int side = rng_.i(0, 3);
          const double d = rng_.u(r_.near_furniture_m);
          const double t = rng_.u(-1, 1);
          Eigen::Vector2d l = side < 2 ? Eigen::Vector2d{(side == 0 ? 1 : -1) * (s.h.x() + d), t * s.h.y()}
                                       : Eigen::Vector2d{t * s.h.x(), (side == 2 ? 1 : -1) * (s.h.y() + d)};
          p = s.to_world(l);
        }
        o.position = {p.x(), p.y(), o.radius};
        // Near means near the nearest piece (another one may be nearer, e.g. across the gap of a pair); the
        // others lie farther than the near band from any furniture.
        const double d = distance_to_furniture(w_, {mm(p.x()), mm(p.y()), 0});
        if (near && (d < r_.near_furniture_m[0] || d > r_.near_furniture_m[1])) return kReject;
        if (!near && d < r_.near_furniture_m[1]) return kReject;
        return -1;
      });
    }
    if (n_shelves > 0) {
      const int standing = rng_.i(r_.standing_on_support);
      for (int i = 0; i < standing; ++i) {
        const int k = rng_.i(0, n_shelves - 1);
        const Shelf& s = w_.shelves[std::size_t(k)];
        const double half = 0.5 * std::min(s.size.x(), s.size.y());
        // 0.2 mm inside the bounds: the rounding of the position must not move it into the band.
        const double r = 0.04, lo_in = r + 0.01, hi_in = r_.d_max_m - r_.d_max_band_m - 2e-4,
                     lo_out = r_.d_max_m + r_.d_max_band_m + 2e-4;
        const bool within = half < lo_out || rng_.p(0.5);
        if (within && half < lo_in) continue;  // too narrow to stand on
        const double hi = within ? std::min(hi_in, half) : half;
        add(red_cylinder(within ? "edge" : "middle", true), [&](Object& o) {
          const double d = rng_.u(within ? lo_in : lo_out, hi);
          Eigen::Vector2d p = on_top(k, d);
          o.position = {p.x(), p.y(), shelf_top_z(s) + 0.5 * o.length};
          return k;
        });
      }
    }
    if (rng_.p(r_.floor_standing_probability))
      add(red_cylinder("floor_standing", true), [&](Object& o) {
        Eigen::Vector2d p = anywhere();
        o.position = {p.x(), p.y(), 0.5 * o.length};
        return -1;
      });
    const int distractors = rng_.i(r_.distractors);
    for (int i = 0; i < distractors; ++i) distractor();
  }

  void distractor() {
    Object o;
    const int kind = rng_.i(0, 2);
    if (kind == 0) {
      o.shape = Shape::Box;
      o.id = next_id("red_box");
      o.color = jitter(rng_, kRed, 15);
      o.size = {size_mm(rng_.u(0.06, 0.2)), size_mm(rng_.u(0.06, 0.2)), size_mm(rng_.u(0.05, 0.2))};
    } else if (kind == 1) {
      o.shape = Shape::Sphere;
      o.id = next_id("red_sphere");
      o.color = jitter(rng_, kRed, 15);
      o.radius = size_mm(rng_.u(0.03, 0.08));
    } else {
      static const std::pair<const char*, Color> colours[] = {
          {"blue", {30, 60, 200}},    {"green", {40, 160, 60}}, {"yellow", {210, 190, 40}},
          {"white", {220, 220, 220}}, {"grey", {90, 90, 90}},   {"orange", {230, 130, 30}}};
      const auto& [name, col] = colours[rng_.i(0, 5)];
      o.shape = Shape::Cylinder;
      o.id = next_id(std::string(name) + "_cylinder");
      o.color = jitter(rng_, col, 10);
      o.radius = size_mm(rng_.u(0.03, 0.06));
      o.length = size_mm(rng_.u(0.1, 0.3));
      o.standing = rng_.p(0.5);
    }
    const int n_shelves = int(w_.shelves.size());
    const int support = n_shelves > 0 && rng_.p(0.3) ? rng_.i(0, n_shelves - 1) : -1;
    const double height = z_extent(o)[1] - z_extent(o)[0];
    add(o, [&](Object& x) {
      x.yaw_deg = rng_.u(-90, 90);
      Eigen::Vector2d p = anywhere();
      double base = 0;
      if (support >= 0) {
        const Shelf& s = w_.shelves[std::size_t(support)];
        const Rect f = footprint(s);
        p = f.to_world({rng_.u(-f.h.x(), f.h.x()), rng_.u(-f.h.y(), f.h.y())});
        base = shelf_top_z(s);
      }
      x.position = {p.x(), p.y(), base + 0.5 * height};
      return support;
    });
  }

  Rng rng_;
  const WorldGenRanges& r_;
  World w_;
};

}  // namespace

World generate_world(uint64_t seed, int index, const WorldGenRanges& ranges) {
  return Builder(seed, index, ranges).build(seed, index);
}

double distance_to_furniture(const World& w, const Eigen::Vector3d& p) {
  double best = 1e9;
  for (const auto& s : w.shelves) best = std::min(best, footprint(s).distance(p.head<2>()));
  return best;
}

Eigen::Vector3d object_half_extents(const Object& o, double* yaw_deg) {
  const Rect f = footprint(o);
  const auto z = z_extent(o);
  if (yaw_deg) *yaw_deg = f.yaw_deg;
  return {f.h.x(), f.h.y(), 0.5 * (z[1] - z[0])};
}

double yawed_box_distance(const Eigen::Vector3d& ca, const Eigen::Vector3d& ha, double yaw_a_deg,
                          const Eigen::Vector3d& cb, const Eigen::Vector3d& hb, double yaw_b_deg) {
  const Rect a{ca.head<2>(), ha.head<2>(), yaw_a_deg}, b{cb.head<2>(), hb.head<2>(), yaw_b_deg};
  double dxy = 0;  // disjoint convex polygons: the nearest pair has a corner of one of them
  if (!closer_than(a, b, 0)) {
    dxy = 1e9;
    for (const auto& p : a.corners()) dxy = std::min(dxy, b.distance(p));
    for (const auto& p : b.corners()) dxy = std::min(dxy, a.distance(p));
  }
  const double dz = std::max(0.0, std::abs(ca.z() - cb.z()) - ha.z() - hb.z());
  return std::hypot(dxy, dz);
}

std::vector<std::string> world_problems(const World& w, const WorldGenRanges& r) {
  std::vector<std::string> out;
  auto say = [&](const std::string& what) {
    out.push_back((w.file.empty() ? "world" : w.file) + ": " + what);
  };
  auto shelf_name = [](std::size_t k) { return "shelf " + std::to_string(k); };
  const auto& area = w.drone.scan_area;
  double top_max = 0;
  for (std::size_t k = 0; k < w.shelves.size(); ++k) {
    const Shelf& s = w.shelves[k];
    top_max = std::max(top_max, shelf_top_z(s));
    const Rect f = footprint(s);
    if (std::abs(s.center.z() - 0.5 * s.size.z()) > 1e-6) say(shelf_name(k) + " does not stand on the floor");
    if (!inside_area(f, area, 0)) say(shelf_name(k) + " reaches outside the scan area");
    if (f.distance(w.drone.start.head<2>()) < r.start_clear_m) say(shelf_name(k) + " is too near the start");
    for (std::size_t j = 0; j < k; ++j)
      if (closer_than(f, footprint(w.shelves[j]), 0)) say(shelf_name(k) + " intersects " + shelf_name(j));
  }
  if (w.drone.scan_altitude_m < top_max + 0.5) say("the scan altitude is not 0.5 m above the highest top");
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    const Object& o = w.objects[i];
    const Rect f = footprint(o);
    const auto z = z_extent(o);
    const std::string name = "object `" + o.id + "`";
    if (!inside_area(f, area, 0)) say(name + " reaches outside the scan area");
    if (f.distance(w.drone.start.head<2>()) < r.start_clear_m) say(name + " is too near the start");
    bool rests = std::abs(z[0]) < 1e-6;
    for (std::size_t k = 0; k < w.shelves.size(); ++k) {
      const Shelf& s = w.shelves[k];
      const Rect sf = footprint(s);
      bool on_top = std::abs(z[0] - shelf_top_z(s)) < 1e-6;
      if (on_top) {
        bool all_in = true;
        for (const auto& p : f.corners()) {
          Eigen::Vector2d l = sf.to_local(p).cwiseAbs();
          all_in = all_in && l.x() <= sf.h.x() + 1e-6 && l.y() <= sf.h.y() + 1e-6;
        }
        if (all_in) {
          rests = true;
          continue;
        }
      }
      if (z[0] < shelf_top_z(s) && closer_than(f, sf, 0)) say(name + " intersects " + shelf_name(k));
    }
    if (!rests) say(name + " rests on neither the floor nor a top face");
    for (std::size_t j = 0; j < i; ++j) {
      const auto zj = z_extent(w.objects[j]);
      if (z[0] < zj[1] && zj[0] < z[1] && closer_than(f, footprint(w.objects[j]), 0))
        say(name + " intersects object `" + w.objects[j].id + "`");
    }
  }
  return out;
}

}  // namespace gf::sim
