// cylinder_fit on shapes at random poses (stages/geometry/cylinder_fit.hpp): cylinders of any size and
// axis are found, boxes and spheres of the same sizes are refused for what they are (flat faces, sphere),
// not by the radius window; a can's rims, lids and support do not pull its radius; and a real box (the
// milk carton of pcl_milk_clorox_kinect) is not a cylinder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <opencv2/imgproc.hpp>

#include "find_cylinders_config.hpp"
#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "red_objects.hpp"
#include "tabletop_view.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

using gf::testing::random_unit;
CylinderConfig graph_config() {
  return gf::testing::find_cylinders_fit();
}
CloudConfig graph_cloud() {
  CloudConfig c = gf::testing::find_cylinders_cloud();
  c.normals.normal_step_px = 4;  // organized clouds without intrinsics (the real PCD)
  return c;
}

// A camera `dist` m from `target` along a random direction from the upper half (any tilt), a random roll.
Eigen::Isometry3d random_view(std::mt19937& rng, const Eigen::Vector3d& target, double dist) {
  Eigen::Vector3d dir = random_unit(rng);
  if (dir.z() < 0.15) dir.z() = 0.15 + std::abs(dir.z());  // above the floor
  dir.normalize();
  Eigen::Vector3d up = random_unit(rng);
  if (std::abs(up.dot(dir)) > 0.9) up = dir.unitOrthogonal();
  return synth::look_at(target + dist * dir, target, up);
}

// Render one shape (id) with Kinect-like noise and fit its masked cloud.
Cylinder fit_shape(const synth::Scene& s, int id, const Eigen::Isometry3d& T, unsigned seed, int* points) {
  const Camera cam;
  synth::Render r = synth::render(s, cam, T);
  synth::add_noise(r.depth, -1, seed);
  const Points cloud = masked_cloud(r.depth, cam, r.mask(id), T, graph_cloud());
  if (points) *points = int(cloud.xyz.size());
  return fit_cylinder(cloud, graph_config());
}

}  // namespace

// Cylinders of radius 20-60 mm and length 6-25 cm, axis in any direction, seen from 0.5-1.0 m from a random
// direction at least 35 deg off the axis (the side visible), Kinect-like noise: every one is found, radius
// within 3 mm, axis within 3 deg, axis line within 1 cm.
TEST(CylinderShapes, RandomPoseCylindersAreFound) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> rad(0.02, 0.06), len(0.06, 0.25), dist(0.5, 1.0);
  const int n = 40;
  int found = 0;
  double r_max = 0, a_max = 0, l_max = 0;
  for (int i = 0; i < n; ++i) {
    synth::Scene s;
    s.floor = false;
    const synth::Cyl cyl{{0.1, -0.1, 0.3}, random_unit(rng), rad(rng), len(rng)};
    s.cylinders.push_back(cyl);
    Eigen::Isometry3d T;
    do {
      T = random_view(rng, cyl.center, dist(rng));
    } while (synth::axis_angle_deg(T.linear().col(2), cyl.axis) < 35);
    const Cylinder c = fit_shape(s, 10, T, 100 + unsigned(i), nullptr);
    if (!c.valid) {
      std::printf("  cylinder %d (r %.1f mm, l %.0f mm) refused: %s\n", i, cyl.radius * 1e3, cyl.length * 1e3,
                  c.reason.c_str());
      continue;
    }
    ++found;
    const Eigen::Vector3d q = c.center - cyl.center;
    r_max = std::max(r_max, std::abs(c.radius_m - cyl.radius));
    a_max = std::max(a_max, synth::axis_angle_deg(c.axis, cyl.axis));
    l_max = std::max(l_max, (q - q.dot(cyl.axis) * cyl.axis).norm());
  }
  std::printf(
      "random cylinders: %d/%d found, radius error max %.2f mm, axis max %.2f deg, line max %.2f mm\n", found,
      n, r_max * 1e3, a_max, l_max * 1e3);
  EXPECT_EQ(found, n);
  EXPECT_LE(r_max, 0.003);
  EXPECT_LE(a_max, 3.0);
  EXPECT_LE(l_max, 0.01);
}

