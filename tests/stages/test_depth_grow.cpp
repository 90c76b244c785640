// grow_on_depth (stages/geometry/depth_grow.hpp) on analytic scenes (geometry_synth.hpp): a can coloured
// on part of its wall only, fitted to that part, refitted on its whole wall in depth.
//   - standing cans on a floor, Kinect-like depth noise, the colour on the upper 40 % of the wall only (a
//     soup can's red band): the band's fit tilts its axis; the whole wall brings it back, and the radius
//     with it, in every scene;
//   - a lying can on the floor, exact depth: the floor it touches (tangent along its lowest line, inside
//     any gate there) does not join its wall: the axis and the radius stay;
//   - nothing to grow on (no depth, or an input already refused) leaves the fit unchanged, with the reason.
// The real YCB soup can half hidden by a bottle is run through the whole graph (test_graphs_cylinders).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "find_cylinders_config.hpp"
#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/depth_grow.hpp"
#include "graspflow/stages/geometry/normals.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

// The cylinder's pixels whose surface point lies in the upper `frac` of its wall (by height along the
// axis, from the exact render).
cv::Mat upper_band(const synth::Render& r, const synth::Cyl& c, const Camera& cam, const Eigen::Isometry3d& T,
                   double frac) {
  cv::Mat band = cv::Mat::zeros(r.depth.size(), CV_8UC1);
  for (int v = 0; v < band.rows; ++v)
    for (int u = 0; u < band.cols; ++u) {
      if (r.ids.at<int>(v, u) != 10) continue;
      const Eigen::Vector3d p = synth::pixel_point(cam, T, u, v, r.depth.at<float>(v, u));
      const double t = (p - c.center).dot(c.axis);
      // the wall only (not the lid), its top `frac`
      if (t < 0.5 * c.length - 1e-4 && t >= 0.5 * c.length - frac * c.length) band.at<uchar>(v, u) = 255;
    }
  return band;
}

// The perpendicular distance from the true axis line of the fit's axis point.
double line_err(const Cylinder& f, const synth::Cyl& c) {
  const Eigen::Vector3d w = f.center - c.center;
  return (w - w.dot(c.axis) * c.axis).norm();
}

// A can of 25-45 mm, 9-15 cm long, standing on the floor at the origin.
synth::Cyl random_standing_can(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  const double radius = 0.025 + 0.02 * U(rng), length = 0.09 + 0.06 * U(rng);
  return {{0, 0, length / 2}, Eigen::Vector3d::UnitZ(), radius, length};
}

// A camera 0.6-1.1 m from `target`, at any azimuth, 0.3-0.9 rad above the floor, looking at it.
Eigen::Isometry3d random_view(std::mt19937& rng, const Eigen::Vector3d& target) {
  std::uniform_real_distribution<double> U(0, 1);
  return synth::camera_at(target, 0.6 + 0.5 * U(rng), 2 * synth::kPi * U(rng), 0.3 + 0.6 * U(rng));
}

}  // namespace

