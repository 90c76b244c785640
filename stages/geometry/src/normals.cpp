#include "graspflow/stages/geometry/normals.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

namespace {

// Camera-frame points of an organized cloud (CV_32FC3), read as they are.
struct CloudGrid {
  const cv::Mat& xyz;
  int cols() const { return xyz.cols; }
  int rows() const { return xyz.rows; }
  float fx() const { return 0; }  // unknown
  bool get(int u, int v, Eigen::Vector3f& p) const {
    const cv::Vec3f& q = xyz.at<cv::Vec3f>(v, u);
    p = {q[0], q[1], q[2]};
    return std::isfinite(q[2]);
  }
};

// Camera-frame points back-projected from a depth image on the fly (no organized cloud is allocated: on a
// 640x480 frame that is 3.7 MB of fresh memory per call).
struct DepthGrid {
  const cv::Mat& depth;
  float ifx, ify, cx, cy;
  DepthGrid(const cv::Mat& d, const Camera& cam)
      : depth(d), ifx(float(1 / cam.fx)), ify(float(1 / cam.fy)), cx(float(cam.cx)), cy(float(cam.cy)) {}
  int cols() const { return depth.cols; }
  int rows() const { return depth.rows; }
  float fx() const { return 1 / ifx; }
  bool get(int u, int v, Eigen::Vector3f& p) const {
    const float z = depth.at<float>(v, u);
    if (!(std::isfinite(z) && z > 0)) return false;
    p = {(float(u) - cx) * ifx * z, (float(v) - cy) * ify * z, z};
    return true;
  }
};

// Difference along one image direction around c: central when both neighbours are usable (valid and on the
// same surface), one-sided when one is, false when none is.
template <class Grid>
bool difference(const Grid& g, const Eigen::Vector3f& c, int u0, int v0, int u1, int v1, float max_jump,
                Eigen::Vector3f& d) {
  Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Zero();
  const bool l = u0 >= 0 && v0 >= 0 && g.get(u0, v0, lo) && std::abs(lo.z() - c.z()) <= max_jump;
  const bool h = u1 < g.cols() && v1 < g.rows() && g.get(u1, v1, hi) && std::abs(hi.z() - c.z()) <= max_jump;
  if (l && h)
    d = hi - lo;
  else if (h)
    d = hi - c;
  else if (l)
    d = c - lo;
  else
    return false;
  return true;
}

template <class Grid>
bool normal_at(const Grid& g, int u, int v, const Eigen::Vector3f& c, const NormalConfig& cfg,
               Eigen::Vector3f& n) {
  const int s = cfg.normal_step_m > 0 && g.fx() > 0
                    ? std::clamp(round_px(cfg.normal_step_m * g.fx() / c.z()), 1, 32)
                    : cfg.normal_step_px;
  const float jump = float(cfg.max_depth_jump_m);
  Eigen::Vector3f du, dv;
  if (!difference(g, c, u - s, v, u + s, v, jump, du) || !difference(g, c, u, v - s, u, v + s, jump, dv))
    return false;
  n = du.cross(dv);
  const float len = n.norm();
  if (!(len > 0)) return false;
  n /= len;
  if (n.dot(c) > 0) n = -n;  // towards the camera
  return true;
}

// `mask` covers the whole image (`whole`: its size must be the image's), or the image rectangle at
// `offset` with its own size (a blob's box, which may start at the image's corner); empty = every pixel.
template <class Grid>
Points cloud_of(const Grid& g, const cv::Mat& mask, bool whole, cv::Point offset,
                const Eigen::Isometry3d& T_world_camera, const CloudConfig& cfg) {
  if (!mask.empty()) {
    require_type(mask, CV_8UC1, "mask");
    if (whole && (mask.cols != g.cols() || mask.rows != g.rows()))
      throw std::invalid_argument("mask and depth image differ in size");
  }
  if (cfg.stride_px < 1 || cfg.normals.normal_step_px < 1)
    throw std::invalid_argument("stride_px and normal_step_px must be >= 1");
  Points out;
  const cv::Rect roi = mask.empty() ? cv::Rect(0, 0, g.cols(), g.rows())
                                    : (cv::boundingRect(mask) + offset) & cv::Rect(0, 0, g.cols(), g.rows());
  if (roi.area() == 0) {
    out.reason = "empty mask";
    return out;
  }
  const int s = cfg.stride_px;
  const int u0 = (roi.x + s - 1) / s * s, v0 = (roi.y + s - 1) / s * s;  // the global pixel grid
  const int u_end = roi.x + roi.width, v_end = roi.y + roi.height;
  // Count first so the output is allocated once, at its size (fresh pages are expensive).
  std::size_t selected = 0;
  for (int v = v0; v < v_end; v += s) {
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(v - offset.y) - offset.x;
    for (int u = u0; u < u_end; u += s) selected += !m || m[u];
  }
  out.xyz.reserve(selected);
  if (cfg.with_normals) out.normals.reserve(selected);
  const Eigen::Matrix3f R = T_world_camera.rotation().cast<float>();
  const Eigen::Vector3d t = T_world_camera.translation();
  const float zmin = float(cfg.z_min_m), zmax = float(std::min(cfg.z_max_m, 1e30));
  for (int v = v0; v < v_end; v += s) {
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(v - offset.y) - offset.x;
    for (int u = u0; u < u_end; u += s) {
      if (m && !m[u]) continue;
      Eigen::Vector3f p, n;
      if (!g.get(u, v, p) || p.z() < zmin || p.z() > zmax) continue;
      if (cfg.with_normals) {
        if (!normal_at(g, u, v, p, cfg.normals, n)) continue;
        out.normals.push_back((R * n).cast<double>());
      }
      out.xyz.push_back((R * p).cast<double>() + t);
    }
  }
  if (out.xyz.empty())
    out.reason = selected == 0 ? "empty mask"
                               : "no valid depth" + std::string(cfg.with_normals ? " with a normal" : "") +
                                     " in the selected pixels (" + std::to_string(selected) + ")";
  return out;
}

}  // namespace

