// plane_contour (stages/geometry/plane_contour.hpp): shelf edge distance vs ground truth, side-grasp
// feasibility over 50 trials with the d_max boundary inside, approach pose, and the refusals (edge out of
// view, image border nearer, no depth, object off the support).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/plane_contour.hpp"
#include "graspflow/stages/geometry/plane_fit.hpp"
#include "graspflow/stages/sim/simulator.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

// A shelf: x in [-0.6, 0.6], y in [0, 0.5], top at z = 0.8; its front edge is the line y = 0 (the floor is
// below it). A cylinder (r 4 cm, 20 cm) stands on it at (x0, y0); the camera looks straight down from
// `above` m over the shelf top, a little off the object (as the mission approaches a blob).
struct Shelf {
  Camera cam;
  Eigen::Isometry3d T;
  synth::Render r;
  Blob blob;
  Eigen::Vector3d object;  // axis at the top
};

Shelf shelf_scene(double x0, double y0, double above, const Eigen::Vector2d& cam_offset) {
  Shelf s;
  synth::Scene sc;
  sc.boxes.push_back({{0, 0.25, 0.4}, {0.6, 0.25, 0.4}, 0});
  sc.cylinders.push_back({{x0, y0, 0.9}, {0, 0, 1}, 0.04, 0.20});
  const Eigen::Vector3d eye(x0 + cam_offset.x(), y0 + cam_offset.y(), 0.8 + above);
  s.T = synth::look_at(eye, {eye.x(), eye.y(), 0}, Eigen::Vector3d::UnitX());
  s.r = synth::render(sc, s.cam, s.T);
  s.blob = synth::blob_of(s.r.mask(10));
  s.object = {x0, y0, 1.0};
  return s;
}

}  // namespace

// 50 trials, the object 5-25 cm from the front edge (d_max 15 cm inside that range): distance error
// <= 0.5 cm max, every feasibility decision right, approach pose 0.7 m out from the edge facing the object.
TEST(PlaneContour, ShelfEdgeFiftyTrials) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> ux(-0.3, 0.3), uy(0.05, 0.25), ua(0.6, 0.9), uo(-0.02, 0.02);
  double worst = 0, mean = 0, worst_yaw = 0;
  int right = 0, feasible = 0;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    const double x0 = ux(rng), y0 = uy(rng);
    const Shelf s = shelf_scene(x0, y0, ua(rng), {uo(rng), uo(rng)});
    const PlaneEdge e = plane_contour(s.r.depth, s.blob, s.cam, s.T, nullptr);
    ASSERT_TRUE(e.valid) << "trial " << i << ": " << e.reason;
    const double err = std::abs(e.distance_m - y0);
    worst = std::max(worst, err);
    mean += err / n;
    right += e.feasible == (y0 <= 0.15);
    EXPECT_EQ(e.d_max_m, 0.15);  // recorded for the planner's refusal message
    feasible += y0 <= 0.15;
    EXPECT_NEAR(e.support_height_m, 0.8, 0.002);
    EXPECT_NEAR(e.edge_point.y(), 0, 0.005);
    EXPECT_LE(synth::angle_deg(e.outward, -Eigen::Vector3d::UnitY()), 2.0);
    // Approach: 0.7 m from the edge along outward, at the object's height, facing the object (+y, 90 deg).
    const Eigen::Vector3d a = e.approach.translation();
    EXPECT_NEAR((a - e.edge_point).head<2>().norm(), 0.7, 1e-9);
    EXPECT_NEAR(a.z(), 1.0, 0.002);
    worst_yaw = std::max(worst_yaw, std::abs(e.approach_yaw_deg - 90));
    const Eigen::Vector3d body_x = e.approach.linear().col(0);
    EXPECT_GT(body_x.dot((s.object - a).normalized()), 0.999);
  }
  std::printf(
      "edge distance error mean %.2f mm, max %.2f mm; feasibility right %d/%d (%d feasible); worst "
      "approach yaw error %.2f deg\n",
      mean * 1e3, worst * 1e3, right, n, feasible, worst_yaw);
  EXPECT_LE(worst, 0.005);
  EXPECT_EQ(right, n);
  EXPECT_GT(feasible, 10);  // the boundary lies inside the set
  EXPECT_LT(feasible, 40);
  EXPECT_LE(worst_yaw, 1.0);
}

