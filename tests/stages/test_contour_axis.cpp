// contour_axis: image yaw of synthetic lying cylinders (rectangles) at known angles, and the world yaw
// through a camera and pose; refusals for round blobs, no blob, rays that miss the plane.
#include "graspflow/stages/vision/contour_axis.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/vision/blob_detect.hpp"
#include "graspflow/stages/vision/contour_tools.hpp"

using gf::vision::AxisConfig;
using gf::vision::contour_axis;

namespace {

gf::Blobs rect(cv::Point2d c, double len, double wid, double angle_deg) {
  constexpr int kShift = 8;
  cv::Mat m(480, 640, CV_8UC1, cv::Scalar(0));
  cv::Point2f pts[4];
  cv::RotatedRect(cv::Point2f(float(c.x), float(c.y)), cv::Size2f(float(len), float(wid)), float(angle_deg))
      .points(pts);
  std::vector<cv::Point> poly;
  for (auto& p : pts) poly.emplace_back(int(std::lround(p.x * 256)), int(std::lround(p.y * 256)));
  cv::fillConvexPoly(m, poly, 255, cv::LINE_8, kShift);
  return gf::vision::blob_detect(m);
}

// The outline of a cylinder seen through a camera: the convex hull of its projected surface points (the
// projection of a convex body is convex), filled with sub-pixel accuracy.
gf::Blobs cylinder_blobs(const Eigen::Vector3d& centre, double yaw_rad, double radius, double length,
                         const gf::Camera& cam, const gf::Pose& pose) {
  const Eigen::Vector3d u(std::cos(yaw_rad), std::sin(yaw_rad), 0),
      v(-std::sin(yaw_rad), std::cos(yaw_rad), 0), w(0, 0, 1);
  const Eigen::Isometry3d T_cw = pose.T_world_camera.inverse();
  std::vector<cv::Point2f> px;
  for (int i = 0; i <= 100; ++i)
    for (int k = 0; k < 180; ++k) {
      const double s = length * (i / 100.0 - 0.5), phi = 2 * M_PI * k / 180;
      const Eigen::Vector3d p = T_cw * (centre + s * u + radius * (std::cos(phi) * v + std::sin(phi) * w));
      px.emplace_back(float(cam.fx * p.x() / p.z() + cam.cx), float(cam.fy * p.y() / p.z() + cam.cy));
    }
  std::vector<cv::Point2f> hull;
  cv::convexHull(px, hull);
  std::vector<cv::Point> poly;
  for (const auto& p : hull) poly.emplace_back(int(std::lround(p.x * 256)), int(std::lround(p.y * 256)));
  cv::Mat m(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  cv::fillConvexPoly(m, poly, 255, cv::LINE_8, 8);
  return gf::vision::blob_detect(m);
}

double axis_error_deg(double a, double b) {
  return std::abs(gf::vision::fold_axis_deg(a - b));
}

}  // namespace

TEST(ContourAxis, ImageYawOfRectanglesAtKnownAngles) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-90, 90), frac(0, 1);
  for (double wid : {21.0, 40.0, 64.0}) {
    double sum = 0, worst = 0;
    const int n = 100;
    for (int k = 0; k < n; ++k) {
      const double truth = angle(rng);
      const auto r =
          contour_axis(rect({320 + frac(rng), 240 + frac(rng)}, 2.5 * wid, wid, truth), AxisConfig{});
      ASSERT_TRUE(r.valid) << r.reason;
      const double e = axis_error_deg(r.image_yaw_deg, truth);
      sum += e, worst = std::max(worst, e);
      EXPECT_NEAR(r.elongation, 2.5, 0.15);
    }
    std::cout << "contour_axis image yaw, 8x20 cm at " << wid << " px wide: mean error " << sum / n
              << " deg, max " << worst << " deg\n";
    EXPECT_LE(sum / n, 1.0);
    EXPECT_LE(worst, 1.0);
  }
}

TEST(ContourAxis, WorldYawThroughACameraLookingDown) {
  // Camera 1 m above a floor at z = 0, looking straight down, image x along world -y, image y along world -x
  // (a yawed body): image angle a maps to a known world yaw.
  gf::Camera cam;
  gf::Pose pose;
  Eigen::Matrix3d R;
  R << 0, -1, 0,  // camera x -> world -y... columns are camera axes in the world
      -1, 0, 0,   //
      0, 0, -1;   // camera z (forward) -> world -z (down)
  pose.T_world_camera.linear() = R;
  pose.T_world_camera.translation() = Eigen::Vector3d(0.5, 0.2, 1.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-90, 90);
  double sum = 0, worst = 0;
  const int n = 50;
  for (int k = 0; k < n; ++k) {
    const double a = angle(rng);
    // Silhouette of an 8 x 20 cm cylinder 0.96 m below the camera (its top): 43.75 x 109.4 px.
    const auto r = contour_axis(rect({319.5, 239.5}, 0.20 * 525 / 0.96, 0.08 * 525 / 0.96, a), AxisConfig{},
                                &cam, &pose);
    ASSERT_TRUE(r.valid) << r.reason;
    ASSERT_TRUE(r.cylinder.valid) << r.cylinder.reason;
    // Image direction (cos a, sin a) maps to world R * (cos a, sin a, 0) = (-sin a, -cos a, 0).
    const double truth = gf::vision::fold_axis_deg(
        std::atan2(-std::cos(a * M_PI / 180), -std::sin(a * M_PI / 180)) * 180 / M_PI);
    const double e = axis_error_deg(r.yaw_deg, truth);
    sum += e, worst = std::max(worst, e);
    EXPECT_NEAR(r.cylinder.center.x(), 0.5, 0.002);  // the image centre is straight below the camera
    EXPECT_NEAR(r.cylinder.center.y(), 0.2, 0.002);
    EXPECT_NEAR(r.cylinder.center.z(), 0.04, 1e-9);
    EXPECT_NEAR(r.cylinder.axis.z(), 0, 1e-9);
  }
  std::cout << "contour_axis world yaw (camera 1 m above, looking down): mean error " << sum / n
            << " deg, max " << worst << " deg\n";
  EXPECT_LE(sum / n, 1.0);
  EXPECT_LE(worst, 1.0);
}

