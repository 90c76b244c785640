// refine_with_outline (stages/geometry/outline_fit.hpp) on analytic scenes (geometry_synth.hpp): a
// cylinder's colour outline fixes the radius that a narrow arc of depth cannot.
//   - free cylinders at any axis, exact depth, started 6 mm off the true radius (the axis moved with it, so
//     the depth still fits near the middle of the arc): the radius comes back within 0.5 mm;
//   - Kinect-like depth noise, started from the fit of graphs/find_cylinders.json: within 1 mm, and never
//     worse than depth alone;
//   - an outline that no cylinder through the depth explains (the mask grown by 4 px) is refused;
//   - no outline at all (the colour everywhere) leaves the fit unchanged; images of two sizes throw.
// Half-hidden and touching cylinders are scored through the whole graph (test_graphs_cylinders).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <opencv2/imgproc.hpp>

#include "find_cylinders_config.hpp"
#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/outline_fit.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

using gf::testing::random_unit;

using synth::camera_at;

// A free cylinder (no floor) of radius r_lo + r_span u and a camera 0.5-1.1 m from it, seen at least
// `min_off_axis_deg` off its axis.
struct FreeScene {
  synth::Scene scene;
  synth::Cyl cyl;
  Eigen::Isometry3d T;
};
FreeScene free_scene(std::mt19937& rng, double r_lo, double r_span, double min_off_axis_deg) {
  std::uniform_real_distribution<double> U(0, 1);
  FreeScene f;
  f.scene.floor = false;
  f.cyl = {{0, 0, 0.3}, random_unit(rng), r_lo + r_span * U(rng), 0.08 + 0.1 * U(rng)};
  f.scene.cylinders.push_back(f.cyl);
  do {
    f.T = camera_at(f.cyl.center, 0.5 + 0.6 * U(rng), 2 * synth::kPi * U(rng), 0.2 + 1.2 * U(rng));
  } while (synth::axis_angle_deg(f.T.translation() - f.cyl.center, f.cyl.axis) < min_off_axis_deg);
  return f;
}

// The true cylinder as a fit, its radius off by `dr` and its axis moved so that the surface point nearest
// the camera stays where it is.
Cylinder start_from(const synth::Cyl& c, const Eigen::Isometry3d& T, double dr) {
  Eigen::Vector3d w = T.translation() - c.center;
  w -= w.dot(c.axis) * c.axis;
  Cylinder f;
  f.valid = true;
  f.axis = c.axis;
  f.center = c.center - dr * w.normalized();
  f.radius_m = c.radius + dr;
  f.length_m = c.length;
  return f;
}

}  // namespace

TEST(OutlineFit, RadiusComesBackFromTheOutline) {
  std::mt19937 rng(5);
  const Camera cam;
  int n = 0;
  double worst = 0, sum = 0;
  for (int i = 0; i < 30; ++i) {
    const FreeScene f = free_scene(rng, 0.02, 0.03, 35);
    const synth::Cyl& c = f.cyl;
    const Eigen::Isometry3d& T = f.T;
    const synth::Render r = synth::render(f.scene, cam, T);
    const cv::Mat mask = r.mask(10);
    for (double dr : {-0.006, 0.006}) {
      OutlineReport rep;
      const Cylinder out = refine_with_outline(start_from(c, T, dr), mask, r.depth, cam, T, {}, &rep);
      ASSERT_TRUE(out.valid) << out.reason;
      const double err = out.radius_m - c.radius;
      std::printf(
          "  scene %d start %+.0f mm: limbs %d, points %d, radius err %+.2f mm (limb px %.2f -> %.2f)\n", i,
          1e3 * dr, rep.limbs, rep.points, 1e3 * err, rep.limb_px_in, rep.limb_px_out);
      worst = std::max(worst, std::abs(err));
      sum += err;
      ++n;
    }
  }
  std::printf("radius from the outline: %d fits, worst %.2f mm, mean %+.2f mm\n", n, 1e3 * worst,
              1e3 * sum / n);
  EXPECT_LT(worst, 0.0005);
}