// A drill's handle: a red cylinder of 15-22 mm radius, 7-11 cm long, between two red blocks of 5-9 cm that
// its ends run into (the battery and the housing), one region, seen from 0.6-1.0 m from random directions
// at least 35 deg off its axis. Where the region runs on past both ends of the wall, it is refused as part of
// a larger object (run_on_ratio, graphs/find_cylinders.json's 0.05). With one block only (a can standing
// on a red box, or lying end-on against one) the same handle is never refused for it.
TEST(CylinderShapes, AHandleIsRefusedWhereTheRegionRunsOnPastBothEnds) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> rad(0.015, 0.022), len(0.07, 0.11), half(0.025, 0.045),
      dist(0.6, 1.0);
  const Camera cam;
  CylinderConfig without = graph_config();
  without.run_on_ratio = 0;
  int both = 0, both_refused = 0, both_accepted_without = 0, one = 0, one_run_on = 0;
  for (int i = 0; i < 40; ++i) {
    const bool two = i % 2 == 0;
    synth::Scene s;
    s.floor = false;
    const Eigen::Vector3d axis = random_unit(rng);
    const synth::Cyl handle{{0, 0, 0.3}, axis, rad(rng), len(rng)};
    s.cylinders.push_back(handle);
    for (int e = 0; e < (two ? 2 : 1); ++e) {
      const Eigen::Vector3d h(half(rng), half(rng), half(rng));
      synth::Box b;
      // The block's centre on the axis past the end, the handle's end 5 mm inside it.
      const double side = e == 0 ? 1 : -1;
      b.center = handle.center + side * (handle.length / 2 + h.z() - 0.005) * axis;
      b.half = h;
      b.tilt = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
      s.boxes.push_back(b);
    }
    Eigen::Isometry3d T;
    do {
      T = random_view(rng, handle.center, dist(rng));
    } while (synth::axis_angle_deg(T.linear().col(2), axis) < 35);
    synth::Render r = synth::render(s, cam, T);
    synth::add_noise(r.depth, -1, 500 + unsigned(i));
    const cv::Mat region = r.mask(10) | r.mask(100) | r.mask(101);
    if (cv::countNonZero(r.mask(10)) < 300) continue;  // the handle hidden behind a block
    const Points cloud = masked_cloud(r.depth, cam, region, T, graph_cloud());
    const Cylinder c = fit_cylinder(cloud, graph_config());
    const bool run_on = c.reason.find("runs on past both ends") != std::string::npos;
    if (two) {
      ++both;
      both_refused += !c.valid;
      both_accepted_without += fit_cylinder(cloud, without).valid;
      if (c.valid)
        std::printf(
            "  handle %d (r %.1f mm, %.0f mm long) between two blocks accepted (r %.1f mm, %.0f mm)\n", i,
            handle.radius * 1e3, handle.length * 1e3, c.radius_m * 1e3, c.length_m * 1e3);
    } else {
      ++one;
      one_run_on += run_on;
    }
  }
  std::printf(
      "a handle between two blocks: %d of %d refused (%d accepted without the run-on test); with one block: "
      "%d "
      "of %d refused as running on\n",
      both_refused, both, both_accepted_without, one_run_on, one);
  // Measured: 15 of 19 refused, 14 without the test (the other tests refuse most such regions: the blocks'
  // faces outnumber the handle). Of the 5 the other tests let through, the run-on test refuses 1: the other
  // 4 are seen where a block hides the handle's end, so the wall the fit holds ends short of the block and
  // fewer points than 5 % of the wall's lie 12-40 mm past it. On real frames it refuses 3 of the 5 fits of
  // the YCB power drill's handle (README, find_cylinders).
  EXPECT_GE(both, 15);
  EXPECT_GE(both_refused, 15);
  EXPECT_GE(both - both_accepted_without, 14);
  EXPECT_GT(both_refused, both - both_accepted_without);  // the run-on test refuses what the others let by
  EXPECT_GE(one, 15);
  EXPECT_EQ(one_run_on, 0);
}

