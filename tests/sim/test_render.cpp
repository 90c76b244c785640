// Exact rendering: with no noise every depth pixel equals the analytic depth (z in the camera frame) to
// 1e-4 m, and object_ids says which surface each pixel sees. The expected values are computed here
// independently, in the world frame with unit rays and a different formulation of each intersection.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace sim = gf::sim;
using Eigen::Vector3d;

namespace {

constexpr double kNone = std::numeric_limits<double>::infinity();

// Nearest hit range s along the unit ray p = C + s u, world frame.
double floor_range(const Vector3d& C, const Vector3d& u) {
  if (std::abs(u.z()) < 1e-12) return kNone;
  double s = -C.z() / u.z();
  return s > 0 ? s : kNone;
}

double sphere_range(const sim::Object& o, const Vector3d& C, const Vector3d& u) {
  Vector3d m = C - o.position;
  double b = m.dot(u), c = m.squaredNorm() - o.radius * o.radius, disc = b * b - c;
  if (disc < 0) return kNone;
  double s = -b - std::sqrt(disc);
  return s > 0 ? s : kNone;
}

// Ellipsoid as the set |(p - c) x a|^2 / r^2 + ((p - c).a)^2 / h^2 <= 1, in the world frame: the quadratic
// in s of the ray C + s u.
double ellipsoid_range(const sim::Object& o, const Vector3d& C, const Vector3d& u) {
  const Vector3d a = sim::object_axis(o), m = C - o.position;
  const double r2 = o.radius * o.radius, h2 = 0.25 * o.length * o.length;
  const double A = u.cross(a).squaredNorm() / r2 + u.dot(a) * u.dot(a) / h2;
  const double B = 2 * (m.cross(a).dot(u.cross(a)) / r2 + m.dot(a) * u.dot(a) / h2);
  const double Cq = m.cross(a).squaredNorm() / r2 + m.dot(a) * m.dot(a) / h2 - 1;
  const double disc = B * B - 4 * A * Cq;
  if (disc < 0) return kNone;
  const double s = (-B - std::sqrt(disc)) / (2 * A);
  return s > 0 ? s : kNone;
}

// Cylinder as the set |(p - c) x a| <= r, |(p - c).a| <= L/2: side by the cross-product quadratic, caps as
// discs.
double cylinder_range(const sim::Object& o, const Vector3d& C, const Vector3d& u) {
  Vector3d a = sim::object_axis(o), m = C - o.position;
  Vector3d mxa = m.cross(a), uxa = u.cross(a);
  double A = uxa.squaredNorm(), B = 2 * mxa.dot(uxa), Cq = mxa.squaredNorm() - o.radius * o.radius;
  double best = kNone, h = o.length / 2;
  if (A > 1e-15 && B * B - 4 * A * Cq >= 0) {
    for (double sgn : {-1.0, 1.0}) {
      double s = (-B + sgn * std::sqrt(B * B - 4 * A * Cq)) / (2 * A);
      if (s > 0 && std::abs((m + s * u).dot(a)) <= h) best = std::min(best, s);
    }
  }
  for (double sgn : {-1.0, 1.0}) {
    Vector3d cap = o.position + sgn * h * a;
    double den = u.dot(a);
    if (std::abs(den) < 1e-15) continue;
    double s = (cap - C).dot(a) / den;
    if (s > 0 && (C + s * u - cap).norm() <= o.radius) best = std::min(best, s);
  }
  return best;
}

// Box as six face rectangles, each intersected as a plane with an in-face test.
double box_range(const Vector3d& center, const Vector3d& size, double yaw_deg, const Vector3d& C,
                 const Vector3d& u) {
  Eigen::Matrix3d R = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Vector3d::UnitZ()).toRotationMatrix();
  double best = kNone;
  for (int i = 0; i < 3; ++i)
    for (double sgn : {-1.0, 1.0}) {
      Vector3d n = R.col(i), q = center + sgn * 0.5 * size[i] * n;
      double den = u.dot(n);
      if (std::abs(den) < 1e-15) continue;
      double s = (q - C).dot(n) / den;
      if (s <= 0) continue;
      Vector3d local = R.transpose() * (C + s * u - center);
      bool inside = true;
      for (int k = 0; k < 3; ++k)
        if (k != i && std::abs(local[k]) > 0.5 * size[k] + 1e-12) inside = false;
      if (inside) best = std::min(best, s);
    }
  return best;
}

struct Expected {
  double depth = std::numeric_limits<double>::quiet_NaN();
  int id = sim::kNothingId;
  double margin = kNone;  // how much nearer the winner is than the runner-up (ties are ambiguous)
};

