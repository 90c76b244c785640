#include "graspflow/stages/grasp/pose_estimator.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace gf {
namespace {

constexpr double kPi = 3.14159265358979323846;
double deg2rad(double d) {
  return d * kPi / 180.0;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

Grasp refuse(std::string reason) {
  Grasp g;
  g.mode = Grasp::None;
  g.reason = std::move(reason);
  return g;
}

// Empty when the cylinder is our object with the expected orientation, else why not.
std::string check_cylinder(const Cylinder& c, const PoseEstimatorConfig& cfg, bool want_vertical) {
  if (!c.valid) return "cylinder: " + (c.reason.empty() ? std::string("no fit") : c.reason);
  const double dr = std::abs(c.radius_m - cfg.object_radius_m);
  if (dr > cfg.radius_tolerance_m)
    return fmt("cylinder radius %.3f m is off the expected %.3f m by more than %.3f m", c.radius_m,
               cfg.object_radius_m, cfg.radius_tolerance_m);
  const double tilt_from_horizontal_deg =
      std::asin(std::min(1.0, std::abs(c.axis.normalized().z()))) * 180 / kPi;
  const double tilt = want_vertical ? 90 - tilt_from_horizontal_deg : tilt_from_horizontal_deg;
  if (tilt > cfg.max_axis_tilt_deg)
    return fmt(want_vertical ? "cylinder axis %.1f deg from vertical > %.1f deg"
                             : "cylinder axis %.1f deg from horizontal > %.1f deg",
               tilt, cfg.max_axis_tilt_deg);
  return {};
}

std::string check_centroid_consistency(const Cylinder& c, const PoseEstimatorInputs& in,
                                       const PoseEstimatorConfig& cfg) {
  if (!in.centroid || !in.centroid->valid) return {};
  const double d = (c.center - in.centroid->p).norm();
  if (d > cfg.max_centroid_offset_m)
    return fmt("cylinder centre %.3f m from the blob centroid > %.3f m", d, cfg.max_centroid_offset_m);
  return {};
}

Grasp plan_top(const PoseEstimatorInputs& in, const PoseEstimatorConfig& cfg) {
  if (!in.cylinder) return refuse("lying object but no cylinder fit reached the planner");
  const Cylinder& c = *in.cylinder;
  if (auto why = check_cylinder(c, cfg, false); !why.empty()) return refuse(why);
  if (auto why = check_centroid_consistency(c, in, cfg); !why.empty()) return refuse(why);
  Grasp g;
  g.mode = Grasp::Top;
  g.point = c.center;
  // The axis direction is folded to (-90, 90]: a two-finger gripper is symmetric under a 180 deg turn.
  g.yaw_deg = c.yaw_deg;
  g.approach = top_approach_pose(g.point, g.yaw_deg, cfg.approach_height_m);
  g.point_source = "cylinder";
  return g;
}

struct Cap {
  bool found = false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
};

Cap find_cap(const Points* cloud, const PoseEstimatorConfig& cfg) {
  Cap cap;
  if (!cloud || cloud->normals.size() != cloud->xyz.size()) return cap;
  const double cos_max = std::cos(deg2rad(cfg.cap_normal_deg));
  int n = 0;
  for (std::size_t i = 0; i < cloud->xyz.size(); ++i) {
    if (cloud->normals[i].z() < cos_max) continue;
    cap.mean += cloud->xyz[i];
    ++n;
  }
  if (n < cfg.min_cap_points || n == 0) return cap;
  cap.mean /= n;
  cap.found = true;
  return cap;
}

Grasp plan_side(const PoseEstimatorInputs& in, const PoseEstimatorConfig& cfg) {
  if (!in.plane_edge) return refuse("standing object but no plane edge reached the planner");
  const PlaneEdge& e = *in.plane_edge;
  if (!e.valid) return refuse("plane edge: " + (e.reason.empty() ? std::string("not found") : e.reason));
  if (!e.feasible) {
    if (!e.reason.empty()) return refuse("side grasp infeasible: " + e.reason);
    if (e.d_max_m > 0)
      return refuse(fmt("side grasp infeasible: distance %.2f m > d_max %.2f m", e.distance_m, e.d_max_m));
    return refuse(
        fmt("side grasp infeasible: object %.3f m from the support edge, beyond d_max", e.distance_m));
  }

  Grasp g;
  g.mode = Grasp::Side;
  const Cap cap = find_cap(in.object_cloud, cfg);
  std::string cylinder_why = in.cylinder ? check_cylinder(*in.cylinder, cfg, true) : "no cylinder input";
  if (cylinder_why.empty()) cylinder_why = check_centroid_consistency(*in.cylinder, in, cfg);
  if (cylinder_why.empty()) {
    g.point = in.cylinder->center;
    g.point_source = "cylinder";
  } else if (cap.found) {
    g.point = cap.mean;
    g.point_source = "cap";
  } else if (in.centroid && in.centroid->valid) {
    // Push the visible-surface centroid back onto the axis, horizontally away from the camera (or, without
    // a camera position, against the edge's outward direction, which points from the object to the drone).
    const Eigen::Vector3d c = in.centroid->p;
    Eigen::Vector3d view = -e.outward;
    double offset = kPi * cfg.object_radius_m / 4;
    if (in.camera_position) {
      Eigen::Vector3d v = c - *in.camera_position;
      v.z() = 0;
      if (v.norm() > 1e-6) {
        view = v.normalized();
        offset = visible_centroid_offset_m(cfg.object_radius_m, v.norm() + offset);
      }
    }
    view.z() = 0;
    if (view.norm() < 1e-9)
      return refuse("side grasp: no horizontal viewing direction to push the centroid along");
    g.point = c + offset * view.normalized();
    g.point_source = "centroid";
  } else {
    return refuse("side grasp: " + cylinder_why +
                  ", no top cap in view, and no valid centroid to fall back on");
  }
  if (cap.found && cap.mean.z() > e.support_height_m) g.point.z() = 0.5 * (cap.mean.z() + e.support_height_m);
  g.approach = e.approach;
  g.approach.translation().z() = g.point.z();
  g.yaw_deg = e.approach_yaw_deg;
  return g;
}

}  // namespace

Grasp estimate_grasp(const PoseEstimatorInputs& in, const PoseEstimatorConfig& cfg) {
  if (in.verdict && !in.verdict->ok)
    return refuse("verify: " + (in.verdict->reason.empty() ? std::string("refused") : in.verdict->reason));
  switch (in.cls.kind) {
    case BlobClass::Lying:
      return plan_top(in, cfg);
    case BlobClass::Standing:
      return plan_side(in, cfg);
    default:
      return refuse("class unknown" + (in.cls.reason.empty() ? std::string() : ": " + in.cls.reason));
  }
}

double visible_centroid_offset_m(double r, double D) {
  if (r <= 0) return 0;
  if (D <= r) return 0;
  // Columns uniform in u = tan(alpha) (alpha: angle of the ray from the camera-to-axis line); the first hit
  // at range t; a column's pixel count is proportional to 1/depth along the line of sight.
  const double a_max = std::asin(r / D);
  const double u_max = std::tan(a_max);
  const int n = 4000;
  double sw = 0, sy = 0;
  for (int i = 0; i < n; ++i) {
    const double u = u_max * (-1 + (2 * i + 1.0) / n);
    const double a = std::atan(u);
    const double s = D * std::sin(a);
    const double t = D * std::cos(a) - std::sqrt(std::max(0.0, r * r - s * s));
    const double y = t * std::cos(a);  // along the camera-to-axis line
    const double w = 1 / y;
    sw += w;
    sy += w * y;
  }
  return D - sy / sw;
}

Eigen::Isometry3d top_approach_pose(const Eigen::Vector3d& point, double yaw_deg, double height_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(deg2rad(yaw_deg), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = point + Eigen::Vector3d(0, 0, height_m);
  return T;
}

}  // namespace gf
