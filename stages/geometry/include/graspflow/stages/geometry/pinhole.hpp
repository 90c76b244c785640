// Pinhole geometry shared by the geometry stages: pixel + depth to a camera-frame point (the inverse of
// u = fx X/Z + cx, v = fy Y/Z + cy; eq. 3.1-3.2 of the reference) and back, the organized cloud of a depth
// image, the pixel mask of a blob, and a robust depth read around a pixel.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

// Camera-frame point of pixel (u, v) at depth z (metres along the optical axis).
inline Eigen::Vector3d pixel_to_camera(double u, double v, double z, const Camera& cam) {
  return {(u - cam.cx) * z / cam.fx, (v - cam.cy) * z / cam.fy, z};
}

// std::lround(x) as an int (halves away from zero), inline: the libm call cost more than the rest of a
// projection to a pixel. NaN and values outside +-2e9 give INT_MIN, a pixel off every image.
inline int round_px(double x) {
  if (!(std::abs(x) < 2e9)) return std::numeric_limits<int>::min();
  const long long t = static_cast<long long>(x);  // towards zero
  const double f = x - static_cast<double>(t);    // exact: |x| < 2^52
  return static_cast<int>(t + (f >= 0.5) - (f <= -0.5));
}

// Pixel (u, v) of camera-frame point c, or nothing when it lies at or behind the image plane.
inline std::optional<cv::Point2d> camera_to_pixel(const Eigen::Vector3d& c, const Camera& cam) {
  if (c.z() <= 1e-6) return std::nullopt;
  return cv::Point2d(cam.fx * c.x() / c.z() + cam.cx, cam.fy * c.y() / c.z() + cam.cy);
}

// The pixel box of the solid of radius r around the axis segment c +- half_len a (world frame), from the 8
// corners of its bounding box across the axis that lie in front of the camera (T_camera_world maps world
// points into the camera frame). u_min > u_max when none does.
struct ImageBox {
  double u_min = 1e9, v_min = 1e9, u_max = -1e9, v_max = -1e9;
};
ImageBox solid_image_box(const Eigen::Vector3d& c, const Eigen::Vector3d& a, double half_len, double r,
                         const Eigen::Isometry3d& T_camera_world, const Camera& cam);

// Organized camera-frame cloud of a depth image: CV_32FC3 (X, Y, Z) per pixel, NaN where depth is missing
// (NaN, 0, negative or infinite). Throws std::invalid_argument when `depth` is not CV_32FC1.
cv::Mat organized_cloud(const cv::Mat& depth, const Camera& cam);

// CV_8UC1 mask of `size` with 255 inside the blob's outer contour (filled), or inside its bbox when the
// contour is empty.
cv::Mat blob_mask(const Blob& blob, cv::Size size);

// The same mask restricted to the blob's box clipped to the image: `roi` receives the box (image
// coordinates) and the returned mask has its size. Empty roi when the blob lies outside the image.
cv::Mat blob_mask_roi(const Blob& blob, cv::Size size, cv::Rect& roi);

// The median of `v`, reordering it; of an even count, the mean of the two middle values. NaN when empty.
template <class T>
double median_of(std::vector<T>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return double(*mid);
  return 0.5 * (double(*std::max_element(v.begin(), mid)) + double(*mid));
}

// Median of the valid depths in the (2 window_px + 1)^2 window around pixel (u, v), clipped to the image.
// Returns NaN when no depth in the window is valid.
double median_depth(const cv::Mat& depth, double u, double v, int window_px);

// Throws std::invalid_argument naming `what` unless `m` is a non-empty matrix of `type`.
void require_type(const cv::Mat& m, int type, const char* what);

// The pixels of a CV_8UC1 mask that are not 0, row by row (what cv::findNonZero returns). It skips 8 zero
// bytes at a time: a mask is mostly empty, and OpenCV 4.6's findNonZero tests every byte (about 0.2 ms on
// a 640x480 mask, twice per frame in find_cylinders.json).
void mask_pixels(const cv::Mat& mask, std::vector<cv::Point>& out);

// The colour mask and the depth image a stage reads together: CV_8UC1 and CV_32FC1 of one size, else
// std::invalid_argument naming `stage` and both sizes.
void require_mask_and_depth(const cv::Mat& mask, const cv::Mat& depth, const std::string& stage);

}  // namespace gf::geometry
