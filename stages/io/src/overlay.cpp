#include "graspflow/stages/io/overlay.hpp"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <optional>

namespace gf::io {
namespace {

// Colours in RGB order.
const cv::Scalar kMaskTint(255, 0, 255), kContour(0, 255, 0), kCenter(255, 255, 0), kCentroid(255, 128, 0),
    kAxis(0, 200, 255), kEdge(255, 0, 0), kGrasp(255, 255, 255), kText(255, 255, 255);

std::optional<cv::Point2d> project(const OverlayScene& s, const Eigen::Vector3d& world) {
  if (!s.camera) return std::nullopt;
  const Eigen::Vector3d p = s.pose ? Eigen::Vector3d(s.pose->T_world_camera.inverse() * world) : world;
  if (!(p.z() > 1e-6)) return std::nullopt;
  return cv::Point2d(s.camera->fx * p.x() / p.z() + s.camera->cx,
                     s.camera->fy * p.y() / p.z() + s.camera->cy);
}

cv::Point px(const cv::Point2d& p) {
  return cv::Point(int(std::lround(p.x)), int(std::lround(p.y)));
}

std::string fmt(const char* f, double a, double b, double c) {
  char buf[96];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

}  // namespace

std::string short_reason(const std::string& r) {
  static const std::pair<const char*, const char*> keys[] = {{"flat faces", "flat faces"},
                                                             {"sphere", "sphere"},
                                                             {"border", "cut by the border"},
                                                             {"radius_range_m", "radius"},
                                                             {"too few", "too few points"},
                                                             {"inlier share", "few inliers"},
                                                             {"same cylinder", "duplicate"},
                                                             {"no cylinder hypothesis", "no cylinder"},
                                                             {"curved along its axis", "curved: fruit"},
                                                             {"radius changes", "tapers: a bowl"},
                                                             {"rounded edge", "box edge"},
                                                             {"colour outline", "outline vs depth"}};
  for (const auto& [k, v] : keys)
    if (r.find(k) != std::string::npos) return v;
  return r.size() > 24 ? r.substr(0, 24) + "..." : r;
}

std::string decision_text(const OverlayScene& s) {
  std::string t;
  auto add = [&](const std::string& x) { t += (t.empty() ? "" : " | ") + x; };
  if (s.grasp) {
    if (s.grasp->mode == gf::Grasp::None)
      add("grasp: none (" + s.grasp->reason + ")");
    else
      add(std::string("grasp: ") + to_string(s.grasp->mode) +
          fmt(" at (%.3f, %.3f, %.3f) m", s.grasp->point.x(), s.grasp->point.y(), s.grasp->point.z()) +
          fmt(" yaw %.1f deg", s.grasp->yaw_deg, 0, 0));
  }
  if (s.blob_class)
    add(std::string("class ") + to_string(s.blob_class->kind) +
        fmt(" C=%.2f", s.blob_class->circularity, 0, 0));
  if (s.verdict) add(s.verdict->ok ? "verified" : "rejected: " + s.verdict->reason);
  if (s.cylinder) {
    if (s.cylinder->valid)
      add(fmt("cylinder r=%.3f m L=%.3f m", s.cylinder->radius_m, s.cylinder->length_m, 0) +
          fmt(" yaw %.1f deg", s.cylinder->yaw_deg, 0, 0));
    else
      add("cylinder: " + s.cylinder->reason);
  }
  if (s.plane_edge && s.plane_edge->valid)
    add(fmt("edge %.3f m", s.plane_edge->distance_m, 0, 0) +
        (s.plane_edge->feasible ? " (side ok)" : " (too far)"));
  if (s.cylinders) add(std::to_string(s.cylinders->size()) + " cylinder(s)");
  if (s.rejected) add(std::to_string(s.rejected->items.size()) + " rejected");
  if (s.blobs)
    add(s.blobs->items.empty() ? "no blob: " + s.blobs->reason
                               : std::to_string(s.blobs->items.size()) + " blob(s)");
  return t.empty() ? "no decision" : t;
}

cv::Mat draw_overlay(const cv::Mat& rgb, const OverlayScene& s) {
  cv::Mat out = rgb.clone();
  if (s.mask && !s.mask->mat.empty() && s.mask->mat.size() == out.size() && s.mask->mat.type() == CV_8UC1) {
    cv::Mat tint(out.size(), CV_8UC3, kMaskTint), blended;
    cv::addWeighted(out, 0.5, tint, 0.5, 0, blended);
    blended.copyTo(out, s.mask->mat);
  }
  if (s.blobs)
    for (const auto& b : s.blobs->items) {
      if (!b.contour.empty())
        cv::polylines(out, std::vector<std::vector<cv::Point>>{b.contour}, true, kContour, 2);
      cv::drawMarker(out, px(b.center), kCenter, cv::MARKER_CROSS, 14, 2);
    }
  if (s.centroid && s.centroid->valid)
    if (auto p = project(s, s.centroid->p)) cv::circle(out, px(*p), 6, kCentroid, 2);
  if (s.cylinder && s.cylinder->valid) {
    const Eigen::Vector3d h = s.cylinder->axis.normalized() * (std::max(s.cylinder->length_m, 0.02) / 2);
    auto a = project(s, s.cylinder->center - h), b = project(s, s.cylinder->center + h);
    if (a && b) cv::line(out, px(*a), px(*b), kAxis, 2);
    if (auto c = project(s, s.cylinder->center)) cv::circle(out, px(*c), 3, kAxis, -1);
  }
  if (s.cylinders)
    for (const auto& c : *s.cylinders) {
      // Axis, and the two silhouette lines: the axis offset by the radius across the line of sight.
      const Eigen::Vector3d a = c.axis.normalized(), h = a * (std::max(c.length_m, 0.02) / 2);
      const Eigen::Vector3d eye =
          s.pose ? Eigen::Vector3d(s.pose->T_world_camera.translation()) : Eigen::Vector3d::Zero();
      Eigen::Vector3d side = a.cross(c.center - eye);
      if (side.norm() < 1e-9) continue;
      side = side.normalized() * c.radius_m;
      for (double k : {-1.0, 0.0, 1.0}) {
        auto p = project(s, c.center - h + k * side), q = project(s, c.center + h + k * side);
        if (p && q) cv::line(out, px(*p), px(*q), kAxis, k == 0 ? 2 : 1, cv::LINE_AA);
      }
      if (auto m = project(s, c.center + side))
        cv::putText(out, fmt("r %.0f mm", c.radius_m * 1e3, 0, 0), px(*m) + cv::Point(6, 0),
                    cv::FONT_HERSHEY_SIMPLEX, 0.45, kAxis, 1, cv::LINE_AA);
    }
  if (s.rejected)
    for (const auto& r : s.rejected->items) {
      const cv::Point at = px(r.center_px) + cv::Point(-30, 18);
      const std::string t = short_reason(r.reason);
      cv::putText(out, t, at, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(out, t, at, cv::FONT_HERSHEY_SIMPLEX, 0.42, kText, 1, cv::LINE_AA);
    }
  if (s.plane_edge && s.plane_edge->valid)
    if (auto p = project(s, s.plane_edge->edge_point))
      cv::drawMarker(out, px(*p), kEdge, cv::MARKER_DIAMOND, 14, 2);
  if (s.grasp && s.grasp->mode != gf::Grasp::None)
    if (auto p = project(s, s.grasp->point)) {
      cv::drawMarker(out, px(*p), kGrasp, cv::MARKER_TILTED_CROSS, 18, 2);
      cv::circle(out, px(*p), 10, kGrasp, 1);
    }
  const std::string text = decision_text(s);
  const double scale = std::max(0.35, out.cols / 1600.0);
  int base = 0;
  const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
  cv::rectangle(out, cv::Rect(0, 0, std::min(out.cols, ts.width + 8), ts.height + base + 8),
                cv::Scalar(0, 0, 0), -1);
  cv::putText(out, text, cv::Point(4, ts.height + 4), cv::FONT_HERSHEY_SIMPLEX, scale, kText, 1, cv::LINE_AA);
  return out;
}

}  // namespace gf::io
