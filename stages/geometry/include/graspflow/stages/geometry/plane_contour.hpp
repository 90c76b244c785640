// The support's edge nearest to an object, for the side-grasp decision.
//
// 1. Support height: the plane (when given and valid), else support_height_m (horizontal plane z = h),
//    else automatic: the median world height of the valid depth pixels in a ring around the object's blob.
// 2. Support mask: the pixels whose world point lies within height_tolerance_m of the support plane; the
//    object's own pixels are added (it stands on the support and hides it); a morphological close + open of
//    cleanup_px bridges missing-depth seams and removes speckle without moving straight edges.
// 3. Border following (cv::findContours) of the support region that holds the object; every contour pixel
//    that is not on the image border is an edge candidate, placed half-way between it and the first pixel
//    outwards known not to be support (a run of up to 3 missing-depth pixels is split in the middle), and
//    intersected with the support plane along its ray.
// 4. The nearest candidate to the object centre (horizontal distance, i.e. within the support plane) is the
//    edge point (the object's own outline is an occlusion and never a candidate); when the candidates within
//    line_fit_radius_m of it lie on a straight line (rms <= line_fit_max_rms_m), the foot of the
//    perpendicular from the object onto that line replaces it (exact for a straight shelf edge, also where
//    the object hides the edge); outward = unit vector from the object to it; feasible = distance_m <=
//    d_max_m; the approach pose stands approach_distance_m beyond the edge along outward, at the object's
//    height, facing the object (body x towards it, yaw = approach_yaw_deg).
// The image border is not a shelf edge: when only the image border bounds the support, or the border lies
// nearer to the object than every visible edge (the true nearest edge may be out of view), the result is
// invalid with a reason.
#pragma once

#include <optional>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct PlaneContourConfig {
  double height_tolerance_m = 0.015;
  std::optional<double> support_height_m;  // used when no valid plane is given; nullopt = automatic
  double d_max_m = 0.15;
  double approach_distance_m = 0.7;
  int window_px = 2;   // median window for the object centre's depth
  int ring_px = 12;    // width of the ring around the blob for the automatic support height
  int cleanup_px = 2;  // radius of the close + open on the support mask (0 = none)
  int min_support_px = 200;
  double line_fit_radius_m = 0.10;    // straight-edge fit around the nearest edge point (0 = none)
  double line_fit_max_rms_m = 0.003;  // the edge counts as straight when the fit's rms is below this
};

// `object` (optional): the object's world position (e.g. a centroid); default the back-projected blob centre.
PlaneEdge plane_contour(const cv::Mat& depth, const Blob& blob, const Camera& cam,
                        const Eigen::Isometry3d& T_world_camera, const Plane* plane,
                        const PlaneContourConfig& cfg = {}, const WorldPoint* object = nullptr);

// The support mask of step 2 without the object (for inspection and tests): 255 within the tolerance.
cv::Mat support_mask(const cv::Mat& depth, const Camera& cam, const Eigen::Isometry3d& T_world_camera,
                     const Eigen::Vector3d& n_world, double d_world, double tolerance_m);

}  // namespace gf::geometry
