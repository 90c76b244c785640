#include "graspflow/stages/geometry/back_project.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

Points back_project(const Blobs& blobs, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const BackProjectConfig& cfg) {
  require_type(depth, CV_32FC1, "depth image");
  Points out;
  out.reason = blobs.reason;
  if (blobs.items.empty() && out.reason.empty()) out.reason = "no blob";
  int missing = 0;
  for (const Blob& b : blobs.items) {
    const double z = median_depth(depth, b.center.x, b.center.y, cfg.window_px);
    const bool ok = std::isfinite(z);
    out.valid.push_back(ok);
    out.xyz.push_back(ok ? Eigen::Vector3d(T_world_camera * pixel_to_camera(b.center.x, b.center.y, z, cam))
                         : Eigen::Vector3d::Zero());
    missing += !ok;
  }
  if (missing > 0)
    out.reason = std::to_string(missing) + " of " + std::to_string(blobs.items.size()) +
                 " blob(s) without valid depth within " + std::to_string(cfg.window_px) + " px of the centre";
  return out;
}

WorldPoint centroid(const cv::Mat& mask, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const CentroidConfig& cfg) {
  require_type(depth, CV_32FC1, "depth image");
  require_type(mask, CV_8UC1, "mask");
  if (mask.size() != depth.size()) throw std::invalid_argument("mask and depth image differ in size");
  WorldPoint out;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0, selected = 0;
  const cv::Rect roi = cv::boundingRect(mask);  // only the region's box is scanned
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const uchar* m = mask.ptr<uchar>(v);
    const float* d = depth.ptr<float>(v);
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (!m[u]) continue;
      ++selected;
      const float z = d[u];
      if (!(std::isfinite(z) && z > 0)) continue;
      sum += pixel_to_camera(u, v, z, cam);
      ++n;
    }
  }
  out.support = n;
  if (n < cfg.min_points) {
    out.reason = selected == 0 ? "empty region"
                               : "only " + std::to_string(n) + " of " + std::to_string(selected) +
                                     " region pixels have valid depth (min_points " +
                                     std::to_string(cfg.min_points) + ")";
    return out;
  }
  out.p = T_world_camera * (sum / n);
  out.valid = true;
  return out;
}

WorldPoint centroid(const Blobs& blobs, int index, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const CentroidConfig& cfg) {
  if (index < 0 || index >= int(blobs.items.size())) {
    WorldPoint out;
    out.reason = blobs.items.empty() ? (blobs.reason.empty() ? "no blob" : blobs.reason)
                                     : "blob_index " + std::to_string(index) + " out of range (" +
                                           std::to_string(blobs.items.size()) + " blobs)";
    return out;
  }
  require_type(depth, CV_32FC1, "depth image");
  cv::Rect roi;
  const cv::Mat m = blob_mask_roi(blobs.items[std::size_t(index)], depth.size(), roi);
  if (m.empty()) {
    WorldPoint out;
    out.reason = "the blob lies outside the image";
    return out;
  }
  // The blob's box of the depth image (no image-sized mask); the principal point moves with it.
  Camera sub = cam;
  sub.cx -= roi.x;
  sub.cy -= roi.y;
  return centroid(m, depth(roi), sub, T_world_camera, cfg);
}

}  // namespace gf::geometry