// The same protocol through the simulator's Kinect model (noise, depth missing at the shelf edge and the
// object's border): 50 trials, ground truth from sim::distance_to_shelf_edge, error <= 0.5 cm max, every
// feasibility decision right.
TEST(PlaneContour, ShelfEdgeWithSimulatorKinectNoise) {
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> ux(-0.3, 0.3), uy(0.05, 0.25), ua(0.6, 0.9), uo(-0.02, 0.02);
  double worst = 0, mean = 0;
  int right = 0, valid = 0;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    sim::World w;
    sim::Shelf shelf;
    shelf.center = {0, 0.25, 0.4};
    shelf.size = {1.2, 0.5, 0.8};
    w.shelves.push_back(shelf);
    sim::Object o;
    o.id = "cyl";
    o.standing = true;
    o.position = {ux(rng), uy(rng), 0.9};
    w.objects.push_back(o);
    sim::Simulator simulator(w, 500 + unsigned(i));
    const Eigen::Vector3d eye(o.position.x() + uo(rng), o.position.y() + uo(rng), 0.8 + ua(rng));
    const auto T = synth::look_at(eye, {eye.x(), eye.y(), 0}, Eigen::Vector3d::UnitX());
    const sim::Frame f = simulator.render(T, 0);
    const Blob blob = synth::blob_of(sim::object_mask(f.object_ids, 0));
    const PlaneEdge e = plane_contour(f.depth, blob, simulator.camera(), T, nullptr);
    const double truth = sim::distance_to_shelf_edge(shelf, o.position);
    valid += e.valid;
    if (!e.valid) {
      std::printf("  trial %d refused: %s\n", i, e.reason.c_str());
      continue;
    }
    const double err = std::abs(e.distance_m - truth);
    if (err > 0.004)
      std::printf(
          "  trial %d: truth %.4f found %.4f, edge point (%.3f %.3f %.3f), object (%.3f %.3f), h %.3f\n", i,
          truth, e.distance_m, e.edge_point.x(), e.edge_point.y(), e.edge_point.z(), o.position.x(),
          o.position.y(), e.support_height_m);
    worst = std::max(worst, err);
    mean += err / n;
    right += e.feasible == (truth <= 0.15);
  }
  std::printf(
      "simulator kinect noise: valid %d/%d, edge distance error mean %.2f mm, max %.2f mm, feasibility right "
      "%d/%d\n",
      valid, n, mean * 1e3, worst * 1e3, right, n);
  EXPECT_EQ(valid, n);
  EXPECT_LE(worst, 0.005);
  EXPECT_EQ(right, n);
}

// A round table (r 0.4 m): the edge is curved, the straight-line fit is refused (rms above 3 mm over
// +-10 cm of arc), and the nearest edge point is used: error <= 0.5 cm over 20 trials.
TEST(PlaneContour, RoundTableCurvedEdge) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ang(-3.14159, 3.14159), dist(0.06, 0.25), ua(0.6, 0.9);
  double worst = 0, dir_mean = 0, dir_max = 0;
  for (int i = 0; i < 20; ++i) {
    const Camera cam;
    synth::Scene sc;
    sc.cylinders.push_back({{0, 0, 0.4}, {0, 0, 1}, 0.4, 0.8});  // the table, top at 0.8
    const double a = ang(rng), d = dist(rng), rr = 0.4 - d;
    const Eigen::Vector3d obj(rr * std::cos(a), rr * std::sin(a), 0.9);
    sc.cylinders.push_back({obj, {0, 0, 1}, 0.04, 0.20});
    const auto T =
        synth::look_at({obj.x(), obj.y(), 0.8 + ua(rng)}, {obj.x(), obj.y(), 0}, Eigen::Vector3d::UnitX());
    const synth::Render r = synth::render(sc, cam, T);
    const PlaneEdge e = plane_contour(r.depth, synth::blob_of(r.mask(11)), cam, T, nullptr);
    ASSERT_TRUE(e.valid) << "trial " << i << ": " << e.reason;
    worst = std::max(worst, std::abs(e.distance_m - d));
    const double de = synth::angle_deg(e.outward, {std::cos(a), std::sin(a), 0});
    dir_mean += de / 20;
    dir_max = std::max(dir_max, de);
  }
  // The outward direction is reported, not held to the shelf's 1 deg: on a curve the distance is flat around
  // the nearest point, so a pixel along the arc turns the direction by atan(px / distance).
  std::printf(
      "round table: edge distance error max %.2f mm; outward direction error mean %.2f max %.2f deg\n",
      worst * 1e3, dir_mean, dir_max);
  EXPECT_LE(worst, 0.005);
}