TEST(OutlineFit, NoisyDepthFromTheGraphsFit) {
  std::mt19937 rng(6);
  const Camera cam;
  int n = 0;
  double worst = 0, sum = 0, worst_in = 0;
  for (int i = 0; i < 30; ++i) {
    const FreeScene f = free_scene(rng, 0.02, 0.03, 35);
    const synth::Cyl& c = f.cyl;
    const Eigen::Isometry3d& T = f.T;
    synth::Render r = synth::render(f.scene, cam, T);
    synth::add_noise(r.depth, -1, 100 + unsigned(i));
    const cv::Mat mask = r.mask(10);
    const Cylinder fit =
        fit_cylinder(masked_cloud(r.depth, cam, mask, T, gf::testing::find_cylinders_cloud()),
                     gf::testing::find_cylinders_fit());
    if (!fit.valid) continue;
    OutlineReport rep;
    const Cylinder out = refine_with_outline(fit, mask, r.depth, cam, T, {}, &rep);
    ASSERT_TRUE(out.valid) << out.reason;
    const double err = out.radius_m - c.radius;
    std::printf("  scene %d: limbs %d, points %d, radius err %+.2f mm from %+.2f (limb px %.2f -> %.2f)\n", i,
                rep.limbs, rep.points, 1e3 * err, 1e3 * (fit.radius_m - c.radius), rep.limb_px_in,
                rep.limb_px_out);
    worst = std::max(worst, std::abs(err));
    worst_in = std::max(worst_in, std::abs(fit.radius_m - c.radius));
    sum += err;
    ++n;
  }
  std::printf("noisy: %d fits, worst %.2f mm (depth alone %.2f), mean %+.2f mm\n", n, 1e3 * worst,
              1e3 * worst_in, 1e3 * sum / n);
  EXPECT_GE(n, 25);
  EXPECT_LT(worst, 0.001);  // 0.46 mm measured; depth alone 0.73
  EXPECT_LE(worst, worst_in);
}

// An outline that no cylinder through the depth explains: the mask grown by 4 px all round (as a colour
// test bleeding into a red background would) puts every limb 4 px out; the points hold the radius, so the
// fit is refused with the reason, not widened.
TEST(OutlineFit, OutlineThatDisagreesWithTheDepthIsRefused) {
  std::mt19937 rng(8);
  const Camera cam;
  int refused = 0, n = 0;
  for (int i = 0; i < 10; ++i) {
    const FreeScene f = free_scene(rng, 0.03, 0.02, 45);
    const synth::Cyl& c = f.cyl;
    const Eigen::Isometry3d& T = f.T;
    const synth::Render r = synth::render(f.scene, cam, T);
    cv::Mat mask;
    cv::dilate(r.mask(10), mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(9, 9)));
    OutlineConfig cfg;
    cfg.search_frac = 1.0;  // the grown outline lies beyond the default search on the smaller cylinders
    const Cylinder out = refine_with_outline(start_from(c, T, 0), mask, r.depth, cam, T, cfg);
    ++n;
    if (!out.valid) {
      ++refused;
      EXPECT_NE(out.reason.find("the colour outline and the depth disagree"), std::string::npos)
          << out.reason;
    }
  }
  EXPECT_EQ(refused, n);
}

// Nothing to tell: too few limbs (the mask ends nowhere near the cylinder) leaves the fit as it is.
TEST(OutlineFit, NoLimbLeavesTheFitUnchanged) {
  const Camera cam;
  synth::Scene s;
  s.floor = false;
  const synth::Cyl c{{0, 0, 0.3}, Eigen::Vector3d::UnitZ(), 0.04, 0.12};
  s.cylinders.push_back(c);
  const Eigen::Isometry3d T = camera_at(c.center, 0.7, 0.3, 0.5);
  const synth::Render r = synth::render(s, cam, T);
  const cv::Mat full(r.depth.size(), CV_8UC1, cv::Scalar(255));  // the colour everywhere: no outline
  const Cylinder in = start_from(c, T, 0.003);
  OutlineReport rep;
  const Cylinder out = refine_with_outline(in, full, r.depth, cam, T, {}, &rep);
  EXPECT_TRUE(out.valid);
  EXPECT_EQ(rep.limbs, 0);
  EXPECT_EQ(out.radius_m, in.radius_m);
  EXPECT_THROW(refine_with_outline(in, cv::Mat(2, 2, CV_8UC1), r.depth, cam, T), std::invalid_argument);
}
