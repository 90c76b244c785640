// What the stage tests of the free-axis fit share: graphs/find_cylinders.json's `cloud` and `fit` params as
// stage configs, and random axes.
#pragma once

#include <random>

#include <Eigen/Core>

#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"

namespace gf::testing {

inline geometry::CylinderConfig find_cylinders_fit() {  // its `fit` (free axis, radius 15-80 mm)
  geometry::CylinderConfig c;
  c.radius_range_m = {0.015, 0.08};
  c.distance_threshold_m = 0.006;
  c.normal_angle_deg = 30;
  c.min_inlier_ratio = 0.5;
  c.min_points = 40;
  c.max_faces = 3;
  c.run_on_ratio = 0.05;
  c.max_faces_ratio = 1.0;
  c.max_wall_tilt = 0.3;
  return c;
}

inline geometry::CloudConfig find_cylinders_cloud() {  // its `cloud`
  geometry::CloudConfig c;
  c.stride_px = 2;
  c.normals.normal_step_m = 0.008;
  return c;
}

inline Eigen::Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}

}  // namespace gf::testing