// Boxes with half extents 20-70 mm at any orientation: never a cylinder, and refused for their flat faces
// (or as no cylinder at all), never merely for a radius outside the window.
TEST(CylinderShapes, RandomPoseBoxesAreNotCylinders) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> half(0.02, 0.07), dist(0.5, 1.0);
  const int n = 40;
  int accepted = 0, by_radius = 0, flat = 0;
  for (int i = 0; i < n; ++i) {
    synth::Scene s;
    s.floor = false;
    synth::Box b{{0, 0.1, 0.3}, {half(rng), half(rng), half(rng)}, 0};
    std::normal_distribution<double> g(0, 1);
    b.tilt =
        Eigen::Quaterniond(Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng)).normalized()).toRotationMatrix();
    s.boxes.push_back(b);
    int pts = 0;
    const Cylinder c = fit_shape(s, 100, random_view(rng, b.center, dist(rng)), 200 + unsigned(i), &pts);
    accepted += c.valid;
    // The first reason (a refit after taking faces out appends its own after "; with").
    by_radius += c.reason.substr(0, c.reason.find("; with")).find("radius_range_m") != std::string::npos;
    flat += c.reason.find("flat faces") != std::string::npos;
    if (c.valid || c.reason.find("flat faces") == std::string::npos)
      std::printf("  box %d (%d points): %s\n", i, pts, c.valid ? "ACCEPTED" : c.reason.c_str());
  }
  std::printf("random boxes: %d/%d accepted, %d refused as flat faces, %d by the radius window\n", accepted,
              n, flat, by_radius);
  EXPECT_EQ(accepted, 0);
  EXPECT_EQ(by_radius, 0);
  EXPECT_GE(flat, n * 3 / 4);
}

// Balls of radius 25-70 mm: never a cylinder; refused as a sphere.
TEST(CylinderShapes, RandomPoseSpheresAreNotCylinders) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> rad(0.025, 0.07), dist(0.5, 1.0);
  const int n = 40;
  int accepted = 0, sphere = 0;
  for (int i = 0; i < n; ++i) {
    synth::Scene s;
    s.floor = false;
    const synth::Sphere sp{{-0.1, 0, 0.3}, rad(rng)};
    s.spheres.push_back(sp);
    const Cylinder c = fit_shape(s, 200, random_view(rng, sp.center, dist(rng)), 300 + unsigned(i), nullptr);
    accepted += c.valid;
    sphere += c.reason.find("sphere") != std::string::npos;
    if (c.reason.find("sphere") == std::string::npos)
      std::printf("  sphere %d (r %.1f mm): %s\n", i, sp.radius * 1e3,
                  c.valid ? "ACCEPTED" : c.reason.c_str());
  }
  std::printf("random spheres: %d/%d accepted, %d refused as a sphere\n", accepted, n, sphere);
  EXPECT_EQ(accepted, 0);
  EXPECT_EQ(sphere, n);
}

// The red half of a soup can's label: a band of the lateral surface (radius 25-45 mm, 0.8-1.2 x the radius
// tall) under a lid and over the rest of the can, only the band in the mask, seen from random views
// 35-80 deg off the axis. A sphere of about the radius explains such a band as well as the cylinder does,
// but its normals do not tilt along the axis as a sphere's do: every band is a cylinder, radius within
// 3 mm. (Without the tilt rule 6 of these 30 are refused as spheres, and so is the real soup can of
// tests/data/uois_image_0000.)
TEST(CylinderShapes, ABandOfACanIsNotASphere) {
  std::mt19937 rng(25);
  std::uniform_real_distribution<double> rad(0.025, 0.045), rel(0.8, 1.2), dist(0.5, 0.9);
  const int n = 30;
  int found = 0, as_sphere = 0;
  double r_max = 0;
  for (int i = 0; i < n; ++i) {
    synth::Scene s;
    s.floor = false;
    const double r = rad(rng), band = r * rel(rng), lid = 0.004, rest = 1.5 * r;
    const Eigen::Vector3d axis = random_unit(rng), c(0.1, -0.1, 0.3);
    s.cylinders.push_back({c, axis, r, band});
    s.cylinders.push_back({c + axis * (band + lid) / 2, axis, r, lid});
    s.cylinders.push_back({c - axis * (band + rest) / 2, axis, r, rest});
    Eigen::Isometry3d T;
    double off = 0;
    do {
      T = random_view(rng, c, dist(rng));
      off = synth::axis_angle_deg(-T.linear().col(2), axis);  // 0: looking down onto the lid
    } while (off < 35 || off > 80);
    const Cylinder f = fit_shape(s, 10, T, 500 + unsigned(i), nullptr);
    as_sphere += f.reason.find("sphere") != std::string::npos;
    if (!f.valid) {
      std::printf("  band %d (r %.1f mm, %.0f mm tall, %.0f deg off the axis) refused: %s\n", i, r * 1e3,
                  band * 1e3, off, f.reason.c_str());
      continue;
    }
    ++found;
    r_max = std::max(r_max, std::abs(f.radius_m - r));
  }
  std::printf("label bands: %d/%d found, %d refused as spheres, radius error max %.2f mm\n", found, n,
              as_sphere, r_max * 1e3);
  EXPECT_EQ(as_sphere, 0);
  EXPECT_EQ(found, n);
  EXPECT_LE(r_max, 0.003);
}