TEST(DepthGrow, WholeWallBringsBackTheAxisOfAColourBand) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  const Camera cam;
  int n = 0;
  double worst_in = 0, worst_out = 0, sum_in = 0, sum_out = 0, worst_r_in = 0, worst_r_out = 0;
  for (int i = 0; i < 30; ++i) {
    synth::Scene s;
    const synth::Cyl c = random_standing_can(rng);
    s.cylinders.push_back(c);
    const Eigen::Isometry3d T = random_view(rng, c.center);
    synth::Render r = synth::render(s, cam, T);
    synth::add_noise(r.depth, -1, 300 + unsigned(i));
    const cv::Mat band = upper_band(r, c, cam, T, 0.4);
    const Cylinder fit =
        fit_cylinder(masked_cloud(r.depth, cam, band, T, gf::testing::find_cylinders_cloud()),
                     gf::testing::find_cylinders_fit());
    if (!fit.valid) continue;
    GrowReport rep;
    const Cylinder out = grow_on_depth(fit, r.depth, cam, T, {}, &rep);
    ASSERT_TRUE(out.valid);
    const double a_in = synth::axis_angle_deg(fit.axis, c.axis),
                 a_out = synth::axis_angle_deg(out.axis, c.axis);
    const double r_in = std::abs(fit.radius_m - c.radius), r_out = std::abs(out.radius_m - c.radius);
    std::printf(
        "  scene %d: axis %.2f -> %.2f deg, radius err %.2f -> %.2f mm, line %.2f -> %.2f mm, %d wall "
        "points over %.0f mm (band %.0f)%s%s\n",
        i, a_in, a_out, 1e3 * r_in, 1e3 * r_out, 1e3 * line_err(fit, c), 1e3 * line_err(out, c), rep.points,
        1e3 * rep.wall_length_m, 1e3 * fit.length_m, rep.unchanged.empty() ? "" : ": ",
        rep.unchanged.c_str());
    EXPECT_TRUE(rep.unchanged.empty()) << rep.unchanged;
    EXPECT_DOUBLE_EQ(out.length_m, fit.length_m);  // the band stays the colour's
    worst_in = std::max(worst_in, a_in), worst_out = std::max(worst_out, a_out);
    worst_r_in = std::max(worst_r_in, r_in), worst_r_out = std::max(worst_r_out, r_out);
    sum_in += a_in, sum_out += a_out;
    ++n;
  }
  std::printf(
      "colour band alone: axis worst %.2f deg, mean %.2f, radius worst %.2f mm; whole wall: axis worst "
      "%.2f deg, mean %.2f, radius worst %.2f mm (%d scenes)\n",
      worst_in, sum_in / n, 1e3 * worst_r_in, worst_out, sum_out / n, 1e3 * worst_r_out, n);
  EXPECT_GE(n, 25);
  EXPECT_LT(worst_out, 1.0);
  EXPECT_LT(sum_out, 0.5 * sum_in);
  EXPECT_LT(worst_r_out, 0.001);
}

TEST(DepthGrow, FloorUnderALyingCanDoesNotJoinIt) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> U(0, 1);
  const Camera cam;
  for (int i = 0; i < 10; ++i) {
    synth::Scene s;
    const double radius = 0.025 + 0.02 * U(rng), yaw = 2 * synth::kPi * U(rng);
    const synth::Cyl c{{0, 0, radius}, {std::cos(yaw), std::sin(yaw), 0}, radius, 0.1 + 0.05 * U(rng)};
    s.cylinders.push_back(c);
    const Eigen::Isometry3d T =
        synth::camera_at(c.center, 0.6 + 0.4 * U(rng), 2 * synth::kPi * U(rng), 0.3 + 0.8 * U(rng));
    const synth::Render r = synth::render(s, cam, T);
    const Cylinder fit = synth::fit_of(c);
    GrowReport rep;
    const Cylinder out = grow_on_depth(fit, r.depth, cam, T, {}, &rep);
    ASSERT_TRUE(rep.unchanged.empty()) << rep.unchanged;
    EXPECT_LT(synth::axis_angle_deg(out.axis, c.axis), 0.2) << "scene " << i;
    EXPECT_NEAR(out.radius_m, c.radius, 0.0003) << "scene " << i;
    EXPECT_LT(line_err(out, c), 0.0003) << "scene " << i;
  }
}

