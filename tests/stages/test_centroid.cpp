// centroid (stages/geometry/back_project.hpp): the mean of the masked depth cloud in the world frame.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/back_project.hpp"
#include "graspflow/stages/geometry/pinhole.hpp"

using namespace gf;
using namespace gf::geometry;

// A rectangle of floor pixels: the centroid equals the mean of the analytic floor points of those pixels.
TEST(Centroid, FloorRegionMatchesAnalyticMean) {
  const Camera cam;
  const auto T = synth::look_at({0.3, -0.2, 1.2}, {0.5, 0.1, 0}, Eigen::Vector3d::UnitX());
  const synth::Render r = synth::render(synth::Scene{}, cam, T);
  cv::Mat mask = cv::Mat::zeros(480, 640, CV_8UC1);
  const cv::Rect roi(200, 150, 120, 80);
  mask(roi).setTo(255);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int v = roi.y; v < roi.y + roi.height; ++v)
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      const Eigen::Vector3d d = T.linear() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1);
      sum += T.translation() - T.translation().z() / d.z() * d;
    }
  const Eigen::Vector3d expected = sum / roi.area();
  const WorldPoint c = centroid(mask, r.depth, cam, T);
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_EQ(c.support, roi.area());
  EXPECT_LE((c.p - expected).norm(), 1e-5);
}

// A lying cylinder seen from straight above: the visible surface's centroid lies above the axis (about
// pi r / 4 for an orthographic view of the upper half), which is why the grasp point comes from the fit.
TEST(Centroid, VisibleSurfaceSitsAboveTheAxis) {
  const Camera cam;
  synth::Scene s;
  const synth::Cyl cyl{{0, 0, 0.04}, {1, 0, 0}, 0.04, 0.20};
  s.cylinders.push_back(cyl);
  const auto T = synth::look_at({0, 0, 1.0}, {0, 0, 0}, Eigen::Vector3d::UnitX());
  const synth::Render r = synth::render(s, cam, T);
  Blobs blobs;
  blobs.items.push_back(synth::blob_of(r.mask(10)));
  const WorldPoint c = centroid(blobs, 0, r.depth, cam, T);
  ASSERT_TRUE(c.valid) << c.reason;
  // The blob path (the blob's box only) equals the image-sized mask path.
  const WorldPoint m = centroid(blob_mask(blobs.items[0], r.depth.size()), r.depth, cam, T);
  EXPECT_EQ(m.support, c.support);
  EXPECT_LE((m.p - c.p).norm(), 1e-12);
  EXPECT_NEAR(c.p.x(), 0, 0.002);
  EXPECT_NEAR(c.p.y(), 0, 0.002);
  const double offset = c.p.z() - cyl.center.z();
  std::printf("visible-surface centroid %.1f mm above the axis (pi r / 4 = %.1f mm)\n", offset * 1e3,
              synth::kPi * 0.04 / 4 * 1e3);
  EXPECT_NEAR(offset, synth::kPi * 0.04 / 4, 0.003);
}

TEST(Centroid, Refusals) {
  const Camera cam;
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const auto I = Eigen::Isometry3d::Identity();
  Blobs blobs;
  const WorldPoint none = centroid(blobs, 0, depth, cam, I);
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.reason, "no blob");
  Blob b;
  b.bbox = cv::Rect(10, 10, 20, 20);  // no contour: the bbox is the region
  blobs.items.push_back(b);
  const WorldPoint out_of_range = centroid(blobs, 3, depth, cam, I);
  EXPECT_NE(out_of_range.reason.find("out of range"), std::string::npos) << out_of_range.reason;
  const WorldPoint no_depth = centroid(blobs, 0, depth, cam, I);
  EXPECT_FALSE(no_depth.valid);
  EXPECT_NE(no_depth.reason.find("only 0 of 400"), std::string::npos) << no_depth.reason;
  depth(cv::Rect(10, 10, 3, 3)).setTo(1.0f);  // 9 valid pixels < min_points 20
  const WorldPoint few = centroid(blobs, 0, depth, cam, I);
  EXPECT_FALSE(few.valid);
  EXPECT_EQ(few.support, 9);
  const WorldPoint enough = centroid(blobs, 0, depth, cam, I, {5});
  EXPECT_TRUE(enough.valid);
  EXPECT_NEAR(enough.p.z(), 1.0, 1e-9);
  const WorldPoint empty = centroid(cv::Mat::zeros(480, 640, CV_8UC1), depth, cam, I);
  EXPECT_EQ(empty.reason, "empty region");
  EXPECT_THROW(centroid(cv::Mat::zeros(10, 10, CV_8UC1), depth, cam, I), std::invalid_argument);
}
