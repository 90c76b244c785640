// cylinder_fit (stages/geometry/cylinder_fit.hpp): accuracy on analytic views of the 8 cm x 20 cm cylinder,
// refusals, determinism, and the real PCL table scene (the mug).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/cluster.hpp"
#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/plane_fit.hpp"
#include "graspflow/stages/sim/simulator.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

double yaw_error_deg(double a, double b) {
  double e = std::fmod(std::abs(a - b), 180.0);
  return std::min(e, 180 - e);
}

struct Trial {
  double yaw_err = 0, center_err = 0, radius_err = 0, length_err = 0, ms = 0;
  bool valid = false;
  std::string reason;
};

// A lying cylinder (r 4 cm, 20 cm) at yaw `yaw_deg` on the floor, seen from `height` m above the floor by a
// camera looking at it from a small horizontal offset.
Trial lying_trial(double yaw_deg, double height, const Eigen::Vector2d& offset, double sigma,
                  const CylinderConfig& cc, const CloudConfig& pc, unsigned seed) {
  const Camera cam;
  synth::Scene s;
  const double yaw = yaw_deg * synth::kPi / 180;
  const synth::Cyl cyl{{0.3, -0.2, 0.04}, {std::cos(yaw), std::sin(yaw), 0}, 0.04, 0.20};
  s.cylinders.push_back(cyl);
  const Eigen::Vector3d eye(cyl.center.x() + offset.x(), cyl.center.y() + offset.y(), height);
  const auto T = synth::look_at(eye, cyl.center, Eigen::Vector3d::UnitX());
  synth::Render r = synth::render(s, cam, T);
  if (sigma != 0) synth::add_noise(r.depth, sigma, seed);
  const auto t0 = std::chrono::steady_clock::now();
  const Points cloud = masked_cloud(r.depth, cam, r.mask(10), T, pc);
  const Cylinder c = fit_cylinder(cloud, cc);
  const auto t1 = std::chrono::steady_clock::now();
  Trial t;
  t.ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  t.valid = c.valid;
  t.reason = c.reason;
  t.yaw_err = yaw_error_deg(c.yaw_deg, yaw_deg);
  t.center_err = (c.center - cyl.center).norm();
  t.radius_err = std::abs(c.radius_m - cyl.radius);
  t.length_err = c.length_m - cyl.length;
  return t;
}

struct Summary {
  double yaw_mean = 0, yaw_max = 0, center_max = 0, center_mean = 0, radius_max = 0, ms_mean = 0;
  int valid = 0;
};

Summary run_set(int n, double sigma, const CylinderConfig& cc, const CloudConfig& pc, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> yaw(-90, 90), h(0.5, 1.0), off(-0.05, 0.05);
  Summary s;
  for (int i = 0; i < n; ++i) {
    const double y = yaw(rng), hh = h(rng);
    const Eigen::Vector2d o(off(rng), off(rng));
    const Trial t = lying_trial(y, hh, o, sigma, cc, pc, seed * 1000 + unsigned(i));
    s.valid += t.valid;
    s.yaw_mean += t.yaw_err / n;
    s.yaw_max = std::max(s.yaw_max, t.yaw_err);
    s.center_mean += t.center_err / n;
    s.center_max = std::max(s.center_max, t.center_err);
    s.radius_max = std::max(s.radius_max, t.radius_err);
    s.ms_mean += t.ms / n;
    if (!t.valid) std::printf("  trial %d (yaw %.1f, h %.2f) refused: %s\n", i, y, hh, t.reason.c_str());
  }
  std::printf(
      "sigma %.1f mm: valid %d/%d, yaw error mean %.4f max %.4f deg, centre error mean %.2f max %.2f mm, "
      "radius error max %.2f mm, cloud+fit %.3f ms\n",
      sigma * 1e3, s.valid, n, s.yaw_mean, s.yaw_max, s.center_mean * 1e3, s.center_max * 1e3,
      s.radius_max * 1e3, s.ms_mean);
  return s;
}

