// check_tangent_faces (stages/geometry/tangent_face.hpp) on analytic scenes (geometry_synth.hpp), with the
// fit and cloud of graphs/find_cylinders.json and Kinect-like depth noise:
//   - true cylinders are never refused: free in space at any axis, lying on the floor seen from as low as
//     10 degrees (the floor then meets the lower outline almost tangentially), standing against a box
//     (touching it), and half hidden behind a nearer box;
//   - the rounded vertical edge of a standing box is refused, whether the cylinder is the edge's own or
//     what the fit makes of the region around the edge, with and without a can hiding one face (most of
//     them: a face seen at more than about 80 degrees cannot be told from an outline).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "find_cylinders_config.hpp"
#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/tangent_face.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

using gf::testing::random_unit;

using synth::camera_at;

struct Tally {
  int fitted = 0, refused = 0;
};

// Fit the object `id` of the scene as the graph would and check the fit; true when a fit was accepted.
bool fit_and_check(const synth::Scene& s, int id, const Eigen::Isometry3d& T, unsigned seed, Tally& t,
                   std::string* why) {
  const Camera cam;
  synth::Render r = synth::render(s, cam, T);
  synth::add_noise(r.depth, -1, seed);
  const cv::Mat mask = r.mask(id);
  if (cv::countNonZero(mask) < 200) return false;
  const Cylinder fit = fit_cylinder(masked_cloud(r.depth, cam, mask, T, gf::testing::find_cylinders_cloud()),
                                    gf::testing::find_cylinders_fit());
  if (!fit.valid) return false;
  ++t.fitted;
  TangentFaceReport rep;
  const Cylinder out = check_tangent_faces(fit, r.depth, cam, T, {}, &rep);
  if (!out.valid) {
    ++t.refused;
    *why = out.reason + "\n" + rep.note;
  }
  return true;
}

}  // namespace

TEST(TangentFaces, TrueCylindersAreNeverRefused) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  Tally free_, lying, against, hidden;
  std::string why;
  for (int i = 0; i < 25; ++i) {
    const double radius = 0.02 + 0.04 * U(rng), length = 0.08 + 0.17 * U(rng);
    const double dist = 0.5 + 0.5 * U(rng);
    {  // free in space, any axis, seen at least 35 degrees off it
      synth::Scene s;
      synth::Cyl c{{0, 0, 0.3}, random_unit(rng), radius, length};
      s.cylinders.push_back(c);
      Eigen::Isometry3d T;
      do {
        T = camera_at(c.center, dist, 2 * synth::kPi * U(rng), 0.2 + 1.2 * U(rng));
      } while (synth::axis_angle_deg(T.translation() - c.center, c.axis) < 35);
      if (fit_and_check(s, 10, T, 100 + unsigned(i), free_, &why)) {
        EXPECT_EQ(free_.refused, 0) << why;
      }
    }
    {  // lying on the floor, seen from 10-40 degrees up, 35-90 degrees off its axis
      synth::Scene s;
      const double yaw = 2 * synth::kPi * U(rng);
      synth::Cyl c{{0, 0, radius}, {std::cos(yaw), std::sin(yaw), 0}, radius, length};
      s.cylinders.push_back(c);
      const double off = (35 + 55 * U(rng)) * synth::kPi / 180 * (U(rng) < 0.5 ? -1 : 1);
      const auto T = camera_at(c.center, dist, yaw + off, (10 + 30 * U(rng)) * synth::kPi / 180);
      if (fit_and_check(s, 10, T, 200 + unsigned(i), lying, &why)) {
        EXPECT_EQ(lying.refused, 0) << why;
      }
    }
    {  // standing against a box's face (touching it), seen from anywhere in front of the face
      synth::Scene s;
      synth::Cyl c{{0, 0, length / 2}, {0, 0, 1}, radius, length};
      s.cylinders.push_back(c);
      synth::Box b;
      b.half = {0.03, 0.08, 0.12};
      b.center = {-radius - b.half.x(), 0.02, b.half.z()};
      s.boxes.push_back(b);
      const auto T = camera_at(c.center, dist, (-75 + 150 * U(rng)) * synth::kPi / 180,
                               (10 + 40 * U(rng)) * synth::kPi / 180);
      if (fit_and_check(s, 10, T, 300 + unsigned(i), against, &why)) {
        EXPECT_EQ(against.refused, 0) << why;
      }
    }
    {  // standing, one side hidden behind a lower box nearer the camera
      synth::Scene s;
      synth::Cyl c{{0, 0, length / 2}, {0, 0, 1}, radius, length};
      s.cylinders.push_back(c);
      const double az = 2 * synth::kPi * U(rng);
      const Eigen::Vector3d toward(std::cos(az), std::sin(az), 0), across(-std::sin(az), std::cos(az), 0);
      synth::Box b;
      b.half = {0.02, 0.06, 0.7 * length / 2};
      b.yaw_rad = az;
      b.center = (radius + 0.06) * toward + (0.05 + radius * (U(rng) - 0.5)) * across;
      b.center.z() = b.half.z();
      s.boxes.push_back(b);
      const auto T = camera_at(c.center, dist, az, (10 + 30 * U(rng)) * synth::kPi / 180);
      if (fit_and_check(s, 10, T, 400 + unsigned(i), hidden, &why)) {
        EXPECT_EQ(hidden.refused, 0) << why;
      }
    }
  }
  std::printf(
      "true cylinders refused / fitted: free %d/%d, lying %d/%d, against a box %d/%d, half hidden %d/%d\n",
      free_.refused, free_.fitted, lying.refused, lying.fitted, against.refused, against.fitted,
      hidden.refused, hidden.fitted);
  // Each family must really have been checked (a fit accepted) in most trials.
  EXPECT_GE(free_.fitted, 20);
  EXPECT_GE(lying.fitted, 20);
  EXPECT_GE(against.fitted, 20);
  EXPECT_GE(hidden.fitted, 15);
}

