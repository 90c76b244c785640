#include "graspflow/stages/vision/contour_axis.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "graspflow/stages/vision/contour_tools.hpp"

namespace gf::vision {

namespace {

// Where the ray through pixel `px` meets the plane z = h (world), if it does in front of the camera.
std::optional<Eigen::Vector3d> on_plane(cv::Point2d px, const Camera& cam, const Pose& pose, double h) {
  const Eigen::Vector3d ray_c((px.x - cam.cx) / cam.fx, (px.y - cam.cy) / cam.fy, 1.0);
  const Eigen::Vector3d o = pose.T_world_camera.translation();
  const Eigen::Vector3d d = pose.T_world_camera.rotation() * ray_c;
  if (std::abs(d.z()) < 1e-9) return std::nullopt;
  const double t = (h - o.z()) / d.z();
  if (!(t > 0)) return std::nullopt;
  return o + t * d;
}

}  // namespace

AxisResult contour_axis(const Blobs& blobs, const AxisConfig& cfg, const Camera* camera, const Pose* pose) {
  AxisResult r;
  r.yaw_deg = std::numeric_limits<double>::quiet_NaN();
  auto refuse = [&](std::string why) {
    r.reason = why;
    r.cylinder.reason = std::move(why);
    return r;
  };
  std::string why;
  const Blob* selected = select_blob(blobs, cfg.blob_index, why);
  if (!selected) return refuse(why);
  const Blob& b = *selected;
  const PrincipalAxis a = principal_axis(b.contour);
  if (!a.valid) return refuse("blob has no area to take moments of");
  r.elongation = a.elongation();
  r.image_yaw_deg = fold_axis_deg(a.angle_rad * 180 / M_PI);
  if (a.minor_px > 0 && r.elongation < cfg.min_elongation) {
    char buf[120];
    std::snprintf(buf, sizeof buf, "blob is not elongated (%.2f < %.2f): its axis is undefined", r.elongation,
                  cfg.min_elongation);
    return refuse(buf);
  }
  r.valid = true;
  r.yaw_deg = r.image_yaw_deg;
  if (!camera || !pose) {
    r.cylinder.reason = "no camera and pose: image yaw only";
    return r;
  }
  const cv::Point2d major(std::cos(a.angle_rad), std::sin(a.angle_rad)), minor(-major.y, major.x);
  const auto c = on_plane(b.center, *camera, *pose, cfg.axis_height_m);
  const auto p1 = on_plane(b.center - 0.5 * a.major_px * major, *camera, *pose, cfg.axis_height_m);
  const auto p2 = on_plane(b.center + 0.5 * a.major_px * major, *camera, *pose, cfg.axis_height_m);
  const auto q1 = on_plane(b.center - 0.5 * a.minor_px * minor, *camera, *pose, cfg.axis_height_m);
  const auto q2 = on_plane(b.center + 0.5 * a.minor_px * minor, *camera, *pose, cfg.axis_height_m);
  if (!c || !p1 || !p2 || !q1 || !q2) {
    r.valid = false;
    r.yaw_deg = std::numeric_limits<double>::quiet_NaN();
    return refuse("the blob's rays do not meet the plane z = " + std::to_string(cfg.axis_height_m) +
                  " m in front of the camera");
  }
  Cylinder& cyl = r.cylinder;
  cyl.valid = true;
  cyl.axis = (*p2 - *p1).normalized();
  if (cyl.axis.x() < 0 || (cyl.axis.x() == 0 && cyl.axis.y() < 0)) cyl.axis = -cyl.axis;
  cyl.center = *c;
  cyl.length_m = (*p2 - *p1).norm();
  cyl.radius_m = 0.5 * (*q2 - *q1).norm();
  cyl.yaw_deg = fold_axis_deg(std::atan2(cyl.axis.y(), cyl.axis.x()) * 180 / M_PI);
  cyl.candidates = int(b.area_px);
  r.yaw_deg = cyl.yaw_deg;
  return r;
}

}  // namespace gf::vision