CylinderConfig lying_config() {
  CylinderConfig c;
  c.axis_perpendicular_to = Eigen::Vector3d::UnitZ();
  return c;
}

}  // namespace

// The DESIGN.md targets: yaw error <= 0.1 deg mean, <= 0.3 deg max over 50 random yaws, grasp point (centre
// of the axis segment) <= 1 cm 3D, noise-free 640x480 views from 0.5-1 m.
TEST(CylinderFit, LyingFiftyRandomYawsConstrained) {
  const Summary s = run_set(50, 0, lying_config(), CloudConfig{}, 7);
  EXPECT_EQ(s.valid, 50);
  EXPECT_LE(s.yaw_mean, 0.1);
  EXPECT_LE(s.yaw_max, 0.3);
  EXPECT_LE(s.center_max, 0.01);
  EXPECT_LE(s.radius_max, 0.001);
}

// Without the constraint (5-DOF Gauss-Newton) the same targets hold.
TEST(CylinderFit, LyingFiftyRandomYawsFree) {
  const Summary s = run_set(50, 0, CylinderConfig{}, CloudConfig{}, 7);
  EXPECT_EQ(s.valid, 50);
  EXPECT_LE(s.yaw_mean, 0.1);
  EXPECT_LE(s.yaw_max, 0.3);
  EXPECT_LE(s.center_max, 0.01);
}

// Gaussian depth noise, sigma 1-3 mm (Kinect-like at 0.5-1 m): normals need a wider step (4 px) and wider
// inlier gates; the noise-free targets still hold: yaw <= 0.1 deg mean, <= 0.3 deg max, centre <= 1 cm.
TEST(CylinderFit, LyingWithDepthNoise) {
  CloudConfig pc;
  pc.normals.normal_step_px = 4;
  CylinderConfig cc = lying_config();
  cc.normal_angle_deg = 40;
  cc.distance_threshold_m = 0.01;
  for (double sigma : {0.001, 0.002, 0.003}) {
    const Summary s = run_set(50, sigma, cc, pc, 11);
    EXPECT_EQ(s.valid, 50) << "sigma " << sigma;
    EXPECT_LE(s.center_max, 0.01) << "sigma " << sigma;
    EXPECT_LE(s.yaw_mean, 0.1) << "sigma " << sigma;
    EXPECT_LE(s.yaw_max, 0.3) << "sigma " << sigma;
  }
}

// The simulator's Kinect model (axial sigma(z) = 1.2 mm + 1.9 mm/m^2 (z - 0.4)^2, depth missing at grazing
// angles and object borders): 50 random yaws from 0.5-1 m, the lying constraint, normals over 4 px.
TEST(CylinderFit, LyingWithSimulatorKinectNoise) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> yaw(-90, 90), h(0.5, 1.0), off(-0.05, 0.05);
  CloudConfig pc;
  pc.normals.normal_step_px = 4;
  CylinderConfig cc = lying_config();
  cc.normal_angle_deg = 40;
  cc.distance_threshold_m = 0.01;
  double yaw_mean = 0, yaw_max = 0, c_mean = 0, c_max = 0, r_max = 0;
  int valid = 0;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    sim::World w;
    sim::Object o;
    o.id = "cyl";
    o.yaw_deg = yaw(rng);
    o.position = {0.3, -0.2, 0.04};
    w.objects.push_back(o);
    sim::Simulator simulator(w, 100 + unsigned(i));
    const Eigen::Vector3d eye(0.3 + off(rng), -0.2 + off(rng), h(rng));
    const auto T = synth::look_at(eye, o.position, Eigen::Vector3d::UnitX());
    const sim::Frame f = simulator.render(T, 0);
    const Cylinder c =
        fit_cylinder(masked_cloud(f.depth, simulator.camera(), sim::object_mask(f.object_ids, 0), T, pc), cc);
    valid += c.valid;
    const double ye = yaw_error_deg(c.yaw_deg, o.yaw_deg), ce = (c.center - o.position).norm();
    yaw_mean += ye / n;
    yaw_max = std::max(yaw_max, ye);
    c_mean += ce / n;
    c_max = std::max(c_max, ce);
    r_max = std::max(r_max, std::abs(c.radius_m - 0.04));
  }
  std::printf(
      "simulator kinect noise: valid %d/%d, yaw error mean %.4f max %.4f deg, centre error mean %.2f max "
      "%.2f mm, radius error max %.2f mm\n",
      valid, n, yaw_mean, yaw_max, c_mean * 1e3, c_max * 1e3, r_max * 1e3);
  EXPECT_EQ(valid, n);
  EXPECT_LE(c_max, 0.01);
  EXPECT_LE(yaw_mean, 0.1);  // the noise-free targets hold under the Kinect model too
  EXPECT_LE(yaw_max, 0.3);
}