// A can (r 33 mm, 10 cm) with rolled rims (r 34.5 mm, 4 mm tall) at both ends, lying or standing on the
// floor, its lids in view, and a mask 3 px wider than the can (colour bleeding onto the support): seen
// from 20 random oblique views, the radius stays within 3 mm and the axis within 3 deg.
TEST(CylinderShapes, RimsLidsAndSupportDoNotPullTheRadius) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> yaw(-3.14159, 3.14159), dist(0.6, 1.0);
  const double r = 0.033, L = 0.10, rim = 0.0345, rim_len = 0.004;
  double r_max = 0, a_max = 0;
  int valid = 0;
  const int n = 20;
  for (int i = 0; i < n; ++i) {
    const bool standing = i % 2 == 1;
    const double y = yaw(rng);
    const Eigen::Vector3d axis =
        standing ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(std::cos(y), std::sin(y), 0);
    const Eigen::Vector3d c = standing ? Eigen::Vector3d(0, 0, L / 2) : Eigen::Vector3d(0, 0, rim);
    synth::Scene s;
    s.cylinders.push_back({c, axis, r, L});
    s.cylinders.push_back({c + axis * (L / 2 - rim_len / 2), axis, rim, rim_len});
    s.cylinders.push_back({c - axis * (L / 2 - rim_len / 2), axis, rim, rim_len});
    Eigen::Isometry3d T;
    do {
      T = random_view(rng, c, dist(rng));
    } while (synth::axis_angle_deg(T.linear().col(2), axis) < 35);
    const Camera cam;
    synth::Render rr = synth::render(s, cam, T);
    synth::add_noise(rr.depth, -1, 400 + unsigned(i));
    cv::Mat mask = rr.mask(10) | rr.mask(11) | rr.mask(12);
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    const Cylinder f = fit_cylinder(masked_cloud(rr.depth, cam, mask, T, graph_cloud()), graph_config());
    if (!f.valid) {
      std::printf("  can %d (%s) refused: %s\n", i, standing ? "standing" : "lying", f.reason.c_str());
      continue;
    }
    ++valid;
    r_max = std::max(r_max, std::abs(f.radius_m - r));
    a_max = std::max(a_max, synth::axis_angle_deg(f.axis, axis));
  }
  std::printf("cans with rims, lids, support: %d/%d valid, radius error max %.2f mm, axis max %.2f deg\n",
              valid, n, r_max * 1e3, a_max);
  EXPECT_EQ(valid, n);
  EXPECT_LE(r_max, 0.003);
  EXPECT_LE(a_max, 3.0);
}

