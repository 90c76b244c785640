// Surface normals from an organized cloud, and the masked cloud with normals in the world frame.
//
// A normal is the cross product of the neighbour differences along the image rows and columns: central
// differences P(u+s) - P(u-s) with s = normal_step_px, one-sided when one neighbour is missing (NaN) or lies
// on another surface (depth differs by more than max_depth_jump_m), none when both sides are missing. It is
// oriented towards the camera. This costs a few flops per point where a k-d tree (PCL NormalEstimation)
// costs a neighbour search, and the image grid gives the neighbours for free.
#pragma once

#include <limits>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct NormalConfig {
  int normal_step_px = 2;          // neighbour distance of the differences
  double max_depth_jump_m = 0.03;  // a neighbour farther than this in depth belongs to another surface
  // > 0: the step is this length on the surface instead, round(normal_step_m x fx / z) px (1-32), so the
  // normals' noise does not depend on the camera's focal length or the distance (depth images only; an
  // organized cloud without intrinsics keeps normal_step_px).
  double normal_step_m = 0;
};

// Camera-frame unit normal at pixel (u, v) of an organized cloud (CV_32FC3, NaN = missing), oriented
// towards the camera. False when the point or both neighbours along a direction are missing.
bool organized_normal(const cv::Mat& xyz, int u, int v, const NormalConfig& cfg, Eigen::Vector3f& normal);

// The same at pixel (u, v) of a depth image (CV_32FC1 metres, NaN or 0 = missing), back-projected on the
// fly; normal_step_m applies.
bool depth_normal(const cv::Mat& depth, const Camera& cam, int u, int v, const NormalConfig& cfg,
                  Eigen::Vector3f& normal);

struct CloudConfig {
  NormalConfig normals;
  int stride_px = 2;   // keep every stride-th pixel in u and v (1 = every pixel)
  double z_min_m = 0;  // pass-through on camera depth
  double z_max_m = std::numeric_limits<double>::infinity();
  bool with_normals = true;  // estimate normals (points without a normal are dropped)
};

// World-frame points (and normals) of the organized cloud `xyz` where `mask` (CV_8UC1, same size, empty =
// every pixel) is set, subsampled by stride_px, within the depth pass-through. Points::reason says why the
// cloud is empty.
Points masked_cloud(const cv::Mat& xyz, const cv::Mat& mask, const Eigen::Isometry3d& T_world_camera,
                    const CloudConfig& cfg = {});

// The same from a depth image, back-projected on the fly (identical points to organized_cloud + the above).
Points masked_cloud(const cv::Mat& depth, const Camera& cam, const cv::Mat& mask,
                    const Eigen::Isometry3d& T_world_camera, const CloudConfig& cfg = {});

// The pixels inside a blob's contour (its mask is drawn in the blob's box only, not image-sized).
Points masked_cloud(const cv::Mat& depth, const Camera& cam, const Blob& blob,
                    const Eigen::Isometry3d& T_world_camera, const CloudConfig& cfg = {});

}  // namespace gf::geometry