Expected expected_at(const sim::World& w, const Eigen::Isometry3d& T, int u, int v) {
  const auto& c = w.camera;
  Vector3d dc((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
  Vector3d uw = T.linear() * dc.normalized(), C = T.translation();
  std::vector<std::pair<double, int>> hits{{floor_range(C, uw), sim::kFloorId}};
  for (std::size_t k = 0; k < w.shelves.size(); ++k)
    hits.push_back({box_range(w.shelves[k].center, w.shelves[k].size, w.shelves[k].yaw_deg, C, uw),
                    sim::shelf_id(int(k))});
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    const auto& o = w.objects[i];
    double s = o.shape == sim::Shape::Sphere      ? sphere_range(o, C, uw)
               : o.shape == sim::Shape::Box       ? box_range(o.position, o.size, o.yaw_deg, C, uw)
               : o.shape == sim::Shape::Ellipsoid ? ellipsoid_range(o, C, uw)
                                                  : cylinder_range(o, C, uw);
    hits.push_back({s, int(i)});
  }
  std::sort(hits.begin(), hits.end());
  Expected e;
  if (hits[0].first == kNone) return e;
  // depth = z in the camera frame of the hit point = s times the z component of the unit camera ray
  Vector3d P = C + hits[0].first * uw;
  e.depth = (T.inverse() * P).z();
  e.id = hits[0].second;
  e.margin = hits.size() > 1 ? hits[1].first - hits[0].first : kNone;
  return e;
}

struct Check {
  double max_err = 0;
  int compared = 0, id_mismatch = 0, of_interest = 0;
};

// Compares every pixel; pixels where two surfaces are within 1e-6 m of each other along the ray (a
// lying cylinder touching the floor) are ambiguous and skipped.
Check check_frame(const sim::World& w, const Eigen::Isometry3d& T, int id_of_interest) {
  sim::Simulator s(w, 1);
  sim::Frame f = s.render_exact(T, 0);
  Check r;
  for (int v = 0; v < f.depth.rows; ++v)
    for (int u = 0; u < f.depth.cols; ++u) {
      Expected e = expected_at(w, T, u, v);
      if (e.margin < 1e-6) continue;
      float z = f.depth.at<float>(v, u);
      int id = f.object_ids.at<int32_t>(v, u);
      if (id != e.id) {
        ++r.id_mismatch;
        continue;
      }
      if (e.id == sim::kNothingId) {
        EXPECT_TRUE(std::isnan(z));
        continue;
      }
      ++r.compared;
      if (id == id_of_interest) ++r.of_interest;
      // Depth is stored as float: beyond 20 m its resolution (2e-6 relative) exceeds 1e-4 m.
      double err = std::abs(double(z) - e.depth);
      r.max_err = std::max(r.max_err, e.depth <= 20 ? err : err * 20 / e.depth);
    }
  std::printf("  surface %d: %d px compared, max |depth - analytic| = %.2e m, %d id mismatches\n",
              id_of_interest, r.of_interest, r.max_err, r.id_mismatch);
  return r;
}

sim::World base_world() {
  sim::World w;
  w.camera.depth_noise = sim::DepthNoise::None;
  return w;
}

}  // namespace

TEST(SimRender, FloorDepthIsExactFromATiltedCamera) {
  sim::World w = base_world();
  Eigen::Isometry3d T = sim::camera_pose({0.3, -0.2, 1.3}, {12, -25, 40});
  Check c = check_frame(w, T, sim::kFloorId);
  EXPECT_EQ(c.id_mismatch, 0);
  EXPECT_EQ(c.of_interest, 640 * 480);
  EXPECT_LT(c.max_err, 1e-4);
}

TEST(SimRender, HorizonPixelsSeeNothing) {
  sim::World w = base_world();
  // Beyond 20 m the bound is relative (float storage). Pitched 80 deg nose-up: the down-looking camera looks
  // almost horizontally, the top of the image at the sky.
  Eigen::Isometry3d T = sim::camera_pose({0, 0, 1.0}, {0, -80, 0});
  Check c = check_frame(w, T, sim::kFloorId);
  EXPECT_EQ(c.id_mismatch, 0);
  EXPECT_GT(c.of_interest, 1000);
  EXPECT_LT(c.of_interest, 640 * 480);
  EXPECT_LT(c.max_err, 1e-4);
}