// Real data: the milk carton of pcl_milk_clorox_kinect (a box with printed faces, Kinect v1) is not a
// cylinder, and the fit says it is flat, not merely outside the radius window.
TEST(CylinderShapes, RealMilkCartonIsNotACylinder) {
  pcl::PointCloud<pcl::PointXYZRGBA> pc;
  const std::string file = GF_TEST_DATA "/pcl_milk_clorox_kinect/milk_cartoon_all_small_clorox.pcd";
  ASSERT_EQ(pcl::io::loadPCDFile(file, pc), 0) << file;
  ASSERT_EQ(pc.width, 640u);
  cv::Mat xyz(480, 640, CV_32FC3);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const auto& p = pc.at(u, v);
      xyz.at<cv::Vec3f>(v, u) = cv::Vec3f(p.x, p.y, p.z);
    }
  auto fit_rect = [&](const cv::Rect& r) {
    cv::Mat mask = cv::Mat::zeros(480, 640, CV_8UC1);
    mask(r).setTo(255);
    return fit_cylinder(masked_cloud(xyz, mask, Eigen::Isometry3d::Identity(), graph_cloud()),
                        graph_config());
  };
  // The carton spans about u 232-325, v 58-232 in the colour image.
  const Cylinder carton = fit_rect({238, 64, 82, 160});
  std::printf("milk carton: %s (radius %.4f, arc %.0f deg, inlier ratio %.2f)\n",
              carton.valid ? "ACCEPTED" : carton.reason.c_str(), carton.radius_m, carton.arc_deg,
              carton.inlier_ratio);
  EXPECT_FALSE(carton.valid);
  EXPECT_NE(carton.reason.find("flat faces"), std::string::npos) << carton.reason;
  // The bleach jug (a rounded box with a handle, u 400-497, v 68-258): printed for the record only.
  const Cylinder jug = fit_rect({405, 120, 85, 130});
  std::printf("bleach jug body: %s (radius %.4f, arc %.0f deg, inlier ratio %.2f)\n",
              jug.valid ? "accepted" : jug.reason.c_str(), jug.radius_m, jug.arc_deg, jug.inlier_ratio);
}

namespace {

// The visible side of a surface of revolution about the axis through `base` along `axis`, with radius
// r(s) at axial position s in [0, h], seen from `eye`: points on a 2.5 mm grid of (s, arc length) whose
// outward normal faces the eye, each moved along its view ray by N(0, 1.5 mm) (a Kinect-class sensor at
// 0.5-1 m) and its normal tilted by N(0, 5 deg) per component.
template <class Radius>
Points revolution_cloud(const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double h, Radius r,
                        const Eigen::Vector3d& eye, std::mt19937& rng) {
  std::normal_distribution<double> depth_noise(0, 0.0015), normal_noise(0, 5 * M_PI / 180);
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  Points pts;
  for (double s = 0; s <= h; s += 0.0025) {
    const double rs = r(s), slope = (r(std::min(h, s + 1e-4)) - r(std::max(0.0, s - 1e-4))) /
                                    (std::min(h, s + 1e-4) - std::max(0.0, s - 1e-4));
    const int steps = std::max(8, int(2 * M_PI * rs / 0.0025));
    for (int k = 0; k < steps; ++k) {
      const double th = 2 * M_PI * k / steps;
      const Eigen::Vector3d radial = std::cos(th) * e1 + std::sin(th) * e2;
      const Eigen::Vector3d p = base + s * axis + rs * radial;
      Eigen::Vector3d n = (radial - slope * axis).normalized();
      const Eigen::Vector3d ray = (p - eye).normalized();
      if (n.dot(ray) > -0.1) continue;  // facing away, or seen at a grazing angle
      n = (n + Eigen::Vector3d(normal_noise(rng), normal_noise(rng), normal_noise(rng))).normalized();
      pts.xyz.push_back(p + depth_noise(rng) * ray);
      pts.normals.push_back(n);
    }
  }
  return pts;
}

}  // namespace