// The cloud of one cylinder on the floor seen from `eye` (looking at its centre), without noise.
static Points lone_cylinder_cloud(const synth::Cyl& cyl, const Eigen::Vector3d& eye) {
  const Camera cam;
  synth::Scene s;
  s.cylinders.push_back(cyl);
  const auto T = synth::look_at(eye, cyl.center, Eigen::Vector3d::UnitZ());
  const synth::Render r = synth::render(s, cam, T);
  return masked_cloud(r.depth, cam, r.mask(10), T);
}

// A standing cylinder seen obliquely: the free fit finds a vertical axis and the right radius.
TEST(CylinderFit, StandingFreeAxis) {
  const synth::Cyl cyl{{0, 0, 0.10}, {0, 0, 1}, 0.04, 0.20};
  const Cylinder c = fit_cylinder(lone_cylinder_cloud(cyl, {0.5, 0.2, 0.6}));
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_LE(synth::axis_angle_deg(c.axis, Eigen::Vector3d::UnitZ()), 0.1);
  EXPECT_GT(c.axis.z(), 0);  // mostly vertical axes point up
  EXPECT_NEAR(c.radius_m, 0.04, 0.0005);
  // The visible side spans the whole height; its centre is the object's centre.
  EXPECT_NEAR(c.length_m, 0.20, 0.005);
  EXPECT_LE((c.center - cyl.center).norm(), 0.005);
}

// Points on the cylinder's surface but far along its axis, beyond a gap (a box's edge that crosses the
// surface above a standing can's lid), are inliers; they neither lengthen the can nor move its lid away
// from the lid's points (which count in the share). Without the gap test: length 0.26 m (0.12 without the
// strays) and share 0.65 (0.98), the lid lost.
TEST(CylinderFit, StrayInliersBeyondAGapDoNotLengthenTheCan) {
  Points cloud = lone_cylinder_cloud({{0, 0, 0.06}, {0, 0, 1}, 0.035, 0.12}, {0.45, 0.15, 0.55});
  ASSERT_GT(cloud.xyz.size(), 300u);
  const Cylinder whole = fit_cylinder(cloud);
  ASSERT_TRUE(whole.valid) << whole.reason;
  // Three points 0.08-0.14 m above the lid, on the wall's line, facing out.
  for (double z : {0.20, 0.23, 0.26}) {
    const Eigen::Vector3d n = Eigen::Vector3d(0.45, 0.15, 0).normalized();
    cloud.xyz.push_back(Eigen::Vector3d(0, 0, z) + 0.035 * n);
    cloud.normals.push_back(n);
  }
  const Cylinder c = fit_cylinder(cloud);
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_NEAR(c.length_m, whole.length_m, 0.002);
  EXPECT_LE((c.center - whole.center).norm(), 0.002);
  EXPECT_NEAR(c.inlier_ratio, whole.inlier_ratio, 0.02);  // the lid still counts
  std::printf("stray inliers: length %.4f m (without them %.4f), share %.2f (%.2f)\n", c.length_m,
              whole.length_m, c.inlier_ratio, whole.inlier_ratio);
}