// The support height from a fitted plane, from the param, and automatic agree.
TEST(PlaneContour, SupportFromPlaneParamOrRing) {
  const Shelf s = shelf_scene(0.1, 0.12, 0.7, {0.01, -0.01});
  const PlaneEdge a = plane_contour(s.r.depth, s.blob, s.cam, s.T, nullptr);
  PlaneContourConfig cfg;
  cfg.support_height_m = 0.8;
  const PlaneEdge b = plane_contour(s.r.depth, s.blob, s.cam, s.T, nullptr, cfg);
  CloudConfig cc;
  cc.with_normals = false;
  const Points cloud = masked_cloud(s.r.depth, s.cam, s.r.mask(100), s.T, cc);
  PlaneConfig pc;
  pc.orient_up = true;
  const Plane top = fit_plane(cloud, pc);
  ASSERT_TRUE(top.valid);
  const PlaneEdge c = plane_contour(s.r.depth, s.blob, s.cam, s.T, &top);
  for (const PlaneEdge* e : {&a, &b, &c}) {
    ASSERT_TRUE(e->valid) << e->reason;
    EXPECT_NEAR(e->distance_m, 0.12, 0.005);
    EXPECT_TRUE(e->feasible);
  }
  EXPECT_NEAR(a.distance_m, b.distance_m, 1e-3);
  EXPECT_NEAR(b.distance_m, c.distance_m, 1e-3);
  // A given object point (e.g. the centroid) replaces the back-projected blob centre.
  WorldPoint obj;
  obj.valid = true;
  obj.p = {0.1, 0.2, 1.0};
  const PlaneEdge d = plane_contour(s.r.depth, s.blob, s.cam, s.T, nullptr, {}, &obj);
  EXPECT_NEAR(d.distance_m, 0.2, 0.005);
  EXPECT_FALSE(d.feasible);
}

// The image border is not a shelf edge.
TEST(PlaneContour, ImageBorderIsNotAnEdge) {
  // Low camera: the shelf top fills the view, the front edge (25 cm away) is out of it.
  const Shelf low = shelf_scene(0.0, 0.25, 0.3, {0, 0});
  const PlaneEdge a = plane_contour(low.r.depth, low.blob, low.cam, low.T, nullptr);
  EXPECT_FALSE(a.valid);
  EXPECT_FALSE(a.feasible);
  EXPECT_NE(a.reason.find("image border"), std::string::npos) << a.reason;
  // The front edge is in view, but the object sits near the image's top border: the border is nearer than
  // the visible edge, so the nearest edge may be out of view.
  const Shelf off = shelf_scene(0.0, 0.20, 0.5, {-0.08, 0.0});
  ASSERT_FALSE(off.blob.touches_border);
  const PlaneEdge b = plane_contour(off.r.depth, off.blob, off.cam, off.T, nullptr);
  EXPECT_FALSE(b.valid);
  EXPECT_NE(b.reason.find("image border is nearer"), std::string::npos) << b.reason;
}

TEST(PlaneContour, Refusals) {
  const Shelf s = shelf_scene(0.0, 0.12, 0.7, {0, 0});
  // No depth at the object centre.
  cv::Mat holes = s.r.depth.clone();
  holes(cv::Rect(int(s.blob.center.x) - 5, int(s.blob.center.y) - 5, 11, 11))
      .setTo(std::numeric_limits<float>::quiet_NaN());
  const PlaneEdge a = plane_contour(holes, s.blob, s.cam, s.T, nullptr);
  EXPECT_FALSE(a.valid);
  EXPECT_NE(a.reason.find("no valid depth"), std::string::npos) << a.reason;
  // A support height where there is no support around the object.
  PlaneContourConfig cfg;
  cfg.support_height_m = 0.5;
  const PlaneEdge b = plane_contour(s.r.depth, s.blob, s.cam, s.T, nullptr, cfg);
  EXPECT_FALSE(b.valid);
  EXPECT_NE(b.reason.find("no support around the object"), std::string::npos) << b.reason;
  EXPECT_THROW(plane_contour(cv::Mat(480, 640, CV_8UC1), s.blob, s.cam, s.T, nullptr), std::invalid_argument);
}
