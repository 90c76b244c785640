// Plane fit: 3-point RANSAC (MSAC score on a fixed random sample, adaptive stop) and a least-squares
// (PCA) refit on the inliers, re-selected once. The normal is oriented towards a viewpoint (the camera) or
// up (+z). Optional: inlier normals must agree within normal_angle_deg (when the cloud has normals), and
// the plane normal within max_tilt_deg of expected_normal (e.g. [0,0,1] for a floor or a shelf top); with
// both an expected normal and point normals, the 3-point samples come only from points whose normal agrees.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct PlaneConfig {
  double distance_threshold_m = 0.01;
  int max_iterations = 300;
  double normal_angle_deg = 0;                                // 0 = normals not tested
  Eigen::Vector3d expected_normal = Eigen::Vector3d::Zero();  // zero = any orientation
  double max_tilt_deg = 90;                                   // vs expected_normal
  bool orient_up = false;                                     // true: n.z > 0; false: towards viewpoint
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();        // e.g. the camera position in the world
  int min_inliers = 100;
  std::uint64_t seed = 1;
  int score_points = 1000;
  double confidence = 0.999;
  // Hypotheses from one point and its normal instead of three points (needs normals): a plane holding a
  // share w of the points then takes log(1 - confidence) / log(1 - w) hypotheses, not ... / log(1 - w^3)
  // (13 instead of 105 at w = 0.4). Smoothed normals tilt the hypothesis; the least-squares refit mends it.
  bool point_normal_hypotheses = false;
};

// The plane and, when `inliers` is given, the indices of its inliers.
Plane fit_plane(const Points& cloud, const PlaneConfig& cfg = {},
                std::vector<std::size_t>* inliers = nullptr);

// Signed distance of p to the plane (positive on the normal's side).
inline double plane_distance(const Plane& pl, const Eigen::Vector3d& p) {
  return pl.normal.dot(p) + pl.d;
}

}  // namespace gf::geometry