// Two cans side by side in one region: the first fit takes one, fit_second_cylinder the other; a lone
// can leaves too little for a second.
TEST(CylinderFit, SecondCylinderOfARegion) {
  const Camera cam;
  synth::Scene s;
  s.cylinders.push_back({{0, 0, 0.06}, {0, 0, 1}, 0.035, 0.12});
  s.cylinders.push_back({{0, 0.066, 0.05}, {0, 0, 1}, 0.03, 0.10});  // 1 mm apart
  const auto T = synth::look_at({0.5, 0.1, 0.5}, {0, 0.03, 0.05}, Eigen::Vector3d::UnitZ());
  const synth::Render r = synth::render(s, cam, T);
  const cv::Mat both = r.mask(10) | r.mask(11);
  const Points cloud = masked_cloud(r.depth, cam, both, T);
  CylinderConfig cc;
  cc.radius_range_m = {0.015, 0.08};
  cc.min_inlier_ratio = 0.3;  // each can is about half of the region
  const Cylinder first = fit_cylinder(cloud, cc);
  ASSERT_TRUE(first.valid) << first.reason;
  const Cylinder second = fit_second_cylinder(cloud, first, cc);
  ASSERT_TRUE(second.valid) << second.reason;
  std::printf("two cans: first r %.4f at (%.3f %.3f), second r %.4f at (%.3f %.3f)\n", first.radius_m,
              first.center.x(), first.center.y(), second.radius_m, second.center.x(), second.center.y());
  const bool first_is_big = std::abs(first.center.y()) < 0.033;
  const Cylinder& big = first_is_big ? first : second;
  const Cylinder& small = first_is_big ? second : first;
  EXPECT_NEAR(big.radius_m, 0.035, 0.001);
  EXPECT_NEAR(small.radius_m, 0.03, 0.001);
  EXPECT_NEAR(small.center.y(), 0.066, 0.003);
  EXPECT_LE(synth::axis_angle_deg(small.axis, Eigen::Vector3d::UnitZ()), 1.0);
  // At min_inlier_ratio 0.7 neither can holds enough of the region alone (the larger 0.56); the pair
  // does.
  CylinderConfig strict = cc;
  strict.min_inlier_ratio = 0.7;
  const Cylinder alone = fit_cylinder(cloud, strict);
  const auto [p, q] = fit_cylinders_in_region(cloud, strict);
  std::printf("two cans at share 0.7: first share %.2f, alone %s; pair r %.4f (%s) and r %.4f (%s)\n",
              first.inlier_ratio, alone.valid ? "valid" : alone.reason.c_str(), p.radius_m,
              p.valid ? "valid" : p.reason.c_str(), q.radius_m, q.valid ? "valid" : q.reason.c_str());
  EXPECT_FALSE(alone.valid);
  EXPECT_EQ(alone.reason.rfind("inlier share ", 0), 0u) << alone.reason;
  ASSERT_TRUE(p.valid && q.valid);
  EXPECT_NEAR(std::min(p.radius_m, q.radius_m), 0.03, 0.001);
  EXPECT_NEAR(std::max(p.radius_m, q.radius_m), 0.035, 0.001);
  // A lone can: its fit leaves rims and noise, not a fifth of the region.
  const Points lone = masked_cloud(r.depth, cam, r.mask(10), T);
  const Cylinder one = fit_cylinder(lone, cc);
  ASSERT_TRUE(one.valid) << one.reason;
  const Cylinder none = fit_second_cylinder(lone, one, cc);
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.reason.rfind("no second cylinder: ", 0), 0u) << none.reason;
  Cylinder refused = one;
  refused.valid = false;
  EXPECT_EQ(fit_second_cylinder(lone, refused, cc).reason, "no second cylinder: the first fit is refused");
}

