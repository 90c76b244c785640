// The lawn-mower scan covers the whole scan area with the camera footprint, with overlap between
// neighbouring windows, in boustrophedon order.
#include <gtest/gtest.h>

#include <random>

#include "graspflow/mission/scan.hpp"

using namespace gf::mission;

namespace {
bool covered(const ScanPlan& p, const Eigen::Vector2d& q, double shrink = 1.0) {
  for (const auto& w : p.windows)
    if (std::abs(q.x() - w.x()) <= shrink * p.footprint_m.x() / 2 &&
        std::abs(q.y() - w.y()) <= shrink * p.footprint_m.y() / 2)
      return true;
  return false;
}
}  // namespace

TEST(LawnMower, CoversTheAreaWithOverlap) {
  for (auto area : {std::array<double, 4>{0, 0, 2, 2}, {-1, -2, 4, 3}, {0, 0, 6, 1}, {0, 0, 0.5, 0.5}}) {
    ScanConfig cfg;
    cfg.area = area;
    cfg.altitude_m = 1.6;
    cfg.overlap = 0.3;
    ScanPlan p = plan_lawnmower(cfg);
    EXPECT_NEAR(p.footprint_m.x(), 480.0 / 525 * 1.6, 1e-9);
    EXPECT_NEAR(p.footprint_m.y(), 640.0 / 525 * 1.6, 1e-9);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> ux(area[0], area[2]), uy(area[1], area[3]);
    for (int i = 0; i < 5000; ++i) {
      Eigen::Vector2d q(ux(rng), uy(rng));
      ASSERT_TRUE(covered(p, q)) << "(" << q.transpose() << ") not seen";
    }
    // Corners too.
    for (double x : {area[0], area[2]})
      for (double y : {area[1], area[3]}) EXPECT_TRUE(covered(p, {x, y}));
    // Neighbours overlap by at least the requested fraction.
    for (std::size_t i = 1; i < p.windows.size(); ++i) {
      Eigen::Vector2d d = (p.windows[i] - p.windows[i - 1]).cwiseAbs();
      if (d.x() < 1e-9) {
        EXPECT_LE(d.y(), p.spacing_m.y() + 1e-9);
      }
      if (d.y() < 1e-9) {
        EXPECT_LE(d.x(), p.spacing_m.x() + 1e-9);
      }
    }
  }
}

TEST(LawnMower, BoustrophedonOrderAndHigherSupports) {
  ScanConfig cfg;
  cfg.area = {0, 0, 4, 4};
  ScanPlan p = plan_lawnmower(cfg);
  ASSERT_GE(p.windows.size(), 4u);
  // Consecutive windows are neighbours: the flight never jumps across the area.
  for (std::size_t i = 1; i < p.windows.size(); ++i)
    EXPECT_LE((p.windows[i] - p.windows[i - 1]).norm(), p.spacing_m.norm() + 1e-9);
  // Coverage computed on a shelf top 0.8 m high needs more windows.
  cfg.coverage_height_m = 0.8;
  EXPECT_GT(plan_lawnmower(cfg).windows.size(), p.windows.size());
  cfg.coverage_height_m = 2.0;
  EXPECT_THROW(plan_lawnmower(cfg), std::invalid_argument);
  cfg.coverage_height_m = 0;
  cfg.area = {1, 0, 0, 1};
  EXPECT_THROW(plan_lawnmower(cfg), std::invalid_argument);
}
