// A cylinder refitted to its whole wall in depth, not only to the part its colour shows. A real can is
// red on part of its label only (a tomato soup can's upper half; a can whose red side faces away), so its
// colour region is a short band or a narrow arc, which leaves the axis direction free to tilt: the YCB soup
// can half hidden by a bottle fits 8.9 deg off from its red band alone. Depth has no colour: the wall
// goes on, white or printed, and is on the same cylinder.
//
// grow_on_depth takes the depth points near the fitted cylinder (the image box of its solid, reach_m
// longer each round at either end), keeps those within gate_m of its surface whose normals lie within
// normal_angle_deg of the surface's (not the support under a lying can, nor a neighbour's face, save
// where they are tangent to it), and fits the axis direction, the axis point and the radius to them
// (Gauss-Newton, Huber weights, 5 DOF), `rounds` times. The gate narrows to 3 x the residuals' robust
// sigma after the first round, within [2 mm, gate_m]. The wall taken grows along the axis only as far as
// it goes on without a gap longer than max_gap_m from the input's band, so that a surface that merely
// crosses the cylinder farther along (a table, another object) does not join it.
//
// The output's axis and radius are the wall's, its axis line through the point nearest the input's
// centre; its band (centre along the axis, length) stays the input's: the part of the object its colour
// shows, over which outline_fit seeks the limbs in the colour mask. Its inliers and rms are the wall's
// within its length; arc, share and reason stay the input's.
//
// A fit marked by cylinder_ransac as a band too short to tell from a sphere (Cylinder::sphere_band_m > 0:
// a sphere explains it as well) is refused unless the refit is taken and its wall goes on along the axis
// for at least that length: a can's wall goes on past a short red band of its label, a ball curls away.
//
// The input passes unchanged when it is not valid, when fewer than min_points points are on its wall, or
// when the refit would turn its axis more than max_turn_deg or change its radius by more than
// max_radius_change (a fraction): then the wall is not this cylinder's alone, and the colour fit stands.
//
// Measured: the YCB-Video soup can whose lower half a bottle hides (tests/data/ycbv_0050_soup_f10), its
// axis 8.9 deg off from its red band, comes within 2.6 deg; the same video's frames 5-20, 4 of 4 found
// (2 before); the mug's axis of ycbv_0000_mug 2.4 -> 0.8 deg.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct GrowConfig {
  double gate_m = 0.004;            // a depth point this close to the surface is on it (first round)
  double normal_angle_deg = 20;     // ... and its normal within this of the surface's
  double reach_m = 0.03;            // each round seeks the wall this far past either end of the fit
  double max_gap_m = 0.01;          // the fitted length ends at the first gap this long along the axis
  int rounds = 4;                   // points gathered again around each new fit
  int stride_px = 2;                // every n-th pixel of the box, both ways
  double normal_step_m = 0.008;     // the normals' neighbour distance on the surface
  int min_points = 40;              // fewer on the wall: unchanged
  double max_turn_deg = 20;         // a refit turning the axis further: unchanged
  double max_radius_change = 0.25;  // ... or changing the radius by more than this fraction: unchanged
};

struct GrowReport {
  int points = 0;            // wall points of the last round
  double turn_deg = 0;       // the refit's axis against the input's
  double wall_length_m = 0;  // the wall's extent along the refit axis
  std::string unchanged;     // why the input passed unchanged ("" when the refit was taken)
};

// `depth`: CV_32FC1 metres (NaN or 0 = missing); `T_world_camera`: the cylinder's frame.
Cylinder grow_on_depth(const Cylinder& cylinder, const cv::Mat& depth, const Camera& cam,
                       const Eigen::Isometry3d& T_world_camera, const GrowConfig& cfg = {},
                       GrowReport* report = nullptr);

}  // namespace gf::geometry