TEST(SimRender, LyingAndStandingCylindersAreExact) {
  sim::World w = base_world();
  sim::Object a;
  a.id = "lying";
  a.position = {0.05, 0.02, 0.04};
  a.yaw_deg = 33;
  sim::Object b = a;
  b.id = "standing";
  b.standing = true;
  b.position = {-0.25, 0.2, 0.10};
  w.objects = {a, b};
  for (auto T :
       {sim::camera_pose({0, 0, 0.9}, {0, 0, 0}), sim::look_at({-0.5, -0.4, 0.6}, {-0.1, 0.1, 0.05})}) {
    Check c0 = check_frame(w, T, 0);
    EXPECT_EQ(c0.id_mismatch, 0);
    EXPECT_GT(c0.of_interest, 1500);  // the lying cylinder covers many pixels
    EXPECT_LT(c0.max_err, 1e-4);
    Check c1 = check_frame(w, T, 1);
    EXPECT_GT(c1.of_interest, 800);
    EXPECT_LT(c1.max_err, 1e-4);
  }
}

TEST(SimRender, BoxesAndShelvesAreExact) {
  sim::World w = base_world();
  sim::Shelf s;
  s.center = {0.3, 0.0, 0.4};
  s.size = {0.4, 0.9, 0.8};
  s.yaw_deg = 15;
  w.shelves = {s};
  sim::Object box;
  box.id = "box";
  box.shape = sim::Shape::Box;
  box.position = {-0.2, -0.15, 0.05};
  box.size = {0.12, 0.2, 0.1};
  box.yaw_deg = -35;
  w.objects = {box};
  Eigen::Isometry3d T = sim::camera_pose({-0.5, 0.1, 1.6}, {0, -30, 10});  // sees top and side faces
  Check shelf = check_frame(w, T, sim::shelf_id(0));
  EXPECT_EQ(shelf.id_mismatch, 0);
  EXPECT_GT(shelf.of_interest, 10000);
  EXPECT_LT(shelf.max_err, 1e-4);
  Check b = check_frame(w, T, 0);
  EXPECT_GT(b.of_interest, 500);
  EXPECT_LT(b.max_err, 1e-4);
}

TEST(SimRender, SphereIsExact) {
  sim::World w = base_world();
  sim::Object o;
  o.id = "ball";
  o.shape = sim::Shape::Sphere;
  o.radius = 0.07;
  o.position = {0.1, -0.05, 0.07};
  w.objects = {o};
  Check c = check_frame(w, sim::camera_pose({0, 0, 0.8}, {5, 10, 0}), 0);
  EXPECT_EQ(c.id_mismatch, 0);
  EXPECT_GT(c.of_interest, 3000);
  EXPECT_LT(c.max_err, 1e-4);
}

// Fruit: a lying ellipsoid drawn out along its yawed axis (a pepper) and a standing squashed one (an apple),
// seen obliquely; depth and ids against the world-frame quadric, and the shading of the top of the apple
// against that of a ball of its radius (the same normal there: straight up).
TEST(SimRender, EllipsoidIsExact) {
  sim::World w = base_world();
  sim::Object pepper;
  pepper.id = "pepper";
  pepper.shape = sim::Shape::Ellipsoid;
  pepper.radius = 0.035;
  pepper.length = 0.16;
  pepper.yaw_deg = 35;
  pepper.position = {0.05, -0.08, 0.035};
  sim::Object apple = pepper;
  apple.id = "apple";
  apple.standing = true;
  apple.radius = 0.045;
  apple.length = 0.07;
  apple.position = {-0.1, 0.1, 0.035};
  w.objects = {pepper, apple};
  const Eigen::Isometry3d T = sim::camera_pose({0, 0, 0.8}, {5, 10, 0});
  for (int id : {0, 1}) {
    SCOPED_TRACE(w.objects[std::size_t(id)].id);
    Check c = check_frame(w, T, id);
    EXPECT_EQ(c.id_mismatch, 0);
    EXPECT_GT(c.of_interest, 2000);
    EXPECT_LT(c.max_err, 1e-4);
  }
  sim::Simulator s(w, 1);
  const sim::Frame f = s.render_exact(T, 0);
  sim::World wb = w;
  wb.objects[1].shape = sim::Shape::Sphere;
  wb.objects[1].position.z() = apple.position.z() + apple.length / 2 - apple.radius;  // the same top
  sim::Simulator sb(wb, 1);
  const sim::Frame fb = sb.render_exact(T, 0);
  const auto uv = sim::project(s.camera(), T, apple.position + Eigen::Vector3d(0, 0, apple.length / 2));
  ASSERT_TRUE(uv.has_value());
  const int u = int(std::lround(uv->x)), v = int(std::lround(uv->y));
  ASSERT_EQ(f.object_ids.at<int32_t>(v, u), 1);
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(f.rgb.at<cv::Vec3b>(v, u)[ch], fb.rgb.at<cv::Vec3b>(v, u)[ch], 2) << "channel " << ch;
}

