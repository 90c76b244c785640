// back_project (stages/geometry/back_project.hpp): blob centres to world points vs analytic ray casting.
#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/back_project.hpp"
#include "graspflow/stages/geometry/pinhole.hpp"
#include "graspflow/stages/vision/blob_detect.hpp"

using namespace gf;
using namespace gf::geometry;

namespace {

Blob blob_at(double u, double v) {
  Blob b;
  b.center = {u, v};
  return b;
}

Blobs blobs_of(std::vector<Blob> items) {
  Blobs b;
  b.items = std::move(items);
  return b;
}

// The floor point seen through pixel (u, v), by ray-plane intersection in double precision.
Eigen::Vector3d floor_point(const Camera& cam, const Eigen::Isometry3d& T, double u, double v) {
  const Eigen::Vector3d d = T.linear() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1);
  const double t = -T.translation().z() / d.z();
  return T.translation() + t * d;
}

}  // namespace

// Tilted cameras over a floor: every back-projected centre lies on the analytic floor point of its pixel.
// Integer centres: the median of a symmetric window on a plane is the centre's depth (depth is monotone in
// the pixel offset), so the error is float rounding only (< 0.1 mm at 2 m).
TEST(BackProject, FloorPointsMatchRayCasting) {
  const Camera cam;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> h(0.4, 2.0), off(-0.6, 0.6), tilt(-0.3, 0.3);
  std::uniform_int_distribution<int> pu(5, 634), pv(5, 474);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d eye(off(rng), off(rng),
                              h(rng));  // tilted at most ~17 deg: the floor fills the view
    const auto T = synth::look_at(eye, {eye.x() + tilt(rng) * eye.z(), eye.y() + tilt(rng) * eye.z(), 0},
                                  Eigen::Vector3d::UnitX());
    const synth::Render r = synth::render(synth::Scene{}, cam, T);
    Blobs blobs;
    for (int i = 0; i < 10; ++i) blobs.items.push_back(blob_at(pu(rng), pv(rng)));
    const Points pts = back_project(blobs, r.depth, cam, T);
    ASSERT_EQ(pts.xyz.size(), blobs.items.size());
    ASSERT_EQ(pts.valid.size(), blobs.items.size());
    for (std::size_t i = 0; i < blobs.items.size(); ++i) {
      ASSERT_TRUE(pts.valid[i]) << pts.reason << " centre " << blobs.items[i].center;
      const auto& c = blobs.items[i].center;
      worst = std::max(worst, (pts.xyz[i] - floor_point(cam, T, c.x, c.y)).norm());
    }
    EXPECT_TRUE(pts.reason.empty()) << pts.reason;
  }
  EXPECT_LE(worst, 1e-4);
  std::printf("worst floor back-projection error %.3g m\n", worst);
}

// The top of a standing cylinder seen from above: the point is on the top disk (z = height), at the pixel's
// ray; the pinhole inverse X = (u - cx) z / fx, Y = (v - cy) z / fy in the camera frame.
TEST(BackProject, PinholeInverseOnAnObject) {
  const Camera cam;
  synth::Scene s;
  s.cylinders.push_back({{0.1, 0.05, 0.10}, {0, 0, 1}, 0.04, 0.20});
  const auto T = synth::look_at({0.1, 0.05, 1.0}, {0.1, 0.05, 0.0}, Eigen::Vector3d::UnitX());
  const synth::Render r = synth::render(s, cam, T);
  const Blob b = synth::blob_of(r.mask(10));
  Blobs blobs;
  blobs.items.push_back(b);
  const Points pts = back_project(blobs, r.depth, cam, T);
  ASSERT_TRUE(pts.valid[0]);
  EXPECT_NEAR(pts.xyz[0].z(), 0.20, 1e-5);
  EXPECT_NEAR(pts.xyz[0].x(), 0.1, 0.002);  // the blob centre is the projected disk centre, within 1 px
  EXPECT_NEAR(pts.xyz[0].y(), 0.05, 0.002);
  // Camera frame (no pose): the pinhole inverse itself.
  const Points cam_pts = back_project(blobs, r.depth, cam, Eigen::Isometry3d::Identity());
  const double z = r.depth.at<float>(int(std::lround(b.center.y)), int(std::lround(b.center.x)));
  EXPECT_NEAR(cam_pts.xyz[0].x(), (b.center.x - cam.cx) * z / cam.fx, 1e-6);
  EXPECT_NEAR(cam_pts.xyz[0].y(), (b.center.y - cam.cy) * z / cam.fy, 1e-6);
  EXPECT_NEAR(cam_pts.xyz[0].z(), z, 1e-6);
}