bool organized_normal(const cv::Mat& xyz, int u, int v, const NormalConfig& cfg, Eigen::Vector3f& normal) {
  require_type(xyz, CV_32FC3, "organized cloud");
  const CloudGrid g{xyz};
  Eigen::Vector3f c;
  if (u < 0 || v < 0 || u >= xyz.cols || v >= xyz.rows || !g.get(u, v, c)) return false;
  return normal_at(g, u, v, c, cfg, normal);
}

bool depth_normal(const cv::Mat& depth, const Camera& cam, int u, int v, const NormalConfig& cfg,
                  Eigen::Vector3f& normal) {
  require_type(depth, CV_32FC1, "depth image");
  const DepthGrid g(depth, cam);
  Eigen::Vector3f c;
  if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows || !g.get(u, v, c)) return false;
  return normal_at(g, u, v, c, cfg, normal);
}

Points masked_cloud(const cv::Mat& xyz, const cv::Mat& mask, const Eigen::Isometry3d& T_world_camera,
                    const CloudConfig& cfg) {
  require_type(xyz, CV_32FC3, "organized cloud");
  return cloud_of(CloudGrid{xyz}, mask, true, cv::Point(), T_world_camera, cfg);
}

Points masked_cloud(const cv::Mat& depth, const Camera& cam, const cv::Mat& mask,
                    const Eigen::Isometry3d& T_world_camera, const CloudConfig& cfg) {
  require_type(depth, CV_32FC1, "depth image");
  return cloud_of(DepthGrid(depth, cam), mask, true, cv::Point(), T_world_camera, cfg);
}

Points masked_cloud(const cv::Mat& depth, const Camera& cam, const Blob& blob,
                    const Eigen::Isometry3d& T_world_camera, const CloudConfig& cfg) {
  require_type(depth, CV_32FC1, "depth image");
  cv::Rect roi;
  const cv::Mat m = blob_mask_roi(blob, depth.size(), roi);
  if (m.empty()) {
    Points out;
    out.reason = "the blob lies outside the image";
    return out;
  }
  return cloud_of(DepthGrid(depth, cam), m, false, roi.tl(), T_world_camera, cfg);
}

}  // namespace gf::geometry