TEST(SimRender, NearerSurfaceWinsAndGroundTruthHelpersAgree) {
  // A standing cylinder on a shelf seen from above: the cylinder hides the shelf top under it.
  sim::World w = base_world();
  sim::Shelf s;
  s.center = {0, 0, 0.4};
  s.size = {0.6, 0.6, 0.8};
  w.shelves = {s};
  sim::Object c;
  c.id = "can";
  c.standing = true;
  c.position = {0.1, 0.05, 0.9};
  w.objects = {c};
  Eigen::Isometry3d T = sim::camera_pose({0.1, 0.05, 1.8}, {0, 0, 0});
  sim::Simulator simulator(w, 0);
  sim::Frame f = simulator.render_exact(T, 0);
  // Straight above the cylinder: its projected centre is the principal point and sees the top cap.
  auto uv = sim::project(simulator.camera(), T, c.position);
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x, 319.5, 1e-9);
  EXPECT_NEAR(uv->y, 239.5, 1e-9);
  EXPECT_EQ(f.object_ids.at<int32_t>(240, 320), 0);
  EXPECT_NEAR(f.depth.at<float>(240, 320), 1.8 - 1.0, 1e-6);
  // The cap is a disc of radius f r / z = 525 * 0.04 / 0.8 = 26.25 px: its mask has about pi r^2 pixels.
  cv::Mat m = sim::object_mask(f.object_ids, 0);
  EXPECT_NEAR(cv::countNonZero(m), M_PI * 26.25 * 26.25, 0.03 * M_PI * 26.25 * 26.25);
  EXPECT_EQ(f.object_ids.at<int32_t>(240, 320 + 40), sim::shelf_id(0));
  EXPECT_NEAR(f.depth.at<float>(240, 360), 1.0, 1e-6);
  // Image top edge points to +x at rpy 0: a point ahead of the camera projects above the centre.
  auto ahead = sim::project(simulator.camera(), T, Vector3d(0.4, 0.05, 0.8));
  ASSERT_TRUE(ahead.has_value());
  EXPECT_LT(ahead->y, 239.5);
  EXPECT_NEAR(ahead->x, 319.5, 1e-9);
}

TEST(SimRender, LambertShadingFollowsTheLight) {
  sim::World w = base_world();
  w.light.direction = Vector3d(0, 0, -1);
  w.light.ambient = 0.2;
  w.floor.color = {100, 150, 200};
  Eigen::Isometry3d T = sim::camera_pose({0, 0, 1.0}, {0, 0, 0});
  sim::Simulator s(w, 0);
  auto px = s.render_exact(T, 0).rgb.at<cv::Vec3b>(100, 100);
  EXPECT_EQ(px, cv::Vec3b(100, 150, 200));  // light along the normal: full colour
  w.light.direction = Vector3d(1, 0, -1);   // 45 deg: ambient + (1 - ambient) cos 45
  w.light.intensity = 0.5;
  sim::Simulator s2(w, 0);
  auto px2 = s2.render_exact(T, 0).rgb.at<cv::Vec3b>(100, 100);
  double k = 0.5 * (0.2 + 0.8 * std::sqrt(0.5));
  EXPECT_NEAR(px2[0], 100 * k, 0.6);
  EXPECT_NEAR(px2[2], 200 * k, 0.6);
}

TEST(SimRender, FramesTheCallerHoldsAreNeverOverwritten) {
  sim::World w = sim::builtin_world("mission");
  sim::Simulator s(w, 5);
  Eigen::Isometry3d T = sim::CameraPath::hover(w).at(0);
  sim::Frame held = s.render(T, 0);
  cv::Mat copy = held.depth.clone(), ids = held.object_ids.clone(), rgb = held.rgb.clone();
  for (int k = 1; k < 10; ++k) s.render(sim::camera_pose({0.3 * k, 0.2 * k, 1.0}, {0, 0, 10.0 * k}), k);
  cv::Mat d = copy != held.depth;  // NaN != NaN: compare the NaN masks separately
  cv::Mat nan_a = copy != copy, nan_b = held.depth != held.depth;
  EXPECT_EQ(cv::countNonZero(d) - cv::countNonZero(nan_a), 0);
  EXPECT_EQ(cv::countNonZero(nan_a != nan_b), 0);
  EXPECT_EQ(cv::countNonZero(ids != held.object_ids), 0);
  cv::Mat rgb_diff = rgb.reshape(1) != held.rgb.reshape(1);
  EXPECT_EQ(cv::countNonZero(rgb_diff), 0);
}
