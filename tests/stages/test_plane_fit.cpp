// plane_fit (stages/geometry/plane_fit.hpp): floor under objects and noise, outliers, orientation,
// the expected-normal constraint, refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/plane_fit.hpp"

using namespace gf;
using namespace gf::geometry;

// The floor of a cluttered, noisy (sigma 2 mm) tilted view: normal within 0.3 deg of +z, offset within 1 mm,
// oriented towards the camera (up here), and most floor points are inliers.
TEST(PlaneFit, FloorUnderObjectsWithNoise) {
  const Camera cam;
  synth::Scene s;
  s.cylinders.push_back({{0.2, 0.1, 0.04}, {1, 0, 0}, 0.04, 0.20});
  s.boxes.push_back({{-0.1, 0.2, 0.1}, {0.1, 0.1, 0.1}, 0.3});
  const auto T = synth::look_at({0, -0.3, 1.1}, {0.1, 0.2, 0}, Eigen::Vector3d::UnitY());
  synth::Render r = synth::render(s, cam, T);
  synth::add_noise(r.depth, 0.002, 9);
  CloudConfig cc;
  cc.with_normals = false;
  const Points cloud = masked_cloud(r.depth, cam, cv::Mat(), T, cc);
  PlaneConfig pc;
  pc.viewpoint = T.translation();
  std::vector<std::size_t> inl;
  const Plane p = fit_plane(cloud, pc, &inl);
  ASSERT_TRUE(p.valid) << p.reason;
  EXPECT_LE(synth::angle_deg(p.normal, Eigen::Vector3d::UnitZ()), 0.3);
  EXPECT_NEAR(p.d, 0, 0.001);
  EXPECT_EQ(p.inliers, int(inl.size()));
  int floor_px = 0;
  for (int v = 0; v < 480; v += 2)
    for (int u = 0; u < 640; u += 2) floor_px += r.ids.at<int>(v, u) == 1;
  EXPECT_GE(p.inliers, int(0.95 * floor_px));
  for (std::size_t i : inl)
    ASSERT_LT(std::abs(plane_distance(p, cloud.xyz[i])), pc.distance_threshold_m + 1e-12);
}

// 40% of the points are uniform outliers: the plane is still exact.
TEST(PlaneFit, RobustToOutliers) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> x(-1, 1), z(-0.5, 0.5);
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1).normalized();
  const double d = -0.3;
  Points cloud;
  for (int i = 0; i < 6000; ++i) {
    Eigen::Vector3d p(x(rng), x(rng), 0);
    p.z() = (-d - n.x() * p.x() - n.y() * p.y()) / n.z();
    cloud.xyz.push_back(p);
  }
  for (int i = 0; i < 4000; ++i) cloud.xyz.emplace_back(x(rng), x(rng), z(rng) + 0.3);
  PlaneConfig pc;
  pc.orient_up = true;
  const Plane p = fit_plane(cloud, pc);
  ASSERT_TRUE(p.valid) << p.reason;
  EXPECT_LE(synth::angle_deg(p.normal, n), 0.01);
  EXPECT_NEAR(p.d, d, 1e-4);
  EXPECT_GE(p.inliers, 6000);
  EXPECT_LE(p.inliers, 6000 + 4000 / 40);  // outliers within +-1 cm of the plane: about 2% of them
}

// A wall that fills most of the view wins unconstrained; expected_normal [0,0,1] with max_tilt_deg picks the
// floor. Normals, when tested, reject points whose normal disagrees with the plane's.
TEST(PlaneFit, ExpectedNormalAndNormalTest) {
  const Camera cam;
  synth::Scene s;
  s.boxes.push_back({{0, 1.0, 1.0}, {2.0, 0.05, 1.0}, 0});  // a wall at y = 0.95
  const auto T = synth::look_at({0, 0.2, 0.5}, {0, 1.0, 0.3}, Eigen::Vector3d::UnitZ());
  const synth::Render r = synth::render(s, cam, T);
  ASSERT_GT(cv::countNonZero(r.mask(100)), cv::countNonZero(r.mask(1)));
  const Points cloud = masked_cloud(r.depth, cam, cv::Mat(), T);
  PlaneConfig pc;
  pc.viewpoint = T.translation();
  const Plane wall = fit_plane(cloud, pc);
  ASSERT_TRUE(wall.valid);
  EXPECT_LE(synth::angle_deg(wall.normal, -Eigen::Vector3d::UnitY()), 0.1);  // towards the camera
  pc.expected_normal = Eigen::Vector3d::UnitZ();
  pc.max_tilt_deg = 10;
  const Plane loose = fit_plane(cloud, pc);
  ASSERT_TRUE(loose.valid) << loose.reason;
  EXPECT_LE(synth::angle_deg(loose.normal, Eigen::Vector3d::UnitZ()), 10.0);
  // Without a normal test, the wall's foot (within the distance threshold of the floor) pulls the refit;
  // with it, the floor is exact.
  pc.normal_angle_deg = 10;
  const Plane floor = fit_plane(cloud, pc);
  ASSERT_TRUE(floor.valid) << floor.reason;
  std::printf(
      "floor without normal test: %.3f deg, d %.4f m, %d inliers; with: %.4f deg, d %.5f m, %d inliers\n",
      synth::angle_deg(loose.normal, Eigen::Vector3d::UnitZ()), loose.d, loose.inliers,
      synth::angle_deg(floor.normal, Eigen::Vector3d::UnitZ()), floor.d, floor.inliers);
  EXPECT_LE(synth::angle_deg(floor.normal, Eigen::Vector3d::UnitZ()), 0.1);
  EXPECT_NEAR(floor.d, 0, 1e-4);
  int floor_px = 0;
  for (int v = 0; v < 480; v += 2)
    for (int u = 0; u < 640; u += 2) floor_px += r.ids.at<int>(v, u) == 1;
  EXPECT_GE(floor.inliers, int(0.95 * floor_px));
  EXPECT_LE(floor.inliers, floor_px + 50);
}

TEST(PlaneFit, OrientationAndRefusals) {
  Points cloud;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) cloud.xyz.emplace_back(i * 0.01, j * 0.01, 0.5);
  PlaneConfig below;
  below.viewpoint = Eigen::Vector3d(0, 0, -1);
  const Plane a = fit_plane(cloud, below);
  ASSERT_TRUE(a.valid);
  EXPECT_LT(a.normal.z(), -0.999);  // towards the viewpoint below
  EXPECT_NEAR(plane_distance(a, below.viewpoint), 1.5, 1e-9);
  below.orient_up = true;
  EXPECT_GT(fit_plane(cloud, below).normal.z(), 0.999);
  PlaneConfig tilted;
  tilted.expected_normal = Eigen::Vector3d::UnitX();
  tilted.max_tilt_deg = 20;
  const Plane none = fit_plane(cloud, tilted);
  EXPECT_FALSE(none.valid);
  EXPECT_NE(none.reason.find("max_tilt_deg"), std::string::npos) << none.reason;
  Points few;
  few.xyz = {{0, 0, 0}, {1, 0, 0}};
  const Plane f = fit_plane(few);
  EXPECT_FALSE(f.valid);
  EXPECT_NE(f.reason.find("too few points"), std::string::npos) << f.reason;
  PlaneConfig strict;
  strict.min_inliers = 5000;
  const Plane small = fit_plane(cloud, strict);
  EXPECT_FALSE(small.valid);
  EXPECT_FALSE(small.reason.empty());
}
