#include "graspflow/stages/geometry/plane_contour.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Intersection of pixel (u, v)'s ray with the plane n.x + d = 0 (world frame); false when parallel or behind.
bool ray_plane(double u, double v, const Camera& cam, const Eigen::Isometry3d& T, const Eigen::Vector3d& n,
               double d, Eigen::Vector3d& X) {
  const Eigen::Vector3d o = T.translation();
  const Eigen::Vector3d dir = T.rotation() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1);
  const double den = n.dot(dir);
  if (std::abs(den) < 1e-12) return false;
  const double lambda = -(n.dot(o) + d) / den;
  if (lambda <= 0) return false;
  X = o + lambda * dir;
  return true;
}

Eigen::Vector3d horizontal(const Eigen::Vector3d& v, const Eigen::Vector3d& n) {
  return v - v.dot(n) * n;
}

}  // namespace

cv::Mat support_mask(const cv::Mat& depth, const Camera& cam, const Eigen::Isometry3d& T,
                     const Eigen::Vector3d& n, double d, double tol) {
  require_type(depth, CV_32FC1, "depth image");
  // n.(R z ray + t) + d = z (n_c . ray) + (n.t + d), with ray = ((u-cx)/fx, (v-cy)/fy, 1).
  const Eigen::Vector3d nc = T.rotation().transpose() * n;
  const double e = n.dot(T.translation()) + d;
  // Float and branch-free: NaN depth fails the comparison by itself.
  std::vector<float> au(std::size_t(depth.cols));
  for (int u = 0; u < depth.cols; ++u) au[std::size_t(u)] = float(nc.x() * (u - cam.cx) / cam.fx);
  const float ef = float(e), tf = float(tol);
  cv::Mat m(depth.size(), CV_8UC1);
  for (int v = 0; v < depth.rows; ++v) {
    const float* z = depth.ptr<float>(v);
    uchar* out = m.ptr<uchar>(v);
    const float bv = float(nc.y() * (v - cam.cy) / cam.fy + nc.z());
    for (int u = 0; u < depth.cols; ++u) {
      const float sd = z[u] * (au[std::size_t(u)] + bv) + ef;
      out[u] = (z[u] > 0.0f && std::abs(sd) <= tf) ? 255 : 0;
    }
  }
  return m;
}