// A red box is not a cylinder: refused with a reason.
TEST(CylinderFit, BoxIsRefused) {
  const Camera cam;
  synth::Scene s;
  s.boxes.push_back({{0, 0, 0.05}, {0.10, 0.05, 0.05}, 0.4});
  const auto T = synth::look_at({0.3, 0.3, 0.8}, {0, 0, 0.05}, Eigen::Vector3d::UnitX());
  for (double sigma : {0.0, 0.002}) {
    synth::Render r = synth::render(s, cam, T);
    CloudConfig pc;
    if (sigma > 0) {
      synth::add_noise(r.depth, sigma, 5);
      pc.normals.normal_step_px = 4;  // the noisy configuration of LyingWithDepthNoise
    }
    const Points cloud = masked_cloud(r.depth, cam, r.mask(100), T, pc);
    ASSERT_GT(cloud.xyz.size(), 500u);
    for (CylinderConfig cc : {CylinderConfig{}, lying_config()}) {
      if (sigma > 0) cc.normal_angle_deg = 40, cc.distance_threshold_m = 0.01;
      const Cylinder c = fit_cylinder(cloud, cc);
      EXPECT_FALSE(c.valid) << "sigma " << sigma;
      EXPECT_FALSE(c.reason.empty());
      std::printf("box (sigma %.1f mm): %s\n", sigma * 1e3, c.reason.c_str());
      cc.min_inlier_ratio = 0;  // the arc test alone refuses it too
      const Cylinder d = fit_cylinder(cloud, cc);
      EXPECT_FALSE(d.valid) << "sigma " << sigma;
      std::printf("box (sigma %.1f mm, no inlier share test): %s\n", sigma * 1e3, d.reason.c_str());
    }
  }
}

// A fit whose radius lies outside the expected window is refused and says so.
TEST(CylinderFit, RadiusOutsideRangeIsRefused) {
  const Camera cam;
  synth::Scene s;
  s.cylinders.push_back({{0, 0, 0.15}, {1, 0, 0}, 0.15, 0.5});  // a 30 cm drum
  const auto T = synth::look_at({0, 0.05, 1.2}, {0, 0, 0.15}, Eigen::Vector3d::UnitX());
  const synth::Render r = synth::render(s, cam, T);
  const Cylinder c = fit_cylinder(masked_cloud(r.depth, cam, r.mask(10), T), lying_config());
  EXPECT_FALSE(c.valid);
  EXPECT_NE(c.reason.find("radius"), std::string::npos) << c.reason;
}

TEST(CylinderFit, TooFewPointsAndMissingNormals) {
  Points few;
  few.xyz = {{0, 0, 0}, {1, 0, 0}};
  few.normals = {{0, 0, 1}, {0, 0, 1}};
  const Cylinder c = fit_cylinder(few);
  EXPECT_FALSE(c.valid);
  EXPECT_NE(c.reason.find("too few points"), std::string::npos) << c.reason;
  Points no_normals;
  no_normals.xyz.assign(100, Eigen::Vector3d::Zero());
  EXPECT_THROW(fit_cylinder(no_normals), std::invalid_argument);
  Points empty;
  empty.reason = "empty mask";
  const Cylinder e = fit_cylinder(empty);
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.reason.find("empty mask"), std::string::npos) << e.reason;
}

TEST(CylinderFit, DeterministicPerSeed) {
  const Camera cam;
  synth::Scene s;
  s.cylinders.push_back({{0, 0, 0.04}, {std::cos(0.5), std::sin(0.5), 0}, 0.04, 0.20});
  const auto T = synth::look_at({0.02, 0.01, 0.7}, {0, 0, 0.04}, Eigen::Vector3d::UnitX());
  synth::Render r = synth::render(s, cam, T);
  synth::add_noise(r.depth, 0.002, 3);
  CloudConfig pc;
  pc.normals.normal_step_px = 4;
  const Points cloud = masked_cloud(r.depth, cam, r.mask(10), T, pc);
  const Cylinder a = fit_cylinder(cloud), b = fit_cylinder(cloud);
  EXPECT_EQ(a.yaw_deg, b.yaw_deg);
  EXPECT_EQ(a.radius_m, b.radius_m);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.center, b.center);
}

