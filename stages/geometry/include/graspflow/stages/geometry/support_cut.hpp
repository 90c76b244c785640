// support_cut: take out of a colour mask the flat surfaces larger than any object (a table top, a shelf, a
// floor or a wall of the object's colour), so that an object standing or lying on one becomes a region of
// its own instead of a part of the surface's region.
//
// Per blob whose box, at the median depth of about 100 of its mask pixels, is longer than max_object_m (no
// other blob is touched: an object no larger than that is never cut):
// 1. A plane is fitted (3-point RANSAC + least squares, plane_fit.hpp) on the blob's pixels with depth.
// 2. Its pixels: within max(distance_threshold_m, distance_per_m2 x z^2) of the plane (the Kinect's
//    disparity step grows with z^2) and with a depth normal within normal_angle_deg of the plane's, both
//    facing the camera. The normal test keeps an object's wall where it meets the support: a standing
//    can's wall is 90 deg from the table's normal, a lying can's lower wall faces down, away from it.
//    Connected pieces are found after a 5 x 5 dilation (a real sensor leaves a support's pixels speckled).
// 3. A connected piece of them is a support when a connected part of its wide core (what an opening with
//    a disc of min_support_width_m leaves of the plane's pixels) spans more than max_object_m along its
//    principal direction in the plane (2nd to 98th percentile): only a surface larger than any object
//    can. Coplanar faces of several objects (box tops of one height, a can's lid beside them) are pieces
//    of their own, each no larger than its object: kept, and left out of the next fits. So are box tops
//    joined by the top strips of cans lying at their height (a strip is narrower than the disc: 4-8 cm
//    for radii of 25-80 mm within the distance threshold). A support's pixels are cleared, narrow parts
//    of its piece with them (the table between two cans standing close).
// 4. Again on what is left, up to max_planes fits per blob (a table top and two of its sides).
// 5. A pixel of such a blob without depth goes with the nearest pixel with depth (a face seen at a grazing
//    angle has none).
// 6. What the normal test left of a support is cleared too: its edges, where the normal mixes two faces
//    (pixels within a support plane's threshold in strips narrower than min_width_m at the blob's depth: an
//    opening with a disc of that size takes them, and nothing else), and specks (pieces of what is left
//    of the blob below min_keep_px).
// Pixels outside every blob are kept as they are.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct SupportCutConfig {
  double max_object_m = 0.3;
  double distance_threshold_m = 0.01;
  double distance_per_m2 = 0.004;
  double normal_angle_deg = 60;
  double normal_step_m = 0.03;
  int max_planes = 3;
  double min_width_m = 0.02;
  double min_support_width_m = 0.1;
  int min_keep_px = 150;
  int stride_px = 2;  // the plane fit's sample; the cut visits every pixel
};

// One support taken out: the blob it was found in, the plane (camera frame), its inliers' span and the
// pixels cleared.
struct SupportPlane {
  int blob = 0;
  Plane plane;
  double span_m = 0;
  int cleared_px = 0;
};

struct SupportCut {
  cv::Mat mask;  // the input mask without the supports (the input's own data when nothing was cut)
  std::vector<SupportPlane> planes;  // in blob order
};

// mask CV_8UC1 and depth CV_32FC1 metres (NaN = missing) of one size, `blobs` found in that mask; else
// std::invalid_argument naming the sizes.
SupportCut support_cut(const cv::Mat& mask, const Blobs& blobs, const cv::Mat& depth, const Camera& cam,
                       const SupportCutConfig& cfg = {});

}  // namespace gf::geometry