PlaneEdge plane_contour(const cv::Mat& depth, const Blob& blob, const Camera& cam, const Eigen::Isometry3d& T,
                        const Plane* plane, const PlaneContourConfig& cfg, const WorldPoint* object) {
  require_type(depth, CV_32FC1, "depth image");
  PlaneEdge out;
  // The object's pixels, in its box grown by the ring (no full-size mask).
  const cv::Rect img(0, 0, depth.cols, depth.rows);
  const cv::Rect obox = blob.contour.empty() ? blob.bbox : cv::boundingRect(blob.contour);
  const int r = cfg.ring_px;
  const cv::Rect roi =
      cv::Rect(obox.x - r - 1, obox.y - r - 1, obox.width + 2 * r + 2, obox.height + 2 * r + 2) & img;
  if (roi.area() == 0) {
    out.reason = "the object's blob lies outside the image";
    return out;
  }
  Blob local = blob;
  for (auto& p : local.contour) p -= roi.tl();
  local.bbox -= roi.tl();
  const cv::Mat object_mask = blob_mask(local, roi.size());

  // The object's position.
  Eigen::Vector3d O;
  if (object && object->valid) {
    O = object->p;
  } else {
    const double z = median_depth(depth, blob.center.x, blob.center.y, cfg.window_px);
    if (!std::isfinite(z)) {
      out.reason = "no valid depth at the object centre";
      return out;
    }
    O = T * pixel_to_camera(blob.center.x, blob.center.y, z, cam);
  }

  // 1. The support plane.
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0;
  if (plane && plane->valid) {
    n = plane->normal.normalized();
    d = plane->d / plane->normal.norm();
  } else if (cfg.support_height_m) {
    d = -*cfg.support_height_m;
  } else {
    cv::Mat outer, inner;
    cv::dilate(object_mask, outer, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
    cv::dilate(object_mask, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    std::vector<double> heights;
    for (int v = roi.y; v < roi.y + roi.height; ++v)
      for (int u = roi.x; u < roi.x + roi.width; ++u) {
        if (!outer.at<uchar>(v - roi.y, u - roi.x) || inner.at<uchar>(v - roi.y, u - roi.x)) continue;
        const float z = depth.at<float>(v, u);
        if (std::isfinite(z) && z > 0) heights.push_back((T * pixel_to_camera(u, v, z, cam)).z());
      }
    if (heights.size() < 10) {
      out.reason = "no support around the object: too few valid depth pixels in the ring";
      return out;
    }
    std::nth_element(heights.begin(), heights.begin() + std::ptrdiff_t(heights.size() / 2), heights.end());
    d = -heights[heights.size() / 2];
  }
  const double nz = std::abs(n.z()) > 1e-9 ? n.z() : 1e-9;
  out.support_height_m = -(n.x() * O.x() + n.y() * O.y() + d) / nz;

  // 2. The support mask, with the object in it.
  cv::Mat mask = support_mask(depth, cam, T, n, d, cfg.height_tolerance_m);
  mask(roi).setTo(255, object_mask);
  if (cfg.cleanup_px > 0) {
    const int k = 2 * cfg.cleanup_px + 1;
    const cv::Mat se = cv::getStructuringElement(cv::MORPH_RECT, {k, k});  // separable: fast
    // Close first: it bridges the missing-depth seams (sensors drop the pixels on both sides of a depth
    // jump) between the object and a narrow strip of support; opening first would erase such a strip.
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, se);
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, se);
  }

  // 3. The contour of the region holding the object.
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const cv::Point2f c(float(blob.center.x), float(blob.center.y));
  int chosen = -1;
  for (std::size_t i = 0; i < contours.size() && chosen < 0; ++i)
    if (cv::pointPolygonTest(contours[i], c, false) >= 0) chosen = int(i);
  if (chosen < 0) {
    out.reason = "the object does not lie on a support region at height " +
                 std::to_string(out.support_height_m) + " m";
    return out;
  }
  const auto& contour = contours[std::size_t(chosen)];
  const double support_px = cv::contourArea(contour) - cv::countNonZero(object_mask);
  if (support_px < cfg.min_support_px) {
    out.reason = "no support around the object at height " + std::to_string(out.support_height_m) + " m (" +
                 std::to_string(int(std::max(0.0, support_px))) + " px < min_support_px " +
                 std::to_string(cfg.min_support_px) + ")";
    return out;
  }

  // 4. Nearest edge point (and nearest image-border point) to the object, horizontally.
  const int W = depth.cols, H = depth.rows;
  double best = std::numeric_limits<double>::infinity(), best_border = best;
  Eigen::Vector3d best_X = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> edge_pts;
  edge_pts.reserve(contour.size());
  for (const cv::Point& p : contour) {
    const bool on_border = p.x == 0 || p.y == 0 || p.x == W - 1 || p.y == H - 1;
    // The object's own outline (it hides the support behind it) is an occlusion, not an edge.
    if (roi.contains(p) && object_mask.at<uchar>(p.y - roi.y, p.x - roi.x)) continue;
    double ou = 0, ov = 0;
    int outside = 0;
    const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int x = p.x + du[k], y = p.y + dv[k];
      if (x < 0 || y < 0 || x >= W || y >= H || mask.at<uchar>(y, x)) continue;
      ou += du[k];
      ov += dv[k];
      ++outside;
    }
    if (outside > 0) {
      // The edge lies half-way between the last support pixel and the first pixel known not to be support:
      // a run of missing depth in between (the seam at the jump) is split in the middle.
      const double len = std::hypot(ou, ov);
      if (len > 0) {
        ou /= len, ov /= len;
        const int sx = std::abs(ou) >= std::abs(ov) ? (ou > 0 ? 1 : -1) : 0;
        const int sy = sx == 0 ? (ov > 0 ? 1 : -1) : 0;
        int missing = 0;
        for (int x = p.x + sx, y = p.y + sy; missing < 3 && x >= 0 && y >= 0 && x < W && y < H;
             x += sx, y += sy) {
          const float z = depth.at<float>(y, x);
          if (std::isfinite(z) && z > 0) break;
          ++missing;
        }
        const double shift = 0.5 + 0.5 * missing;
        ou *= shift, ov *= shift;
      }
    }
    Eigen::Vector3d X;
    if (!ray_plane(p.x + ou, p.y + ov, cam, T, n, d, X)) continue;
    const double dist = horizontal(X - O, n).norm();
    if (on_border) {
      best_border = std::min(best_border, dist);
      continue;
    }
    edge_pts.push_back(X);
    if (dist < best) {
      best = dist;
      best_X = X;
    }
  }
  if (!std::isfinite(best)) {
    out.reason = "no support edge in view: only the image border bounds the support";
    return out;
  }
  // A straight edge (the usual shelf) is fitted as a line through the edge points within
  // line_fit_radius_m of the nearest one: the distance is then measured to the line, which also spans a
  // stretch of edge hidden by the object. A curved edge (large residual) keeps the nearest point.
  if (cfg.line_fit_radius_m > 0) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> near;
    for (const auto& X : edge_pts)
      if (horizontal(X - best_X, n).norm() <= cfg.line_fit_radius_m) near.push_back(X), mean += X;
    if (near.size() >= 10) {
      mean /= double(near.size());
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const auto& X : near) {
        const Eigen::Vector3d q = horizontal(X - mean, n);
        C.noalias() += q * q.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
      const Eigen::Vector3d dir = es.eigenvectors().col(2);  // along the edge
      double ss = 0, tmin = 1e9, tmax = -1e9;
      for (const auto& X : near) {
        const Eigen::Vector3d q = horizontal(X - mean, n);
        const double t = q.dot(dir);
        ss += (q - t * dir).squaredNorm();
        tmin = std::min(tmin, t), tmax = std::max(tmax, t);
      }
      const double rms = std::sqrt(ss / double(near.size()));
      const Eigen::Vector3d qo = horizontal(O - mean, n);
      const double to = qo.dot(dir);
      if (rms <= cfg.line_fit_max_rms_m && to >= tmin && to <= tmax) {
        const Eigen::Vector3d foot = mean + to * dir;
        const double dl = horizontal(foot - O, n).norm();
        if (dl <= best) best = dl, best_X = foot;
      }
    }
  }
  out.edge_point = best_X;
  out.distance_m = best;
  const Eigen::Vector3d h = horizontal(best_X - O, n);
  out.outward = h.norm() > 1e-12 ? Eigen::Vector3d(h.normalized())
                                 : Eigen::Vector3d(horizontal(Eigen::Vector3d::UnitX(), n).normalized());
  out.d_max_m = cfg.d_max_m;
  out.feasible = best <= cfg.d_max_m;
  Eigen::Vector3d pos = best_X + cfg.approach_distance_m * out.outward;
  pos.z() = O.z();
  const double yaw = std::atan2(-out.outward.y(), -out.outward.x());
  out.approach_yaw_deg = yaw * 180 / kPi;
  out.approach = Eigen::Translation3d(pos) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  if (best_border < best) {
    out.reason = "the image border is nearer to the object (" + std::to_string(best_border) +
                 " m) than the nearest visible edge (" + std::to_string(best) +
                 " m): the edge may be out of view";
    out.feasible = false;
    return out;
  }
  out.valid = true;
  return out;
}

}  // namespace gf::geometry