// A camera 1 m above the floor, tilted 35 degrees from looking straight down, and the true outline of a
// lying cylinder (8 cm x 20 cm): perspective turns the outline into a trapezoid, whose axis of symmetry
// is still the image of the cylinder axis.
TEST(ContourAxis, WorldYawThroughATiltedCamera) {
  gf::Camera cam;
  gf::Pose pose;
  Eigen::Matrix3d nadir;
  nadir << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // camera x = world x, camera y = world -y, camera z = world -z
  const double tilt = 35 * M_PI / 180;
  pose.T_world_camera.linear() = nadir * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.T_world_camera.translation() = Eigen::Vector3d(0, 0, 1.0);
  const Eigen::Vector3d optical = pose.T_world_camera.linear().col(2);
  const Eigen::Vector3d aim = Eigen::Vector3d(0, 0, 1.0) + optical * ((0.04 - 1.0) / optical.z());
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> yaw(-M_PI / 2, M_PI / 2), off(-0.15, 0.15);
  double sum = 0, worst = 0, centre_worst = 0;
  const int n = 50;
  for (int k = 0; k < n; ++k) {
    const double truth = yaw(rng);
    const Eigen::Vector3d c = aim + Eigen::Vector3d(off(rng), off(rng), 0);
    const gf::Blobs b = cylinder_blobs(c, truth, 0.04, 0.20, cam, pose);
    ASSERT_EQ(b.items.size(), 1u);
    ASSERT_FALSE(b.items[0].touches_border);
    const auto r = contour_axis(b, AxisConfig{}, &cam, &pose);
    ASSERT_TRUE(r.cylinder.valid) << r.cylinder.reason;
    const double e = axis_error_deg(r.yaw_deg, truth * 180 / M_PI);
    sum += e, worst = std::max(worst, e);
    centre_worst = std::max(centre_worst, (r.cylinder.center - c).head<2>().norm());
  }
  std::cout << "contour_axis world yaw, camera tilted 35 deg: mean error " << sum / n << " deg, max " << worst
            << " deg; silhouette centre off the axis centre by up to " << centre_worst * 100 << " cm\n";
  EXPECT_LE(sum / n, 1.0);
  EXPECT_LE(worst, 1.0);
}

TEST(ContourAxis, RefusesRoundBlobsAndMissingBlobs) {
  cv::Mat m(480, 640, CV_8UC1, cv::Scalar(0));
  cv::circle(m, {320, 240}, 40, 255, cv::FILLED);
  auto r = contour_axis(gf::vision::blob_detect(m), AxisConfig{});
  EXPECT_FALSE(r.valid);
  EXPECT_TRUE(std::isnan(r.yaw_deg));
  EXPECT_NE(r.reason.find("not elongated"), std::string::npos) << r.reason;
  EXPECT_EQ(r.cylinder.reason, r.reason);
  r = contour_axis(gf::vision::blob_detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))), AxisConfig{});
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.reason, "no blob (empty mask)");
}

TEST(ContourAxis, ImageYawOnlyWithoutCameraAndRefusalWhenRaysMissThePlane) {
  const gf::Blobs b = rect({320, 240}, 120, 40, 25);
  auto r = contour_axis(b, AxisConfig{});
  EXPECT_TRUE(r.valid);
  EXPECT_FALSE(r.cylinder.valid);
  EXPECT_EQ(r.cylinder.reason, "no camera and pose: image yaw only");
  EXPECT_NEAR(r.yaw_deg, 25, 1.0);
  gf::Camera cam;
  gf::Pose up;  // identity: camera looking along world +z, the plane z = 0.04 lies ahead only for z < 0.04
  up.T_world_camera.translation() = Eigen::Vector3d(0, 0, 1);
  r = contour_axis(b, AxisConfig{}, &cam, &up);
  EXPECT_FALSE(r.valid);
  EXPECT_FALSE(r.cylinder.valid);
  EXPECT_NE(r.reason.find("do not meet the plane"), std::string::npos) << r.reason;
}