// Real data: PCL's table scene. z pass-through [0, 1.5] m, normals from the organized cloud, plane, plane
// removal, largest cluster, free cylinder fit: the mug's radius 0.0388-0.0396 m +- 1.5 mm and its axis within
// 2 deg of the table normal.
TEST(CylinderFit, PclTableSceneMug) {
  pcl::PointCloud<pcl::PointXYZRGBA> pc;
  const std::string file = GF_TEST_DATA "/pcl_table_scene_mug/table_scene_mug_stereo_textured.pcd";
  ASSERT_EQ(pcl::io::loadPCDFile(file, pc), 0) << file;
  ASSERT_EQ(pc.width, 640u);
  ASSERT_EQ(pc.height, 480u);
  cv::Mat xyz(480, 640, CV_32FC3);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const auto& p = pc.at(u, v);
      xyz.at<cv::Vec3f>(v, u) = cv::Vec3f(p.x, p.y, p.z);
    }
  CloudConfig cc;
  cc.z_max_m = 1.5;
  cc.stride_px = 1;
  cc.normals.normal_step_px = 4;
  const auto I = Eigen::Isometry3d::Identity();
  const auto t0 = std::chrono::steady_clock::now();
  const Points cloud = masked_cloud(xyz, cv::Mat(), I, cc);
  PlaneConfig plc;
  plc.distance_threshold_m = 0.02;
  plc.normal_angle_deg = 30;
  plc.min_inliers = 10000;
  const Plane table = fit_plane(cloud, plc);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(table.valid) << table.reason;
  std::printf("table: n (%.4f %.4f %.4f) d %.4f, %d inliers of %zu\n", table.normal.x(), table.normal.y(),
              table.normal.z(), table.d, table.inliers, cloud.xyz.size());
  // The reference plane (PCL tutorial) up to sign: ~ (0.0162, -0.8376, -0.5460, 0.5289).
  EXPECT_LE(synth::axis_angle_deg(table.normal, {0.0162, -0.8376, -0.5460}), 2.0);
  ClusterConfig kc;
  kc.plane_distance_m = 0.015;
  const Points mug = largest_cluster(cloud, &table, kc);
  ASSERT_FALSE(mug.xyz.empty()) << mug.reason;
  CylinderConfig cyc;
  cyc.distance_threshold_m = 0.005;
  cyc.normal_angle_deg = 30;
  cyc.min_inlier_ratio = 0.3;
  const Cylinder c = fit_cylinder(mug, cyc);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf(
      "mug: %zu points, radius %.4f m, axis (%.3f %.3f %.3f) %.2f deg from the table normal, length %.3f m, "
      "%d inliers, rms %.2f mm; cloud+plane %.1f ms, cluster+cylinder %.1f ms\n",
      mug.xyz.size(), c.radius_m, c.axis.x(), c.axis.y(), c.axis.z(),
      synth::axis_angle_deg(c.axis, table.normal), c.length_m, c.inliers, c.rms_m * 1e3,
      std::chrono::duration<double, std::milli>(t1 - t0).count(),
      std::chrono::duration<double, std::milli>(t2 - t1).count());
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_GE(c.radius_m, 0.0388 - 0.0015);
  EXPECT_LE(c.radius_m, 0.0396 + 0.0015);
  EXPECT_LE(synth::axis_angle_deg(c.axis, table.normal), 2.0);
}

