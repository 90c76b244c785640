#include "graspflow/stages/geometry/pinhole.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace gf::geometry {

void require_type(const cv::Mat& m, int type, const char* what) {
  if (m.empty()) throw std::invalid_argument(std::string(what) + " is empty");
  if (m.type() != type)
    throw std::invalid_argument(std::string(what) + " has OpenCV type " + cv::typeToString(m.type()) +
                                ", expected " + cv::typeToString(type));
}

void mask_pixels(const cv::Mat& mask, std::vector<cv::Point>& out) {
  require_type(mask, CV_8UC1, "mask");
  out.clear();
  for (int v = 0; v < mask.rows; ++v) {
    const uchar* row = mask.ptr<uchar>(v);
    int u = 0;
    for (; u + 8 <= mask.cols; u += 8) {
      uint64_t word;
      std::memcpy(&word, row + u, 8);
      if (!word) continue;
      for (int k = 0; k < 8; ++k)
        if (row[u + k]) out.emplace_back(u + k, v);
    }
    for (; u < mask.cols; ++u)
      if (row[u]) out.emplace_back(u, v);
  }
}

void require_mask_and_depth(const cv::Mat& mask, const cv::Mat& depth, const std::string& stage) {
  require_type(mask, CV_8UC1, (stage + ": mask").c_str());
  require_type(depth, CV_32FC1, (stage + ": depth").c_str());
  if (mask.size() != depth.size())
    throw std::invalid_argument(stage + ": the mask (" + std::to_string(mask.cols) + "x" +
                                std::to_string(mask.rows) + ") and the depth (" + std::to_string(depth.cols) +
                                "x" + std::to_string(depth.rows) + ") differ in size");
}

cv::Mat organized_cloud(const cv::Mat& depth, const Camera& cam) {
  require_type(depth, CV_32FC1, "depth image");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat xyz(depth.size(), CV_32FC3);
  const float ifx = float(1.0 / cam.fx), ify = float(1.0 / cam.fy), cx = float(cam.cx), cy = float(cam.cy);
  for (int v = 0; v < depth.rows; ++v) {
    const float* d = depth.ptr<float>(v);
    cv::Vec3f* p = xyz.ptr<cv::Vec3f>(v);
    const float yf = (float(v) - cy) * ify;
    for (int u = 0; u < depth.cols; ++u) {
      const float z = d[u];
      if (std::isfinite(z) && z > 0)
        p[u] = cv::Vec3f((float(u) - cx) * ifx * z, yf * z, z);
      else
        p[u] = cv::Vec3f(nan, nan, nan);
    }
  }
  return xyz;
}

cv::Mat blob_mask(const Blob& blob, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  if (!blob.contour.empty()) {
    std::vector<std::vector<cv::Point>> cs{blob.contour};
    cv::drawContours(m, cs, 0, cv::Scalar(255), cv::FILLED);
  } else {
    cv::Rect r = blob.bbox & cv::Rect(0, 0, size.width, size.height);
    if (r.area() > 0) m(r).setTo(255);
  }
  return m;
}

cv::Mat blob_mask_roi(const Blob& blob, cv::Size size, cv::Rect& roi) {
  const cv::Rect box = blob.contour.empty() ? blob.bbox : cv::boundingRect(blob.contour);
  roi = box & cv::Rect(0, 0, size.width, size.height);
  if (roi.area() == 0) return cv::Mat();
  Blob local;
  local.contour = blob.contour;
  for (auto& p : local.contour) p -= roi.tl();
  local.bbox = blob.bbox - roi.tl();
  return blob_mask(local, roi.size());
}

ImageBox solid_image_box(const Eigen::Vector3d& c, const Eigen::Vector3d& a, double half_len, double r,
                         const Eigen::Isometry3d& T_camera_world, const Camera& cam) {
  const Eigen::Vector3d u1 = a.unitOrthogonal(), u2 = a.cross(u1);
  ImageBox b;
  for (int s1 : {-1, 1})
    for (int s2 : {-1, 1})
      for (int s3 : {-1, 1}) {
        const auto q =
            camera_to_pixel(T_camera_world * (c + s1 * half_len * a + s2 * r * u1 + s3 * r * u2), cam);
        if (!q) continue;
        b.u_min = std::min(b.u_min, q->x), b.u_max = std::max(b.u_max, q->x);
        b.v_min = std::min(b.v_min, q->y), b.v_max = std::max(b.v_max, q->y);
      }
  return b;
}

double median_depth(const cv::Mat& depth, double u, double v, int window_px) {
  require_type(depth, CV_32FC1, "depth image");
  const int cu = int(std::lround(u)), cv_ = int(std::lround(v));
  std::vector<float> vals;
  vals.reserve(std::size_t((2 * window_px + 1) * (2 * window_px + 1)));
  for (int y = std::max(0, cv_ - window_px); y <= std::min(depth.rows - 1, cv_ + window_px); ++y)
    for (int x = std::max(0, cu - window_px); x <= std::min(depth.cols - 1, cu + window_px); ++x) {
      const float z = depth.at<float>(y, x);
      if (std::isfinite(z) && z > 0) vals.push_back(z);
    }
  return median_of(vals);
}

}  // namespace gf::geometry
