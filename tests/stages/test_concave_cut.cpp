// concave_cut (stages/geometry/concave_cut.hpp): the concave creases where two objects meet go from a mask,
// and nothing else does. On simulated frames with Kinect noise (the simulator's object ids give each
// pixel's truth), from random views 0.9-1.5 m away, after depth_cut as in find_cylinders.json:
// - a red object alone (a can standing or lying, a box, a ball, a fruit) is never split into two regions;
// - a can standing or lying 1 mm from a red box's face, or beside another can, is one region before the cut
//   and, in about half the views, a region of its own after it (never split, never lost);
// - bad input is refused with both sizes named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/concave_cut.hpp"
#include "graspflow/stages/geometry/depth_cut.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "red_objects.hpp"
#include "tabletop_view.hpp"

namespace {

constexpr int kMinArea = 150;  // find_cylinders.json's min_area_px: a smaller piece is no candidate

// The red mask (every object is red, the floor grey: the object ids are the colour mask's truth) after
// depth_cut, as find_cylinders.json hands it on.
cv::Mat red_mask(const gf::sim::Frame& f) {
  const cv::Mat objects = f.object_ids >= 0;
  return gf::geometry::depth_cut(objects, f.depth, {});
}

// The connected pieces (8-neighbours) of `mask` holding at least kMinArea pixels of object `id`.
std::vector<int> pieces_of(const cv::Mat& labels, const cv::Mat& ids, int32_t id, int n_labels) {
  std::vector<int> n(std::size_t(n_labels), 0);
  for (int v = 0; v < ids.rows; ++v)
    for (int u = 0; u < ids.cols; ++u)
      if (ids.at<int32_t>(v, u) == id) ++n[std::size_t(labels.at<int32_t>(v, u))];
  std::vector<int> out;
  for (int l = 1; l < n_labels; ++l)
    if (n[std::size_t(l)] >= kMinArea) out.push_back(l);
  return out;
}

}  // namespace

// Every surface of one object seen from outside is convex or flat: nothing in it is cut apart.
TEST(ConcaveCut, AnObjectAloneIsNeverSplit) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> U(0, 1);
  const gf::sim::Shape shapes[] = {gf::sim::Shape::Cylinder, gf::sim::Shape::Box, gf::sim::Shape::Sphere,
                                   gf::sim::Shape::Ellipsoid};
  int objects = 0;
  long before_px = 0, after_px = 0;
  for (int i = 0; i < 60; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    gf::sim::Object o = gf::test::random_red_object("o", shapes[i % 4], rng, 0.08, 0.18);
    o.position = {0, 0, gf::test::rest_height(o)};
    w.objects.push_back(o);
    gf::sim::Simulator sim(w, 300 + unsigned(i));
    const gf::sim::Frame f = sim.render(gf::test::random_tabletop_view(rng, {0, 0, 0.05}), 1'000'000'000);
    const cv::Mat mask = red_mask(f);
    const gf::geometry::ConcaveCut cut = gf::geometry::concave_cut(mask, f.depth, sim.camera());
    cv::Mat labels;
    const int n = cv::connectedComponents(cut.mask, labels, 8, CV_32S);
    const int px = cv::countNonZero(mask);
    if (px < 400) continue;  // off the image
    EXPECT_LE(pieces_of(labels, f.object_ids, 0, n).size(), 1u)
        << "scene " << i << ": shape " << int(o.shape) << " split, " << cut.cleared_px << " px cleared";
    ++objects;
    before_px += px;
    after_px += cv::countNonZero(cut.mask);
  }
  EXPECT_GE(objects, 50);  // the rest are off the image or under 400 px
  // What the cut takes from an object alone is noise: specks that the blobs' contours fill again (measured
  // 0.47 % of 82,353 pixels in 51 views).
  const double lost = 1 - double(after_px) / double(before_px);
  EXPECT_LE(lost, 0.006);
  std::printf("%d objects alone, none split; %.3f%% of their %ld pixels cleared\n", objects, 100 * lost,
              before_px);
}

// A can 1 mm from a red box's face (standing, or lying along it) or beside another can: one region with no
// depth jump where they meet. The cut parts them where their surfaces meet in a valley.
TEST(ConcaveCut, TwoObjectsTouchingArePartedWhereTheyMeet) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> U(0, 1);
  int joined = 0, parted = 0, can_lost = 0;
  for (int i = 0; i < 60; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    gf::sim::Object other;
    gf::sim::Object can = gf::test::random_red_object("can", gf::sim::Shape::Cylinder, rng, 0.08, 0.18);
    double reach = 0;  // half the other object's width along x
    if (i % 3 == 2) {
      other = gf::test::random_red_object("can2", gf::sim::Shape::Cylinder, rng, 0.08, 0.18);
      other.standing = can.standing;
      other.yaw_deg = 90;
      reach = other.radius;
    } else {
      other = gf::test::random_red_object("box", gf::sim::Shape::Box, rng, 0.08, 0.18);
      other.yaw_deg = 0;
      reach = other.size.x() / 2;
    }
    other.position = {0, 0, gf::test::rest_height(other)};
    can.yaw_deg = 90;  // lying: along the other's face
    can.position = {reach + can.radius + 0.001, 0, gf::test::rest_height(can)};
    w.objects = {other, can};
    gf::sim::Simulator sim(w, 400 + unsigned(i));
    const gf::sim::Frame f =
        sim.render(gf::test::random_tabletop_view(rng, {can.position.x() / 2, 0, 0.05}), 1'000'000'000);
    const cv::Mat mask = red_mask(f);
    cv::Mat labels;
    int n = cv::connectedComponents(mask, labels, 8, CV_32S);
    const auto o0 = pieces_of(labels, f.object_ids, 0, n), c0 = pieces_of(labels, f.object_ids, 1, n);
    if (o0.size() != 1 || c0.size() != 1 || o0[0] != c0[0]) continue;  // apart in depth or one hidden
    ++joined;
    const gf::geometry::ConcaveCut cut = gf::geometry::concave_cut(mask, f.depth, sim.camera());
    n = cv::connectedComponents(cut.mask, labels, 8, CV_32S);
    const auto o1 = pieces_of(labels, f.object_ids, 0, n), c1 = pieces_of(labels, f.object_ids, 1, n);
    EXPECT_LE(c1.size(), 1u) << "scene " << i << ": the can split";
    if (c1.empty()) {
      ++can_lost;
      continue;
    }
    bool shared = false;
    for (int l : o1) shared |= l == c1[0];
    parted += !shared;
  }
  std::printf("%d scenes where the can and the other make one region: %d parted by the cut, %d cans lost\n",
              joined, parted, can_lost);
  // Measured: 37 joined, 17 parted. The rest meet where the view shows no valley between them (the
  // contact hidden behind the can, or seen edge-on), or where the noise leaves gaps in the cut.
  EXPECT_GE(joined, 35);
  EXPECT_EQ(can_lost, 0);
  EXPECT_GE(parted, 17);
}

TEST(ConcaveCut, BadInputNamesBothSizes) {
  const cv::Mat mask(10, 10, CV_8UC1, cv::Scalar(255)), depth(12, 10, CV_32FC1, cv::Scalar(1.0f));
  gf::Camera cam;
  cam.fx = cam.fy = 500;
  cam.cx = 5, cam.cy = 5;
  try {
    gf::geometry::concave_cut(mask, depth, cam);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("concave_cut"), std::string::npos) << m;
    EXPECT_NE(m.find("10x10"), std::string::npos) << m;
    EXPECT_NE(m.find("10x12"), std::string::npos) << m;
  }
}
