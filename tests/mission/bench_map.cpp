// bench_map: the cost of the occupancy map's body check with each column's blocked part an octagon (its
// x-y extent cut by its extents along the diagonals, `diagonal_extents`) against the x-y rectangle alone,
// the baseline, in the same process. A room of three shelves at 20, 45 and 70 deg of yaw is surveyed
// from above; 4,000 body poses (level, random yaw) lie 0-0.3 m from a shelf's face. Each round times
// `box_clearance` (search 0.3 m) and `box_blocked` (clearance 0.10 m) over every pose, alternating the
// two maps; a figure is the quietest round's mean per call.
//   map_box_clearance_us, map_box_clearance_axes_us, map_box_clearance_cost_ratio
//   map_box_blocked_us, map_box_blocked_axes_us, map_box_blocked_cost_ratio
//   map_clearance_gain_mm_mean: how much farther the octagons put the nearest surface, over the poses
//   whose clearance is under 0.3 m.
#include <algorithm>
#include <chrono>
#include <random>

#include "bench_figures.hpp"
#include "test_map_env.hpp"

using namespace gf::mission;
using test_support::room_config;
using test_support::scan_world;
using test_support::shelf;

int main() {
  constexpr double kPi = 3.14159265358979323846;
  gf::sim::World w;
  w.shelves.push_back(shelf({0.4, -0.8, 0.4}, {0.5, 0.9, 0.8}, 20));
  w.shelves.push_back(shelf({1.6, 0.0, 0.3}, {0.4, 1.0, 0.6}, 45));
  w.shelves.push_back(shelf({0.5, 0.9, 0.5}, {0.6, 0.6, 1.0}, 70));
  OccupancyMapConfig cfg = room_config();
  OccupancyMap octagons(cfg);
  cfg.diagonal_extents = false;
  OccupancyMap axes(cfg);
  for (OccupancyMap* m : {&octagons, &axes}) scan_world(w, *m, -0.6, 2.4, -1.6, 1.6, 1.6, 0.4);

  // Body poses beside the faces: a point on a face, pushed out along its normal by the body's half
  // width and 0-0.3 m, at a random yaw and a height below the tops.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Vector3d h(0.35, 0.35, 0.08);
  std::vector<OrientedBox> poses;
  while (poses.size() < 4000) {
    const auto& s = w.shelves[std::size_t(u(rng) * 3) % 3];
    // One of the four faces: its outward normal and its half length, in the shelf's frame.
    const int side = int(u(rng) * 4) % 4;
    const Eigen::Vector2d normal[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    const Eigen::Vector2d n = Eigen::Rotation2Dd(s.yaw_deg * kPi / 180).toRotationMatrix() * normal[side];
    const Eigen::Vector2d t(-n.y(), n.x());
    const double half_n = s.size(side / 2) / 2, half_t = s.size(1 - side / 2) / 2;
    const Eigen::Vector2d p =
        s.center.head<2>() + half_n * n + (2 * u(rng) - 1) * half_t * t + (0.35 + 0.3 * u(rng)) * n;
    const double yaw = 2 * kPi * u(rng);
    OrientedBox b{
        {p.x(), p.y(), 0.3}, Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), h};
    poses.push_back(b);
  }

  using clk = std::chrono::steady_clock;
  auto time_us = [&](const OccupancyMap& m, bool clearance) {
    double sink = 0;
    const auto t0 = clk::now();
    for (const auto& b : poses) sink += clearance ? m.box_clearance(b, 0.3) : double(m.box_blocked(b, 0.10));
    const double us =
        std::chrono::duration<double, std::micro>(clk::now() - t0).count() / double(poses.size());
    return sink >= 0 ? us : -us;  // (keeps the calls)
  };
  double best[2][2] = {{1e30, 1e30}, {1e30, 1e30}};  // [octagons / axes][clearance / blocked]
  for (int round = 0; round < 5; ++round)
    for (int k = 0; k < 2; ++k)
      for (int m = 0; m < 2; ++m)
        best[m][k] = std::min(best[m][k], time_us(m == 0 ? octagons : axes, k == 0));

  double gain = 0;
  int near = 0;
  for (const auto& b : poses) {
    const double da = axes.box_clearance(b, 0.3);
    if (da >= 0.3) continue;
    gain += octagons.box_clearance(b, 0.3) - da;
    ++near;
  }
  nlohmann::json fig;
  fig["map_box_clearance_us"] = best[0][0];
  fig["map_box_clearance_axes_us"] = best[1][0];
  fig["map_box_clearance_cost_ratio"] = best[0][0] / best[1][0];
  fig["map_box_blocked_us"] = best[0][1];
  fig["map_box_blocked_axes_us"] = best[1][1];
  fig["map_box_blocked_cost_ratio"] = best[0][1] / best[1][1];
  fig["map_clearance_gain_mm_mean"] = near ? 1000 * gain / near : 0.0;
  fig["map_bench_poses_near"] = near;
  gf::bench::write_figures("bench_map", fig);
  return 0;
}