// Holes: missing depth under one blob makes its point invalid with a reason; a partly missing window and a
// single wrong pixel do not move the median.
TEST(BackProject, MissingDepthAndOutliers) {
  const Camera cam;
  const auto T = synth::look_at({0, 0, 1.0}, {0, 0, 0}, Eigen::Vector3d::UnitX());
  synth::Render r = synth::render(synth::Scene{}, cam, T);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  r.depth(cv::Rect(95, 95, 11, 11)).setTo(nan);  // all of blob 0's window
  r.depth(cv::Rect(300, 200, 3, 5)).setTo(nan);  // part of blob 1's window (5x5 around (301, 201))
  r.depth.at<float>(400, 500) = 0.3f;            // one wrong pixel in blob 2's window
  r.depth(cv::Rect(600, 10, 5, 5)).setTo(0.0f);  // zeros count as missing too
  Blobs blobs;
  blobs.items = {blob_at(100, 100), blob_at(301, 201), blob_at(500, 400), blob_at(602, 12)};
  const Points pts = back_project(blobs, r.depth, cam, T);
  EXPECT_FALSE(pts.valid[0]);
  EXPECT_TRUE(pts.valid[1]);
  EXPECT_TRUE(pts.valid[2]);
  EXPECT_FALSE(pts.valid[3]);
  EXPECT_NE(pts.reason.find("2 of 4"), std::string::npos) << pts.reason;
  EXPECT_LE((pts.xyz[1] - floor_point(cam, T, 301, 201)).norm(), 1e-5);
  EXPECT_LE((pts.xyz[2] - floor_point(cam, T, 500, 400)).norm(), 1e-5);
  // window_px 0 reads the centre pixel only: the wrong pixel is then taken as it is.
  const Points raw = back_project(blobs_of({blob_at(500, 400)}), r.depth, cam, T, {0});
  EXPECT_NEAR(raw.xyz[0].z(), 1.0 - 0.3, 1e-6);
}

// The point of a blob lies on the blob's own pixels, whatever its shape. Worlds 99 and 181 of mission seed
// 24101 (perfect odometry, first flown in session 24): a can on the floor seen past a shelf's corner made
// two parts, merged into one blob whose centre lay between them, on the shelf; the depth read there put a
// detection on the shelf top, 0.25 m from the can standing on it and 0.46 m from the can seen, and a track
// was opened and approached for it (1 revisit each). Drawn here, 600 blobs found by blob_detect (its
// merge distance, 15 px) in three kinds whose centre can fall off the object: a bar cut in two by a nearer
// occluder 4-12 px wide, an arc of a ring (200-300 deg), and an L of two thin arms. The object, the
// occluder and the background each have their own depth: the point must have the object's depth, at an
// object pixel.
TEST(BackProject, ThePointOfABlobIsOnItsOwnPixels) {
  const Camera cam;
  std::mt19937 rng(24101);
  std::uniform_real_distribution<double> U(0, 1);
  int blobs_seen = 0, centre_off = 0, merged = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int kind = trial % 3;
    cv::Mat obj = cv::Mat::zeros(480, 640, CV_8UC1), occ = cv::Mat::zeros(480, 640, CV_8UC1);
    const cv::Point2f c(float(160 + 320 * U(rng)), float(130 + 220 * U(rng)));
    const float angle = float(360 * U(rng));
    const double a = angle * CV_PI / 180;
    if (kind == 0) {  // a bar, and an occluder across its middle
      const float len = float(60 + 140 * U(rng)), wid = float(12 + 28 * U(rng));
      std::vector<cv::Point2f> q(4);
      cv::RotatedRect(c, {len, wid}, angle).points(q.data());
      cv::fillConvexPoly(obj, std::vector<cv::Point>(q.begin(), q.end()), 255);
      std::vector<cv::Point2f> o(4);
      cv::RotatedRect(c, {float(4 + 8 * U(rng)), 3 * wid}, angle).points(o.data());
      cv::fillConvexPoly(occ, std::vector<cv::Point>(o.begin(), o.end()), 255);
    } else if (kind == 1) {  // an arc of a ring
      const int r = int(30 + 50 * U(rng)), t = int(8 + 12 * U(rng)), span = int(200 + 100 * U(rng));
      cv::ellipse(obj, c, {r, r}, angle, 0, span, 255, t);
    } else {  // an L
      const int l1 = int(50 + 100 * U(rng)), l2 = int(50 + 100 * U(rng)), t = int(8 + 10 * U(rng));
      const cv::Point p0(c), p1(int(c.x + l1 * std::cos(a)), int(c.y + l1 * std::sin(a))),
          p2(int(c.x - l2 * std::sin(a)), int(c.y + l2 * std::cos(a)));
      cv::line(obj, p0, p1, 255, t);
      cv::line(obj, p0, p2, 255, t);
    }
    const float z_obj = float(0.8 + 0.8 * U(rng)), z_occ = z_obj - 0.2f, z_bg = z_obj + 0.5f;
    cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(z_bg));
    depth.setTo(z_obj, obj);
    depth.setTo(z_occ, occ);
    obj.setTo(0, occ);
    const Blobs blobs = gf::vision::blob_detect(obj);
    const Points pts = back_project(blobs, depth, cam, Eigen::Isometry3d::Identity());
    ASSERT_EQ(pts.xyz.size(), blobs.items.size());
    for (std::size_t i = 0; i < blobs.items.size(); ++i) {
      const Blob& b = blobs.items[i];
      ++blobs_seen;
      merged += b.parts > 1;
      centre_off += std::abs(median_depth(depth, b.center.x, b.center.y, 2) - z_obj) > 1e-4;
      ASSERT_TRUE(pts.valid[i]) << "trial " << trial << ": " << pts.reason;
      const Eigen::Vector3d& p = pts.xyz[i];
      EXPECT_NEAR(p.z(), z_obj, 1e-5) << "trial " << trial << " kind " << kind << " blob " << i;
      const int u = int(std::lround(cam.fx * p.x() / p.z() + cam.cx)),
                v = int(std::lround(cam.fy * p.y() / p.z() + cam.cy));
      ASSERT_TRUE(u >= 0 && u < 640 && v >= 0 && v < 480) << "trial " << trial;
      EXPECT_NE(obj.at<uchar>(v, u), 0) << "trial " << trial << " blob " << i << " at " << u << ", " << v;
    }
  }
  std::printf("%d blobs (%d merged from parts): the depth at the centre was off the object for %d\n",
              blobs_seen, merged, centre_off);
  EXPECT_GE(blobs_seen, 600);
  EXPECT_GE(merged, 150);                 // the occluded bars, rejoined
  EXPECT_GE(centre_off, blobs_seen / 3);  // the case is exercised: read at its centre, a third would miss
}

