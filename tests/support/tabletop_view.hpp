// A random view of a tabletop scene for the stage tests that render one: the camera 0.9-1.5 m from the
// point it looks at, 30-89 deg above the horizon, from any side. Three draws, in the order azimuth,
// elevation, distance.
#pragma once

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "graspflow/stages/sim/camera_path.hpp"

namespace gf::test {

inline Eigen::Isometry3d random_tabletop_view(std::mt19937& rng, const Eigen::Vector3d& target) {
  constexpr double kPi = 3.14159265358979323846;
  std::uniform_real_distribution<double> az(0, 2 * kPi), el(30, 89), dist(0.9, 1.5);
  const double a = az(rng), e = el(rng) * kPi / 180, d = dist(rng);
  const Eigen::Vector3d eye =
      target + d * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  return gf::sim::look_at(eye, target, Eigen::Vector3d(-std::cos(a), -std::sin(a), 0.0));
}

}  // namespace gf::test
