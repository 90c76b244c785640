// Cylinder fit to a cloud with normals: RANSAC on two-point-plus-normals hypotheses, then least squares.
//
// Hypothesis from points p1, p2 with normals n1, n2: the axis direction is n1 x n2 (a cylinder's normals
// are all perpendicular to its axis); in the plane perpendicular to it the two normal lines meet at the axis
// point, and the distances to it give the radius (both must agree within the distance threshold and lie in
// radius_range_m). A point is an inlier when its radial distance is within distance_threshold_m of the
// radius AND its normal is within normal_angle_deg of the radial direction. Hypotheses are scored (MSAC) on
// a fixed random sample of score_points points; RANSAC stops when `confidence` is reached.
//
// Refinement: Gauss-Newton on the radial residuals of the inliers over axis point (2 DOF), direction
// (2 DOF) and radius. With axis_perpendicular_to = u (e.g. the floor normal for a lying cylinder) the
// direction keeps one DOF, the yaw about u: the solve is then the 1-D yaw search plus the 2-D circle fit in
// the plane perpendicular to the axis, done jointly. Inliers are re-selected between rounds.
//
// Outputs: axis (unit; mostly-vertical axes point up, others have yaw folded into (-90, 90]), radius, length
// = inlier extent along the axis, centre of that axis segment (the grasp point), inliers, rms. A fit whose
// radius is outside radius_range_m, whose inlier share is below min_inlier_ratio, or whose inlier normals
// cover less than min_arc_deg around the axis (10-degree bins holding >= 2% of the inliers: a box gives one
// per face, the visible half of a cylinder about 14) is returned with valid = false and a reason (a box is
// not a cylinder). Deterministic for a given seed.
#pragma once

#include <cstdint>
#include <utility>

#include <Eigen/Core>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct CylinderConfig {
  int max_iterations = 500;
  double distance_threshold_m = 0.008;
  double normal_angle_deg = 25;
  std::pair<double, double> radius_range_m{0.02, 0.10};
  double min_inlier_ratio = 0.5;  // inliers / points below this: not a cylinder
  double min_arc_deg = 60;        // inlier normals must cover this arc around the axis (a box's faces do not)
  int min_points = 30;
  Eigen::Vector3d axis_perpendicular_to = Eigen::Vector3d::Zero();  // zero = no constraint
  std::uint64_t seed = 1;
  int score_points = 400;    // hypotheses are scored on this many sampled points
  int refine_points = 2000;  // least squares on at most this many inliers (evenly sampled)
  double confidence = 0.999;
};

// Throws std::invalid_argument when the cloud has no normals (normals.size() != xyz.size()).
Cylinder fit_cylinder(const Points& cloud, const CylinderConfig& cfg = {});

// yaw of an axis, atan2(y, x) in degrees folded into (-90, 90] (an axis has no sign).
double axis_yaw_deg(const Eigen::Vector3d& axis);

}  // namespace gf::geometry
