#include "graspflow/stages/geometry/back_project.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

namespace {

// Median of the valid depths at the pixels of `region` (a mask of the image box `roi`) in the
// (2 w + 1)^2 window around (cu, cv); NaN when there is none.
double median_in_region(const cv::Mat& depth, const cv::Mat& region, const cv::Rect& roi, int cu, int cv_,
                        int w, std::vector<float>& vals) {
  vals.clear();
  for (int y = std::max(roi.y, cv_ - w); y <= std::min(roi.y + roi.height - 1, cv_ + w); ++y) {
    const uchar* m = region.ptr<uchar>(y - roi.y);
    const float* d = depth.ptr<float>(y);
    for (int x = std::max(roi.x, cu - w); x <= std::min(roi.x + roi.width - 1, cu + w); ++x)
      if (m[x - roi.x] && std::isfinite(d[x]) && d[x] > 0) vals.push_back(d[x]);
  }
  return median_of(vals);
}

// The pixel that stands for a blob and its depth. A blob without an outline: its centre, the median of the
// window around it. Else only the blob's inner pixels count (the filled outline eroded by one pixel: not
// its edge, not the one-pixel bridges that join a merged blob's parts). When the centre is not an inner
// pixel (the centre of a merged or a bent blob lies off its pixels, on whatever is behind), the inner pixel
// nearest the centre stands for the blob. A blob without depth there has none: a blob whose depth is mostly
// missing (a face seen at a grazing angle) is not located by its few pixels that have some.
struct Located {
  double u = 0, v = 0, z = std::numeric_limits<double>::quiet_NaN();
};
Located locate(const Blob& b, const cv::Mat& depth, int w, std::vector<float>& vals) {
  Located at{b.center.x, b.center.y};
  if (b.contour.empty()) {
    at.z = median_depth(depth, b.center.x, b.center.y, w);
    return at;
  }
  cv::Rect roi;
  const cv::Mat region = blob_mask_roi(b, depth.size(), roi);
  if (region.empty()) return at;
  // The 3x3 erosion by hand (outside the box counts as off the blob): cv::erode hands a blob's small box
  // to OpenCV's thread pool, whose workers then outlive the graph (and LeakSanitizer's tracer fails on
  // them at exit).
  cv::Mat inner = cv::Mat::zeros(region.size(), CV_8UC1);
  int inner_px = 0;
  for (int y = 1; y + 1 < region.rows; ++y) {
    const uchar *up = region.ptr<uchar>(y - 1), *mid = region.ptr<uchar>(y), *down = region.ptr<uchar>(y + 1);
    uchar* out = inner.ptr<uchar>(y);
    for (int x = 1; x + 1 < region.cols; ++x)
      if (up[x - 1] && up[x] && up[x + 1] && mid[x - 1] && mid[x] && mid[x + 1] && down[x - 1] && down[x] &&
          down[x + 1])
        out[x] = 255, ++inner_px;
  }
  if (inner_px == 0) inner = region;  // a blob one or two pixels thin: all of it
  int cu = int(std::lround(b.center.x)), cv_ = int(std::lround(b.center.y));
  if (!(roi.contains({cu, cv_}) && inner.at<uchar>(cv_ - roi.y, cu - roi.x))) {
    long long best = std::numeric_limits<long long>::max();
    int bu = cu, bv = cv_;
    for (int y = 0; y < inner.rows; ++y) {
      const uchar* m = inner.ptr<uchar>(y);
      for (int x = 0; x < inner.cols; ++x) {
        if (!m[x]) continue;
        const long long du = x + roi.x - cu, dv = y + roi.y - cv_, d2 = du * du + dv * dv;
        if (d2 < best) best = d2, bu = x + roi.x, bv = y + roi.y;
      }
    }
    cu = bu, cv_ = bv;
    at.u = cu, at.v = cv_;
  }
  at.z = median_in_region(depth, inner, roi, cu, cv_, w, vals);
  return at;
}

}  // namespace

Points back_project(const Blobs& blobs, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const BackProjectConfig& cfg) {
  require_type(depth, CV_32FC1, "depth image");
  Points out;
  out.reason = blobs.reason;
  if (blobs.items.empty() && out.reason.empty()) out.reason = "no blob";
  int missing = 0;
  std::vector<float> vals;
  for (const Blob& b : blobs.items) {
    const Located at = locate(b, depth, cfg.window_px, vals);
    const bool ok = std::isfinite(at.z);
    out.valid.push_back(ok);
    out.xyz.push_back(ok ? Eigen::Vector3d(T_world_camera * pixel_to_camera(at.u, at.v, at.z, cam))
                         : Eigen::Vector3d::Zero());
    missing += !ok;
  }
  if (missing > 0)
    out.reason = std::to_string(missing) + " of " + std::to_string(blobs.items.size()) +
                 " blob(s) without valid depth on their pixels (within " + std::to_string(cfg.window_px) +
                 " px of the centre for a blob without an outline)";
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