TEST(DepthGrow, NothingToGrowOnLeavesTheFitUnchanged) {
  const Camera cam;
  synth::Scene s;
  const synth::Cyl c{{0, 0, 0.06}, Eigen::Vector3d::UnitZ(), 0.033, 0.12};
  s.cylinders.push_back(c);
  const Eigen::Isometry3d T = synth::camera_at(c.center, 0.7, 0.3, 0.5);
  const synth::Render r = synth::render(s, cam, T);
  Cylinder fit;
  fit.valid = true;
  fit.center = c.center + Eigen::Vector3d(0.002, 0, 0);
  fit.axis = Eigen::Vector3d(0.05, 0, 1).normalized();
  fit.radius_m = 0.031;
  fit.length_m = 0.05;
  GrowReport rep;
  // No depth at all.
  const cv::Mat none(r.depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  Cylinder out = grow_on_depth(fit, none, cam, T, {}, &rep);
  EXPECT_EQ(out.axis, fit.axis);
  EXPECT_EQ(out.radius_m, fit.radius_m);
  EXPECT_NE(rep.unchanged.find("points on its wall < min_points"), std::string::npos) << rep.unchanged;
  // A refused input stays refused, with its reason.
  Cylinder refused = fit;
  refused.valid = false;
  refused.reason = "flat faces";
  out = grow_on_depth(refused, r.depth, cam, T, {}, &rep);
  EXPECT_FALSE(out.valid);
  EXPECT_EQ(out.reason, "flat faces");
  EXPECT_EQ(rep.unchanged, "the input is not valid");
  // The same input on the rendered can is refitted, and comes back.
  out = grow_on_depth(fit, r.depth, cam, T, {}, &rep);
  EXPECT_TRUE(rep.unchanged.empty()) << rep.unchanged;
  EXPECT_LT(synth::axis_angle_deg(out.axis, c.axis), 0.1);
  EXPECT_NEAR(out.radius_m, c.radius, 0.0002);
  EXPECT_THROW(grow_on_depth(fit, cv::Mat(r.depth.size(), CV_8UC1), cam, T), std::invalid_argument);
}

// A band too short to tell from a sphere, which a sphere explains as well (Cylinder::sphere_band_m, set
// by cylinder_ransac): a can's wall goes on in depth past it, so it stays; a ball's surface curls away from
// it, so it is refused. Unmarked, the ball's band passes as it did before the mark. 30 random cans and
// balls of 25-45 mm, noisy depth, bands 0.8 x the longest a sphere of 1.4 radii holds within 6 mm.
TEST(DepthGrow, AShortBandIsACylinderOnlyWhereItsWallGoesOnInDepth) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(0, 1);
  const Camera cam;
  int cans_kept = 0, balls_refused = 0, balls_unmarked_kept = 0;
  for (int i = 0; i < 30; ++i) {
    const synth::Cyl c = random_standing_can(rng);
    const double radius = c.radius, length = c.length;
    const double band = 2 * std::sqrt(2 * 1.4 * radius * 0.006);
    synth::Scene s;
    s.cylinders.push_back(c);
    const Eigen::Isometry3d T = random_view(rng, c.center);
    synth::Render r = synth::render(s, cam, T);
    synth::add_noise(r.depth, -1, 500 + unsigned(i));
    Cylinder fit = synth::fit_of(c);  // the can's top 0.8 x band: a short red band of its label
    fit.length_m = 0.8 * band;
    fit.center = c.center + (0.5 * length - 0.4 * band) * c.axis;
    fit.sphere_band_m = band;
    GrowReport rep;
    const Cylinder out = grow_on_depth(fit, r.depth, cam, T, {}, &rep);
    cans_kept += out.valid;
    if (!out.valid) std::printf("  can %d refused: %s\n", i, out.reason.c_str());

    synth::Scene b;
    const synth::Sphere ball{{0, 0, radius}, radius};
    b.spheres.push_back(ball);
    const Eigen::Isometry3d Tb = random_view(rng, ball.center);
    synth::Render rb = synth::render(b, cam, Tb);
    synth::add_noise(rb.depth, -1, 700 + unsigned(i));
    Cylinder cap = fit;  // a cylinder through the ball's centre across the view: its band a great circle's
    cap.axis = Tb.linear().col(0);
    cap.center = ball.center;
    const Cylinder refused = grow_on_depth(cap, rb.depth, cam, Tb);
    balls_refused += !refused.valid && refused.reason.find("a ball's cap") != std::string::npos;
    if (refused.valid) std::printf("  ball %d kept\n", i);
    cap.sphere_band_m = 0;
    balls_unmarked_kept += grow_on_depth(cap, rb.depth, cam, Tb).valid;
  }
  std::printf("short bands: %d/30 cans kept, %d/30 balls refused, %d/30 unmarked balls kept\n", cans_kept,
              balls_refused, balls_unmarked_kept);
  EXPECT_EQ(cans_kept, 30);
  EXPECT_EQ(balls_refused, 30);
  EXPECT_EQ(balls_unmarked_kept, 30);
}