// A blob is read where it is, not where it has depth: a red face seen at a grazing angle keeps almost no
// depth, and its few pixels with depth (an edge) do not locate it. The reddish table of
// MissionMemory.ACanOnAReddishTableIsFound (table 2) showed its side face so: located by its top edge, it
// became a candidate and was approached.
TEST(BackProject, ABlobWithoutDepthWhereItIsReadHasNoPoint) {
  const Camera cam;
  cv::Mat mask = cv::Mat::zeros(480, 640, CV_8UC1);
  mask(cv::Rect(300, 150, 40, 120)).setTo(255);
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  depth(cv::Rect(0, 0, 640, 150)).setTo(1.5f);  // the floor beyond, and the face's top rows
  depth(cv::Rect(300, 150, 40, 4)).setTo(1.1f);
  const Blobs blobs = gf::vision::blob_detect(mask);
  ASSERT_EQ(blobs.items.size(), 1u);
  const Points pts = back_project(blobs, depth, cam, Eigen::Isometry3d::Identity());
  EXPECT_FALSE(pts.valid[0]);
  EXPECT_NE(pts.reason.find("1 of 1 blob(s) without valid depth on their pixels"), std::string::npos)
      << pts.reason;
  depth(cv::Rect(300, 150, 40, 120)).setTo(1.1f);  // the same face with its depth
  EXPECT_NEAR(back_project(blobs, depth, cam, Eigen::Isometry3d::Identity()).xyz[0].z(), 1.1, 1e-6);
}

TEST(BackProject, EmptyAndBadInput) {
  const Camera cam;
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(1.0));
  Blobs none;
  none.reason = "empty mask";
  const Points pts = back_project(none, depth, cam, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(pts.xyz.empty());
  EXPECT_EQ(pts.reason, "empty mask");
  cv::Mat wrong(480, 640, CV_16UC1, cv::Scalar(5000));
  EXPECT_THROW(back_project(blobs_of({blob_at(1, 1)}), wrong, cam, Eigen::Isometry3d::Identity()),
               std::invalid_argument);
  // A centre outside the image has no depth: invalid, not a crash.
  const Points out = back_project(blobs_of({blob_at(-50, 900)}), depth, cam, Eigen::Isometry3d::Identity());
  EXPECT_FALSE(out.valid[0]);
}

// round_px is std::lround inline: the same integer everywhere a pixel coordinate can be (halves away from
// zero, either sign, the doubles next to the halves), and INT_MIN where lround's result is no pixel.
TEST(BackProject, RoundPxIsLround) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-5000, 5000);
  std::vector<double> xs = {0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 639.5, 479.49999999999994};
  for (double h = -20.5; h <= 20.5; h += 1.0)
    xs.insert(xs.end(), {h, std::nextafter(h, 1e9), std::nextafter(h, -1e9)});
  for (int i = 0; i < 100000; ++i) xs.push_back(U(rng));
  for (double x : xs) ASSERT_EQ(gf::geometry::round_px(x), int(std::lround(x))) << std::setprecision(17) << x;
  for (double x : {std::nan(""), 3e9, -3e9, std::numeric_limits<double>::infinity()})
    EXPECT_EQ(gf::geometry::round_px(x), std::numeric_limits<int>::min()) << x;
}