// A can's wall is straight, a bowl's bends. Surfaces of revolution at random poses, seen from 0.5-1.0 m at
// least 35 deg off the axis, sensor-like noise: straight walls (radius 20-60 mm, 6-15 cm long) are all
// cylinders, radius within 3 mm. Bowls: a wall whose profile is a quarter ellipse, rim radius 40-75 mm,
// 1-2 x as deep as wide, seen from the rim down 0.8-0.95 of that depth (where it bends towards its foot):
// at most a tenth are accepted, fewer than half as many as without the taper test (measured: 2 of 30, and
// 11 without it; the sphere test takes most of the others).
// Not covered: a bowl seen only near its rim, or a cup's straight sloping wall: a cylinder tilted by about
// the slope fits the visible half of such a wall within the sensor's noise, normals included (measured: a
// steep elliptic wall seen down half its depth leaves 0.4-2.9 mm of bend); one view cannot tell it.
TEST(CylinderShapes, BowlsAreNotCylinders) {
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> rad(0.02, 0.06), len(0.06, 0.15), dist(0.5, 1.0), rim(0.04, 0.075),
      deep(1.0, 2.0), seen(0.8, 0.95);
  const int n = 30;
  int cans = 0, bowls = 0, tapered = 0, without_taper = 0;
  double r_max = 0;
  CylinderConfig no_taper = graph_config();
  no_taper.max_taper_m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = random_unit(rng), base(0.05, -0.05, 0.3);
    Eigen::Vector3d dir;
    do dir = random_unit(rng);
    while (synth::axis_angle_deg(dir, axis) < 35);
    const Eigen::Vector3d eye = base + dist(rng) * dir;
    const double r0 = rad(rng), h = len(rng), R = rim(rng), H = deep(rng) * R, d = seen(rng) * H;
    const Cylinder can = fit_cylinder(revolution_cloud(
                                          base, axis, h, [&](double) { return r0; }, eye, rng),
                                      graph_config());
    // s = 0 at the deepest point seen, s = d at the rim.
    const Points bowl_pts = revolution_cloud(
        base, axis, d, [&](double s) { return R * std::sqrt(1 - (d - s) * (d - s) / (H * H)); }, eye, rng);
    const Cylinder bowl = fit_cylinder(bowl_pts, graph_config());
    cans += can.valid;
    if (can.valid) r_max = std::max(r_max, std::abs(can.radius_m - r0));
    bowls += bowl.valid;
    tapered += bowl.reason.find("radius changes") != std::string::npos;
    without_taper += fit_cylinder(bowl_pts, no_taper).valid;
    if (!can.valid) std::printf("  can %d (r %.1f mm) refused: %s\n", i, r0 * 1e3, can.reason.c_str());
    if (bowl.valid)
      std::printf("  bowl %d (rim %.1f mm, %.2f x as deep) ACCEPTED: r %.1f mm\n", i, R * 1e3, H / R,
                  bowl.radius_m * 1e3);
  }
  std::printf(
      "surfaces of revolution: %d/%d cans (radius error max %.2f mm), %d/%d bowls accepted (%d "
      "refused for their taper; %d accepted without the taper test)\n",
      cans, n, r_max * 1e3, bowls, n, tapered, without_taper);
  EXPECT_EQ(cans, n);
  EXPECT_LE(r_max, 0.003);
  EXPECT_LE(bowls, n / 10);
  EXPECT_LT(2 * bowls, without_taper);
}