// A box standing on the floor (a cracker box to a shoe box, vertical edges rounded 10-25 mm), seen with one
// vertical edge towards the camera (up to 35 degrees off the edge's bisector, so one face may be seen at
// 80 degrees), in half the trials with a can in front of one face. The cylinder of the rounded edge itself
// is refused (at least 27 of 30 times), and so is what the fit makes of the box's points within 2 radii of
// that edge (at least half of the fits it accepts; the others are wider than the edge and end elsewhere).
TEST(TangentFaces, TheRoundedEdgeOfABoxIsRefused) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(0, 1);
  const Camera cam;
  int edges = 0, edges_refused = 0;
  Tally fits;
  for (int i = 0; i < 30; ++i) {
    synth::Scene s;
    synth::Box b;
    b.half = {0.05 + 0.05 * U(rng), 0.03 + 0.05 * U(rng), 0.08 + 0.07 * U(rng)};
    b.center = {0, 0, b.half.z()};
    b.yaw_rad = 2 * synth::kPi * U(rng);
    b.round = 0.01 + 0.015 * U(rng);
    s.boxes.push_back(b);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(b.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d axis_c =
        b.center + R * Eigen::Vector3d(b.half.x() - b.round, b.half.y() - b.round, 0);  // the edge's axis
    const Eigen::Vector3d out = (R * Eigen::Vector3d(1, 1, 0)).normalized();
    const double az = std::atan2(out.y(), out.x()) + (-35 + 70 * U(rng)) * synth::kPi / 180;
    const double dist = 0.6 + 0.5 * U(rng);
    const auto T = camera_at(axis_c, dist, az, (5 + 30 * U(rng)) * synth::kPi / 180);
    if (i % 2) {  // a can nearer the camera, in front of one face
      const Eigen::Vector3d eye = T.translation(), to_eye = (eye - axis_c).normalized();
      const Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(to_eye).normalized();
      synth::Cyl c{axis_c + 0.25 * to_eye + (U(rng) < 0.5 ? -1 : 1) * 0.06 * side, {0, 0, 1}, 0.033, 0.12};
      c.center.z() = 0.06;
      s.cylinders.push_back(c);
    }
    synth::Render r = synth::render(s, cam, T);
    synth::add_noise(r.depth, -1, 500 + unsigned(i));
    Cylinder edge;
    edge.valid = true;
    edge.axis = Eigen::Vector3d::UnitZ();
    edge.center = axis_c;
    edge.radius_m = b.round;
    edge.length_m = 1.8 * b.half.z();
    TangentFaceReport rep;
    const Cylinder res = check_tangent_faces(edge, r.depth, cam, T, {}, &rep);
    ++edges;
    if (!res.valid) {
      ++edges_refused;
      EXPECT_NE(res.reason.find("rounded edge of a box"), std::string::npos) << res.reason;
    } else {
      std::printf("box %d: its rounded edge passed\n%s", i, rep.note.c_str());
    }
    // What the fit makes of the box's points near that edge (as depth_cut leaves a strip of a box).
    cv::Mat near = cv::Mat::zeros(r.depth.size(), CV_8UC1);
    for (int v = 0; v < r.depth.rows; ++v)
      for (int u = 0; u < r.depth.cols; ++u) {
        const float z = r.depth.at<float>(v, u);
        if (r.ids.at<int>(v, u) != 100 || !std::isfinite(z)) continue;
        Eigen::Vector3d q = synth::pixel_point(cam, T, u, v, z) - axis_c;
        q.z() = 0;
        if (q.norm() < 2 * b.round + 0.01) near.at<uchar>(v, u) = 255;
      }
    const Cylinder fit =
        fit_cylinder(masked_cloud(r.depth, cam, near, T, gf::testing::find_cylinders_cloud()),
                     gf::testing::find_cylinders_fit());
    if (!fit.valid) continue;
    ++fits.fitted;
    TangentFaceReport frep;
    if (!check_tangent_faces(fit, r.depth, cam, T, {}, &frep).valid) ++fits.refused;
  }
  std::printf("rounded box edges refused: %d/%d; fits accepted around the edge and refused: %d/%d\n",
              edges_refused, edges, fits.refused, fits.fitted);
  // A face seen beyond about 80 degrees is a steeper step than its slope allows, like an outline: such an
  // edge can pass. The measured figures: 29 of 30 edges; 4 of the 7 fits the box's edge region gave.
  EXPECT_GE(edges_refused, 27);
  EXPECT_GE(fits.fitted, 5);
  EXPECT_GE(fits.refused, fits.fitted / 2);
}
