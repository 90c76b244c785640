// concave_cut: take out of a mask the concave creases where two objects meet, so that a can standing
// against a red box, beside another can or on one becomes a region of its own.
//
// Every surface of a single object seen from outside is convex or flat: a can's wall, a box's faces and
// edges, a ball, fruit. Where two objects touch, their surfaces meet in a valley: the normals on either
// side turn towards each other. At each mask pixel p (on a stride_px grid) with depth, the pixels q1, q2 at
// gap_m on the surface either side of it (along the image rows, columns and both diagonals) give their
// camera-frame points P1, P2 and depth normals n1, n2 (normals.hpp, step normal_step_m). The surface turns
// (n1 - n2).(P1 - P2) / |P1 - P2|: 2 sin(gap / r) on a cylinder of radius r (convex), 0 on a plane, and
// -2 sin(phi / 2) across a valley whose faces meet phi from flat. Where that is below -2 sin(crease_deg / 2)
// in any of the four directions, the pixel's stride_px x stride_px cell is cleared. Pairs with a point
// without depth, outside the mask, or farther apart in depth than a surface at gap_m allows are not used.
// A cut that does not separate anything leaves a hole that the blobs' contours fill again.
#pragma once

#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct ConcaveCutConfig {
  double gap_m = 0.015;         // q1, q2 lie this far either side of p on the surface
  double normal_step_m = 0.01;  // the depth normals' difference step
  double crease_deg = 40;       // a valley sharper than this is cut
  int stride_px = 2;            // pixels tested (each clears its cell)
};

struct ConcaveCut {
  cv::Mat mask;  // the input without the creases (the input's own data when nothing was cut)
  int cleared_px = 0;
};

// mask CV_8UC1 and depth CV_32FC1 metres (NaN or 0 = missing) of one size; else std::invalid_argument.
ConcaveCut concave_cut(const cv::Mat& mask, const cv::Mat& depth, const Camera& cam,
                       const ConcaveCutConfig& cfg = {});

}  // namespace gf::geometry
