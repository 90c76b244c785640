// pose_estimator: from what the perception stages found, decide the grasp mode and plan the grasp.
//
// Decision (first rule that applies wins; every refusal is a Grasp with mode None and a reason):
//   1. verify refused the blob (verdict given and not ok)            -> None, "verify: <its reason>"
//   2. the class is Unknown                                           -> None, "class unknown: <its reason>"
//   3. Lying  -> top grasp. Needs a valid cylinder whose radius is within radius_tolerance_m of
//      object_radius_m and whose axis is horizontal within max_axis_tilt_deg. Grasp point = centre of the
//      fitted axis segment (not the centroid of the visible surface, which lies about pi*r/4 = 3.1 cm above
//      the axis for pixel-uniform samples). Gripper yaw = cylinder yaw, so the fingers close across the
//      axis; approach pose = the grasp point raised by approach_height_m, gripper z axis pointing down.
//   4. Standing -> side grasp. Needs a valid, feasible plane_edge (edge distance <= d_max, decided by
//      plane_contour). Grasp point on the object's axis at object height. Across the axis, the first of:
//        - the cylinder, when it is valid, has the expected radius and a vertical axis: its axis;
//        - the top cap, when the object's cloud (points with normals) holds at least min_cap_points points
//          whose normal is within cap_normal_deg of +z: their mean. Seen from above (the mission's view
//          before the side branch) the cap is a disk parallel to the image, sampled uniformly, so its mean is
//          the axis; a free cylinder fit has too little wall to work with there;
//        - the centroid of the visible surface, pushed back horizontally, away from the camera, by the
//          distance between that centroid and the axis (visible_centroid_offset_m(); pi*r/4 when no camera
//          pose is given): the forward view, where the camera sees the wall.
//      Height: half-way between the cap and the support top (plane_edge.support_height_m) when the cap was
//      seen, else the height of the point above. Grasp::point_source says which: "cylinder", "cap",
//      "centroid". Approach pose = plane_edge.approach (approach distance from the edge, facing the object)
//      at the grasp point's height; gripper yaw = the approach yaw.
// When a centroid is given, a cylinder centre further than max_centroid_offset_m from it is taken as a
// fit on something else and refused (the reference's outliers).
//
// Frames: world, z up, metres. No runtime header: callable from a unit test with plain values.
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "graspflow/stages/types.hpp"

namespace gf {

struct PoseEstimatorConfig {
  double object_radius_m = 0.04;        // expected cylinder radius
  double radius_tolerance_m = 0.01;     // |fitted radius - object_radius_m| above this: not our object
  double max_axis_tilt_deg = 15;        // lying: axis within this of horizontal; standing: of vertical
  double approach_height_m = 0.30;      // top grasp: approach pose this far above the grasp point
  double max_centroid_offset_m = 0.15;  // cylinder centre vs centroid consistency (when a centroid is given)
  double cap_normal_deg = 20;  // side grasp: cloud points with a normal this close to +z are the top cap
  int min_cap_points = 30;     // fewer cap points: no cap
};

// Everything optional but the class; absent = the graph did not wire that input (or the branch emitted
// nothing for this frame).
struct PoseEstimatorInputs {
  BlobClass cls;
  std::optional<Cylinder> cylinder;
  std::optional<PlaneEdge> plane_edge;
  std::optional<WorldPoint> centroid;
  std::optional<Verdict> verdict;
  std::optional<Eigen::Vector3d> camera_position;  // world frame; sharpens the centroid fallback
  const Points* object_cloud = nullptr;  // the object's points with normals (side grasp: the top cap)
};

Grasp estimate_grasp(const PoseEstimatorInputs& in, const PoseEstimatorConfig& cfg);

// Horizontal distance from a standing cylinder's axis to the centroid of its visible surface as sampled
// by a depth camera (pixel-uniform samples, rows weighted by 1/depth) at horizontal distance
// `camera_distance_m` from the axis. Tends to pi*r/4 far away; 0 when the camera is inside the cylinder.
double visible_centroid_offset_m(double radius_m, double camera_distance_m);

// T_world_gripper for a top grasp: at `point` raised by `height_m`, gripper z down, gripper x along yaw.
Eigen::Isometry3d top_approach_pose(const Eigen::Vector3d& point, double yaw_deg, double height_m);

}  // namespace gf
