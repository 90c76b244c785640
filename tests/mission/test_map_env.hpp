// Shared by the map and planner tests: a room of shelves scanned from above by a down-looking camera
// (rendered by the simulator from the true pose, inserted with a noisy or perfect pose estimate), the
// way the mission builds its map.
#pragma once

#include <Eigen/Geometry>
#include <random>

#include "graspflow/mission/occupancy_map.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "graspflow/stages/sim/world.hpp"

namespace gf::mission::test_support {

inline gf::sim::Shelf shelf(Eigen::Vector3d center, Eigen::Vector3d size, double yaw_deg = 0) {
  gf::sim::Shelf s;
  s.center = center;
  s.size = size;
  s.yaw_deg = yaw_deg;
  return s;
}

// The map over a test room (by default x -1..4, y -2..2), 5 cm voxels, unknown space below
// `unknown_below_z` blocked.
inline OccupancyMapConfig room_config(const Eigen::Vector3d& lo = {-1, -2, -0.2},
                                      const Eigen::Vector3d& hi = {4, 2, 2.2}, double unknown_below_z = 1.3) {
  OccupancyMapConfig c;
  c.resolution_m = 0.05;
  c.bounds_min = lo;
  c.bounds_max = hi;
  c.unknown_below_z_m = unknown_below_z;
  return c;
}

// Camera looking straight down at `p`, image x along -y (the drone's mount at yaw 0).
inline Eigen::Isometry3d down_camera(const Eigen::Vector3d& p, double yaw = 0) {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitX();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  T.translation() = p;
  return T;
}

// Scan [xmin, xmax] x [ymin, ymax] from `altitude` every `spacing` metres; each frame is inserted with
// the true pose plus Gaussian noise (sigma_m per axis, sigma_yaw_deg) when noisy.
inline void scan_world(const gf::sim::World& w, OccupancyMap& map, double xmin, double xmax, double ymin,
                       double ymax, double altitude, double spacing, double sigma_m = 0,
                       double sigma_yaw_deg = 0, uint64_t seed = 1) {
  gf::sim::Simulator sim(w, seed);
  const gf::Camera cam = sim.camera();
  PinholeIntrinsics k{cam.fx, cam.fy, cam.cx, cam.cy};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  int64_t t = 0;
  for (double x = xmin; x <= xmax + 1e-9; x += spacing)
    for (double y = ymin; y <= ymax + 1e-9; y += spacing) {
      const Eigen::Isometry3d truth = down_camera({x, y, altitude});
      gf::sim::Frame f = sim.render(truth, t += 33000000);
      Eigen::Isometry3d est =
          down_camera({x + sigma_m * n(rng), y + sigma_m * n(rng), altitude + sigma_m * n(rng)},
                      sigma_yaw_deg * 3.14159265358979 / 180 * n(rng));
      map.insert_depth(f.depth, k, est);
    }
}

}  // namespace gf::mission::test_support
