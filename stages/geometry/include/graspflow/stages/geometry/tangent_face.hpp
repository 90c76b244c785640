// Is a fitted cylinder the rounded edge of a larger solid? Within a sensor's noise, the curved strip of a
// box's edge fits a thin cylinder over its whole visible arc. What differs is what lies just past it. A
// can's visible surface ends at its outline, where the depth steps away, or where something nearer hides
// it. The box's curve flows on into its flat faces with no step. What touches a can along a line (the floor
// under a lying can, a box beside a standing one) touches it on a side the camera does not see, so an
// outline stays between them.
//
// check_tangent_faces looks for that in the depth image, at `stations` cross-sections over the middle 70%
// of the fitted length. At each, it samples the cross-section over the arc the camera could see (limb to
// limb) and takes the longest run of samples whose depth lies within tolerance_m of the surface. From each
// end of that run, it walks the image outwards, away from the axis, to past_outline_frac radii beyond the
// outline. A depth step larger than the surface's slope allows (tolerance_m + 2.5 pixel footprints per
// pixel) is an outline, farther or nearer. A face seen at a grazing angle keeps rising as fast as it
// started, so it is not a step. Holes are bridged: the depth after them decides, since a structured-light
// shadow sits beside a step. A walk that stays connected is a surface attached to the curve.
//
// A station counts as a face when both ends are attached, or when one is attached and the other is hidden
// by something nearer. It can tell when either end is attached or ends in a farther outline. The cylinder
// is refused when more than half of the stations that can tell are faces, and at least two are.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct TangentFaceConfig {
  double tolerance_m = 0.005;       // a depth this close to the surface is on it; steps beyond it are steps
  int stations = 5;                 // cross-sections, spread over the middle 70% of the fitted length
  double past_outline_frac = 0.25;  // walk this many radii past the outline (3 pixels at least)
  int min_depths = 5;               // a walk with fewer depths (or half its pixels) cannot tell
};

struct TangentFaceReport {
  int stations_deciding = 0;  // stations that could tell (an end attached, or a farther outline)
  int stations_face = 0;      // of those, stations where a face continues the curve
  std::string note;           // one line per station, for the curious
};

// The cylinder unchanged, or with valid = false and a reason when it is the rounded edge of a solid.
// `depth`: CV_32FC1 metres (NaN = missing), registered to `cam`; `T_world_camera`: the cylinder's frame.
// A cylinder already invalid is returned as it is.
Cylinder check_tangent_faces(const Cylinder& cylinder, const cv::Mat& depth, const Camera& cam,
                             const Eigen::Isometry3d& T_world_camera, const TangentFaceConfig& cfg,
                             TangentFaceReport* report = nullptr);

}  // namespace gf::geometry