// A red object on the floor (object id 0), alone or with a red box 5-25 mm beside it that hides part of it
// from some views, rendered by the simulator (Kinect noise) from a random tabletop view 0.9-1.5 m away; its
// pixels (the object id) as a cloud as graphs/find_cylinders.json makes it, fitted with `cfg`. `visible` is
// its pixel count.
namespace {
struct Beside {
  gf::sim::World world;
  Eigen::Isometry3d T_world_camera;
};

Beside random_scene(gf::sim::Object o, bool with_box, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  Beside b;
  b.world.camera.depth_jitter_ms = 0;
  b.world.objects.push_back(o);
  if (with_box) {
    gf::sim::Object box = gf::test::random_red_object("box", gf::sim::Shape::Box, rng);
    const double a = 2 * 3.14159265358979323846 * U(rng), gap = 0.005 + 0.02 * U(rng);
    const double reach = o.radius + gap + 0.5 * std::max(box.size.x(), box.size.y());
    box.position = {reach * std::cos(a), reach * std::sin(a), gf::test::rest_height(box)};
    b.world.objects.push_back(box);
  }
  b.T_world_camera = gf::test::random_tabletop_view(rng, {0, 0, 0.05});
  return b;
}

Cylinder fit_object(const Beside& b, unsigned seed, const CylinderConfig& cfg, int* visible) {
  gf::sim::Simulator sim(b.world, seed);
  const gf::sim::Frame f = sim.render(b.T_world_camera, 1'000'000'000);
  const cv::Mat mask = f.object_ids == 0;
  *visible = cv::countNonZero(mask);
  return fit_cylinder(
      masked_cloud(f.depth, sim.camera(), mask, f.T_world_camera, gf::testing::find_cylinders_cloud()), cfg);
}

}  // namespace

// Two tests of cylinder_ransac tell a can from what mimics one at a metre and more, and must never refuse a
// can:
// - two faces (max_faces_ratio 1): a box's edge, rounded by the depth normals' step (8 mm) and their noise,
//   fits a cylinder whose normals turn in the median as a cylinder's would (min_normal_turn), but in two
//   plateaus about 90 degrees apart; such edges were the largest class of false cylinders of the mixed
//   tabletops (28 of 52 on seeds 8801-8840). On a can the two halves of its arc lie half the arc apart (30
//   deg on the narrowest arc min_arc_deg admits, under the test's 45), and a step explains its normals
//   worse than the cylinder;
// - the wall's tilt along the axis away from its ends (max_wall_tilt 0.3): a lying fruit's band, fitted
//   within the distance threshold, tilts by r^2 / c^2 (c its half-length); a can's wall not at all.
// Over cans standing and lying, alone and with a box beside them that hides part of their arc (the narrow
// arcs are where the two-faces models come closest): every can found without the tests is found with them
// (measured 203 of 233; the one misfit, a lid and the wall's top fitted at 71.8 mm, is refused as curved).
// What the tests refuse in the graph's scenes is measured in test_graphs_cylinders (MixedRedTabletops,
// ASmallCanAmongThirtyRedBoxesIsACandidate, RedFruitIsNotACylinder).
TEST(CylinderShapes, ACanIsNeverTakenForTwoFacesOrACurvedWall) {
  std::mt19937 rng(41);
  CylinderConfig without = graph_config();
  without.max_faces_ratio = 0;
  without.max_wall_tilt = 0;
  int cans = 0, found_without = 0, found = 0, narrow = 0, misfits = 0, misfits_refused = 0;
  for (int i = 0; i < 240; ++i) {
    const Beside b =
        random_scene(gf::test::random_red_object("can", gf::sim::Shape::Cylinder, rng), i % 3 != 0, rng);
    int px = 0;
    const Cylinder off = fit_object(b, 700 + unsigned(i), without, &px);
    const Cylinder on = fit_object(b, 700 + unsigned(i), graph_config(), &px);
    if (px < 400) continue;  // off the image, or hidden behind the box
    ++cans;
    // Found: accepted with the can's radius within 6 mm (issue 9's tolerance); a fit accepted with another
    // radius is a misfit (the lid and the wall's top seen from above, fitted at twice the radius), which
    // either test may refuse.
    const double r = b.world.objects[0].radius;
    auto is_found = [r](const Cylinder& c) { return c.valid && std::abs(c.radius_m - r) <= 0.006; };
    found_without += is_found(off), found += is_found(on), narrow += is_found(off) && off.arc_deg <= 80;
    misfits += off.valid && !is_found(off), misfits_refused += off.valid && !is_found(off) && !on.valid;
    if (is_found(off) && !is_found(on))
      std::printf("  can %d (r %.1f mm) lost: %s\n", i, r * 1e3, on.reason.c_str());
    if (off.valid && !is_found(off))
      std::printf("  can %d (r %.1f mm) misfitted without the tests (r %.1f mm, arc %.0f); with them: %s\n",
                  i, r * 1e3, off.radius_m * 1e3, off.arc_deg, on.valid ? "accepted" : on.reason.c_str());
  }
  std::printf(
      "cans: %d of %d found without the two-faces and wall-tilt tests (%d on an arc of 80 deg or less), %d "
      "with them; %d misfits without, %d of them refused with\n",
      found_without, cans, narrow, found, misfits, misfits_refused);
  EXPECT_GE(cans, 120);
  EXPECT_GE(narrow, 8);  // measured 10: the narrow arcs are there
  EXPECT_EQ(found, found_without);
}
