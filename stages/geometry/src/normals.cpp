#include "graspflow/stages/geometry/normals.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

namespace {

inline bool usable(const cv::Vec3f& p) {
  return std::isfinite(p[2]);
}

// Difference along one image direction around `c`: central when both neighbours are usable, one-sided
// when one is, false when none is.
inline bool difference(const cv::Vec3f& c, const cv::Vec3f* lo, const cv::Vec3f* hi, float max_jump,
                       cv::Vec3f& d) {
  const bool l = lo && usable(*lo) && std::abs((*lo)[2] - c[2]) <= max_jump;
  const bool h = hi && usable(*hi) && std::abs((*hi)[2] - c[2]) <= max_jump;
  if (l && h)
    d = *hi - *lo;
  else if (h)
    d = *hi - c;
  else if (l)
    d = c - *lo;
  else
    return false;
  return true;
}

}  // namespace

bool organized_normal(const cv::Mat& xyz, int u, int v, const NormalConfig& cfg, Eigen::Vector3f& normal) {
  const int s = cfg.normal_step_px;
  const cv::Vec3f& c = xyz.at<cv::Vec3f>(v, u);
  if (!usable(c)) return false;
  const float jump = float(cfg.max_depth_jump_m);
  const cv::Vec3f* left = u - s >= 0 ? &xyz.at<cv::Vec3f>(v, u - s) : nullptr;
  const cv::Vec3f* right = u + s < xyz.cols ? &xyz.at<cv::Vec3f>(v, u + s) : nullptr;
  const cv::Vec3f* up = v - s >= 0 ? &xyz.at<cv::Vec3f>(v - s, u) : nullptr;
  const cv::Vec3f* down = v + s < xyz.rows ? &xyz.at<cv::Vec3f>(v + s, u) : nullptr;
  cv::Vec3f du, dv;
  if (!difference(c, left, right, jump, du) || !difference(c, up, down, jump, dv)) return false;
  Eigen::Vector3f n = Eigen::Vector3f(du[0], du[1], du[2]).cross(Eigen::Vector3f(dv[0], dv[1], dv[2]));
  const float len = n.norm();
  if (!(len > 0)) return false;
  n /= len;
  if (n.dot(Eigen::Vector3f(c[0], c[1], c[2])) > 0) n = -n;  // towards the camera
  normal = n;
  return true;
}

Points masked_cloud(const cv::Mat& xyz, const cv::Mat& mask, const Eigen::Isometry3d& T_world_camera,
                    const CloudConfig& cfg) {
  require_type(xyz, CV_32FC3, "organized cloud");
  if (!mask.empty()) {
    require_type(mask, CV_8UC1, "mask");
    if (mask.size() != xyz.size()) throw std::invalid_argument("mask and depth image differ in size");
  }
  if (cfg.stride_px < 1 || cfg.normals.normal_step_px < 1)
    throw std::invalid_argument("stride_px and normal_step_px must be >= 1");
  Points out;
  const cv::Rect roi = mask.empty() ? cv::Rect(0, 0, xyz.cols, xyz.rows) : cv::boundingRect(mask);
  if (roi.area() == 0) {
    out.reason = "empty mask";
    return out;
  }
  const int s = cfg.stride_px;
  const int u0 = (roi.x + s - 1) / s * s, v0 = (roi.y + s - 1) / s * s;  // keep the global pixel grid
  const std::size_t guess = std::size_t(roi.area() / (s * s) + 1);
  out.xyz.reserve(guess);
  if (cfg.with_normals) out.normals.reserve(guess);
  const Eigen::Matrix3f R = T_world_camera.rotation().cast<float>();
  const Eigen::Vector3d t = T_world_camera.translation();
  const float zmin = float(cfg.z_min_m), zmax = float(std::min(cfg.z_max_m, 1e30));
  int selected = 0;
  for (int v = v0; v < roi.y + roi.height; v += s) {
    const cv::Vec3f* row = xyz.ptr<cv::Vec3f>(v);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(v);
    for (int u = u0; u < roi.x + roi.width; u += s) {
      if (m && !m[u]) continue;
      ++selected;
      const cv::Vec3f& p = row[u];
      if (!usable(p) || p[2] < zmin || p[2] > zmax) continue;
      Eigen::Vector3f n;
      if (cfg.with_normals) {
        if (!organized_normal(xyz, u, v, cfg.normals, n)) continue;
        out.normals.push_back((R * n).cast<double>());
      }
      out.xyz.push_back((R * Eigen::Vector3f(p[0], p[1], p[2])).cast<double>() + t);
    }
  }
  if (out.xyz.empty())
    out.reason = selected == 0 ? "empty mask"
                               : "no valid depth" + std::string(cfg.with_normals ? " with a normal" : "") +
                                     " in the selected pixels (" + std::to_string(selected) + ")";
  return out;
}

Points masked_cloud(const cv::Mat& depth, const Camera& cam, const cv::Mat& mask,
                    const Eigen::Isometry3d& T_world_camera, const CloudConfig& cfg) {
  require_type(depth, CV_32FC1, "depth image");
  if (mask.empty()) return masked_cloud(organized_cloud(depth, cam), mask, T_world_camera, cfg);
  require_type(mask, CV_8UC1, "mask");
  if (mask.size() != depth.size()) throw std::invalid_argument("mask and depth image differ in size");
  const cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0) {
    Points out;
    out.reason = "empty mask";
    return out;
  }
  // Grow the box by the normal step (neighbours) and align it to the stride grid, so that the subsampled
  // pixels are the same as on the full image.
  const int g = cfg.normals.normal_step_px, s = std::max(cfg.stride_px, 1);
  int x0 = std::max(0, box.x - g), y0 = std::max(0, box.y - g);
  x0 -= x0 % s;
  y0 -= y0 % s;
  const cv::Rect roi = cv::Rect(x0, y0, box.x + box.width + g - x0, box.y + box.height + g - y0) &
                       cv::Rect(0, 0, depth.cols, depth.rows);
  Camera sub = cam;
  sub.cx -= roi.x;
  sub.cy -= roi.y;
  return masked_cloud(organized_cloud(depth(roi), sub), mask(roi), T_world_camera, cfg);
}

}  // namespace gf::geometry