// A can beside a box of its colour, where the box's second and third faces are each smaller than the
// can's own tangent strip (a mug behind a red brick, ycbv_0000_mug): the search for faces meets the strip
// before them. fit_cylinder stops there and refuses the region for its share; fit_cylinders_in_region,
// with nothing else explaining the region, searches past the strip, takes the two faces out and finds the
// can. Built point by point (1.5 mm grid, exact normals), so that the counts are known: can 4,422 points
// (its strip within 15 deg: 871), faces 1,608, about 650 and about 700, and 3,200 points of clutter with
// random normals (edges, noise).
TEST(CylinderFit, FacesSmallerThanTheCansStripAreFoundPastIt) {
  Points cloud;
  auto add = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    cloud.xyz.push_back(p);
    cloud.normals.push_back(n.normalized());
  };
  const double r = 0.04, step = 0.0015;
  for (double phi = -70; phi <= 70; phi += step / r * 180 / synth::kPi)  // the visible arc, about +x
    for (double z = -0.05; z < 0.05; z += step) {
      const Eigen::Vector3d n(std::cos(phi * synth::kPi / 180), std::sin(phi * synth::kPi / 180), 0);
      add(r * n + Eigen::Vector3d(0, 0, z), n);
    }
  const std::size_t can = cloud.xyz.size();
  for (double y = 0.08; y < 0.116; y += step)  // the box's front face (x = 0.02)
    for (double z = -0.05; z < 0.05; z += step) add({0.02, y, z}, {1, 0, 0});
  for (double x = -0.02; x < 0.02; x += step)
    for (double y = 0.08; y < 0.116; y += step) add({x, y, 0.05}, {0, 0, 1});  // its top
  for (double x = -0.02; x < 0.02; x += step)
    for (double z = -0.05; z < -0.012; z += step) add({x, 0.08, z}, {0, -1, 0});  // its side
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1), g(-1, 1);
  // Half of the clutter lies behind the can, half where the planes of the can's tangent strips pass (a few
  // of its points then lie on a strip's plane: they must not make the strip read as flat).
  for (int i = 0; i < 1600; ++i) {
    add({-0.2 + 0.1 * u(rng), -0.05 + 0.1 * u(rng), -0.05 + 0.1 * u(rng)}, {g(rng), g(rng), g(rng)});
    add({0.1 + 0.1 * u(rng), -0.2 + 0.1 * u(rng), -0.05 + 0.1 * u(rng)}, {g(rng), g(rng), g(rng)});
  }
  std::printf("can %zu of %zu points\n", can, cloud.xyz.size());
  ASSERT_LT(double(can) / double(cloud.xyz.size()), 0.5);
  CylinderConfig cc;
  cc.radius_range_m = {0.015, 0.08};
  cc.distance_threshold_m = 0.006;
  cc.normal_angle_deg = 30;
  cc.max_faces = 3;
  const Cylinder alone = fit_cylinder(cloud, cc);
  std::printf("fit_cylinder: %s\n", alone.valid ? "valid" : alone.reason.c_str());
  EXPECT_FALSE(alone.valid);
  EXPECT_NE(alone.reason.find("with 1 flat face taken out: inlier share "), std::string::npos)
      << alone.reason;
  const auto [first, second] = fit_cylinders_in_region(cloud, cc);
  ASSERT_TRUE(first.valid) << first.reason;
  EXPECT_NEAR(first.radius_m, r, 0.001);
  EXPECT_LE(first.center.head<2>().norm(), 0.001);
  EXPECT_LE(synth::axis_angle_deg(first.axis, Eigen::Vector3d::UnitZ()), 1.0);
  EXPECT_FALSE(second.valid);
  // With one face at most, the search off the fit finds the brick's front again and no more: refused, and
  // the reason says what that search left.
  cc.max_faces = 1;
  const Cylinder one = fit_cylinders_in_region(cloud, cc).first;
  EXPECT_FALSE(one.valid);
  EXPECT_NE(one.reason.find("; faces sought off that fit: with 1 flat face taken out: inlier share "),
            std::string::npos)
      << one.reason;
  // Without faces to take out, nothing changes: the region stays refused.
  cc.max_faces = 0;
  EXPECT_FALSE(fit_cylinders_in_region(cloud, cc).first.valid);
}
