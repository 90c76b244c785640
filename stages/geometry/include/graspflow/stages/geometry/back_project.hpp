// Blob centres and blob regions to 3D world points.
//
//   back_project: one world point per blob centre. The depth is the median of the valid depths in a
//     (2 window_px + 1)^2 window around the centre (robust to holes and edge pixels), the camera point
//     X = (u - cx) z / fx, Y = (v - cy) z / fy, Z = z, then T_world_camera. For a blob with an outline
//     only its inner pixels count (the filled outline eroded by one pixel: not its edge, not the 1-px
//     bridges of a merged blob). The centre of a merged or a bent blob can lie off its pixels, on what is
//     behind it (a shelf between two parts of a can): when the centre is not an inner pixel, the inner
//     pixel nearest the centre stands for the blob, so the point is always on the blob. A
//     blob without valid depth gets valid = false (Points::valid) and the reason names it.
//   centroid: the mean of the world points of every valid depth pixel inside the blob's contour (or a
//     mask). It is the centroid of the *visible surface*, which for a cylinder seen from above lies 2r/pi
//     off the axis: use cylinder_fit for a grasp point, this for coarse localisation.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct BackProjectConfig {
  int window_px = 2;  // half-size of the median window
};

Points back_project(const Blobs& blobs, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const BackProjectConfig& cfg = {});

struct CentroidConfig {
  int min_points = 20;  // fewer valid depth pixels under the region: no centroid (reason)
};

// Centroid of the depth pixels where `mask` is non-zero (CV_8UC1, same size as depth).
WorldPoint centroid(const cv::Mat& mask, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const CentroidConfig& cfg = {});
// Centroid of blob `index` of `blobs` (pixels inside its contour); reason when the index is out of range.
WorldPoint centroid(const Blobs& blobs, int index, const cv::Mat& depth, const Camera& cam,
                    const Eigen::Isometry3d& T_world_camera, const CentroidConfig& cfg = {});

}  // namespace gf::geometry
