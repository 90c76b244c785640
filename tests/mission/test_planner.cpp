// The checked planner against maps built from simulated depth frames: a path around a shelf that is
// collision-free against the world's TRUE shelves (the planner only saw the map), a refusal with its
// reason when the goal is boxed in, the yaw that makes a tight pose safe, and a trajectory check that
// cannot step over a thin wall.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "graspflow/mission/drone.hpp"
#include "graspflow/mission/planner.hpp"
#include "test_map_env.hpp"

using namespace gf::mission;
using test_support::scan_world;
using test_support::shelf;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

// The planner's rooms are wider and their scan layer higher than the map tests'.
OccupancyMapConfig room_config() {
  return test_support::room_config({-1, -2.5, -0.2}, {3, 2.5, 2.4}, 1.6);
}

PlannerConfig planner_config(const DroneModel& m) {
  PlannerConfig p = Planner::for_model(m, {-0.6, -2.0, 0.1}, {2.6, 2.0, 2.0});
  // The iteration count decides a plan; the 2 s wall-time cap only guards a flight. Here it made the tests
  // depend on the machine: under ASan on the loaded 2-core machine it stopped RRT-Connect after 16 of 3000
  // iterations ("no path found in 16 RRT-Connect iterations"). A cap no run reaches keeps the tests counted.
  p.plan_time_s = 600;
  return p;
}

// Smallest distance over the flight between the (not inflated) body and the true shelves: the largest
// inflation of the body for which no sample overlaps any shelf, found to 5 mm (0 if one overlaps).
double true_clearance(const std::vector<Trajectory>& pieces, const DroneModel& m, const gf::sim::World& w) {
  double lo = 0, hi = 0.3;
  auto overlaps = [&](double inflate) {
    for (const auto& t : pieces)
      for (const auto& s : t.sample(200.0)) {
        const Eigen::Isometry3d T = BodyPose::from_vec(s.pos).T_world_body();
        for (const auto& sh : w.shelves) {
          Eigen::Matrix3d R =
              Eigen::AngleAxisd(sh.yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          if (boxes_overlap(T.translation(), T.linear(), m.body_half_extents_m.array() + inflate, sh.center,
                            R, sh.size / 2))
            return true;
        }
      }
    return false;
  };
  if (overlaps(0)) return 0;
  while (hi - lo > 0.005) {
    const double mid = (lo + hi) / 2;
    (overlaps(mid) ? hi : lo) = mid;
  }
  return lo;
}

// A tall shelf (random size and yaw) between two poses at 0.7 m: the direct line is blocked, the planned
// flight goes round and keeps the clearance from the true shelf (less the map's voxel).
TEST(Planner, PathAroundAShelfClearsTheTrueShelf) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (Odometry odo : {Odometry::Perfect, Odometry::Noisy}) {
    for (int k = 0; k < 3; ++k) {
      DroneModel m;
      m.odometry = odo;
      gf::sim::World w;
      w.shelves.push_back(shelf({1.0, 0.2 * (u(rng) - 0.5), 0.65},
                                {0.3 + 0.3 * u(rng), 1.0 + 0.4 * u(rng), 1.3}, 30 * (u(rng) - 0.5)));
      OccupancyMap map(room_config());
      scan_world(w, map, -0.4, 2.4, -1.6, 1.6, 1.7, 0.4, odo == Odometry::Noisy ? 0.01 : 0,
                 odo == Odometry::Noisy ? 0.5 : 0, 20 + k);
      PlannerConfig pc = planner_config(m);
      pc.seed = 3 + k;
      Planner planner(map, m, pc);
      const BodyPose from{{-0.2, 0, 0.7}, 0, 0}, to{{2.2, 0, 0.7}, 0.5, 0};
      SCOPED_TRACE(::testing::Message() << to_string(odo) << " room " << k << ": shelf yaw "
                                        << w.shelves[0].yaw_deg << " size " << w.shelves[0].size.transpose());
      EXPECT_FALSE(planner.check(plan_flight(m, from, {to})).free);  // the direct line crosses the shelf
      FlightPlan f = planner.plan(from, {to});
      ASSERT_TRUE(f.ok) << f.reason;
      EXPECT_GE(f.ompl_legs, 1);
      // Every piece checked free in the map, and the flight ends at the goal.
      for (const auto& t : f.pieces) EXPECT_TRUE(planner.check(t).free);
      const BodyPose end = BodyPose::from_vec(f.pieces.back().eval(f.pieces.back().duration()));
      EXPECT_LT((end.p - to.p).norm(), 1e-6);
      EXPECT_NEAR(std::remainder(end.yaw - to.yaw, 2 * kPi), 0, 1e-6);
      EXPECT_GE(true_clearance(f.pieces, m, w), pc.clearance_m - map.resolution()) << f.how;
    }
  }
}

// A goal between two shelves whose gap is narrower than the body plus its clearance: refused, and the
// reason quotes the clearance found against the one needed.
TEST(Planner, RefusesAGoalBoxedIn) {
  DroneModel m;
  m.odometry = Odometry::Noisy;
  gf::sim::World w;
  const double gap = 0.80;  // body 0.70 wide: 0.05 m each side < 0.10 m
  w.shelves.push_back(shelf({1.0, -(gap / 2 + 0.3), 0.5}, {1.2, 0.6, 1.0}));
  w.shelves.push_back(shelf({1.0, +(gap / 2 + 0.3), 0.5}, {1.2, 0.6, 1.0}));
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.6, 1.6, 1.7, 0.4, 0.01, 0.5);
  Planner planner(map, m, planner_config(m));
  const BodyPose from{{-0.2, 0, 1.5}, 0, 0}, down{{1.0, 0, 0.6}, 0, 0};
  FlightPlan f = planner.plan(from, {{{1.0, 0, 1.5}, 0, 0}, down});
  ASSERT_FALSE(f.ok);
  EXPECT_NE(f.reason.find("clearance"), std::string::npos) << f.reason;
  const double c = planner.clearance(down);
  EXPECT_LT(c, planner.config().clearance_m);
  EXPECT_NEAR(c, 0.05, 0.05 + 1e-9);  // the true gap each side, within a voxel
  char want[64];
  std::snprintf(want, sizeof want, "clearance %.2f m < %.2f m", c, planner.config().clearance_m);
  EXPECT_NE(f.reason.find(want), std::string::npos) << f.reason;
}

// The same gap at 1.04 m: the square body fits heading along the gap (0.17 m each side) but not at 30 or
// 45 deg (its corner reaches 0.48 and 0.49 m): choose_yaw picks the one that is safe; the 45 deg goal is
// refused.
TEST(Planner, ChosenYawMakesATightPoseSafe) {
  DroneModel m;
  m.odometry = Odometry::Noisy;
  gf::sim::World w;
  const double gap = 1.04;
  w.shelves.push_back(shelf({1.0, -(gap / 2 + 0.3), 0.5}, {1.2, 0.6, 1.0}));
  w.shelves.push_back(shelf({1.0, +(gap / 2 + 0.3), 0.5}, {1.2, 0.6, 1.0}));
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.6, 1.6, 1.7, 0.4, 0.01, 0.5);
  Planner planner(map, m, planner_config(m));
  const BodyPose tight{{1.0, 0, 0.6}, 45 * kDeg, 0};
  std::vector<double> cl;
  const int k = planner.choose_yaw(tight, {45 * kDeg, 30 * kDeg, 0.0}, &cl);
  ASSERT_EQ(k, 2) << "clearances " << cl[0] << ", " << cl[1] << ", " << cl[2];
  EXPECT_LT(cl[0], planner.config().clearance_m);
  EXPECT_GE(cl[2], planner.config().clearance_m);
  const BodyPose from{{-0.2, 0, 1.5}, 0, 0};
  EXPECT_FALSE(planner.plan(from, {{{1.0, 0, 1.5}, 45 * kDeg, 0}, tight}).ok);
  BodyPose safe = tight;
  safe.yaw = 0;
  FlightPlan f = planner.plan(from, {{{1.0, 0, 1.5}, 0, 0}, safe});
  ASSERT_TRUE(f.ok) << f.reason;
  EXPECT_GE(true_clearance(f.pieces, m, w), planner.config().clearance_m - map.resolution());
}

// Where the drone is may be closer to what the map holds than a search's states may come (the clearance
// plus half a voxel): a pose it flew to at the clearance, a voxel seen since. The search must still start
// there, at any yaw. Starts beside a shelf, free at the clearance but not at the search's margin, at
// random yaws; the goal behind the shelf needs a search. Before the excuse covered a voxel's corner, a
// yawed start (seed 4242's world 5, at 45 deg) was refused with "no path found in 0 RRT-Connect iterations
// (Invalid start)".
TEST(Planner, ASearchStartsWhereTheDroneIsAtAnyYaw) {
  DroneModel m;
  gf::sim::World w;
  w.shelves.push_back(shelf({1.0, 0, 0.65}, {0.4, 1.0, 1.3}));  // face at x = 0.8
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.6, 1.6, 1.7, 0.4);
  PlannerConfig pc = planner_config(m);
  pc.plan_iterations = 3000;
  Planner planner(map, m, pc);
  const double cl = planner.config().clearance_m, margin = cl + map.resolution() / 2;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  int tried = 0;
  for (int k = 0; k < 4000 && tried < 12; ++k) {
    const double yaw = 90 * kDeg * u(rng);
    BodyPose from{{0.8 - 0.35 - 0.2 * u(rng), 0.5 * (u(rng) - 0.5), 0.7}, yaw, 0};
    const double c = planner.clearance(from);
    if (c < cl || c >= margin) continue;
    ++tried;
    const BodyPose to{{1.9, 0, 0.7}, 0, 0};
    FlightPlan f = planner.plan(from, {to});
    EXPECT_TRUE(f.ok) << "start " << from.p.transpose() << " yaw " << yaw / kDeg << " deg, clearance " << c
                      << ": " << f.reason;
    EXPECT_EQ(f.reason.find("Invalid start"), std::string::npos) << f.reason;
  }
  EXPECT_EQ(tried, 12);
}

// A thin wall (one voxel) across a fast straight flight: the dense sampling cannot step over it.
TEST(Planner, CheckCannotStepOverAThinWall) {
  DroneModel m;
  gf::sim::World w;
  w.shelves.push_back(shelf({1.0, 0, 0.6}, {0.04, 2.0, 1.2}));
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.6, 1.6, 1.7, 0.3);
  Planner planner(map, m, planner_config(m));
  m.v_max_mps = 3;
  m.a_max_mps2 = 3;
  Trajectory t = plan_flight(m, {{-0.2, 0, 0.6}, 0, 0}, {{{2.2, 0, 0.6}, 0, 0}});
  TrajectoryCheck c = planner.check(t);
  EXPECT_FALSE(c.free);
  EXPECT_NEAR(c.voxel.x(), 1.0, 0.1);
  EXPECT_GT(c.samples, int(2.4 / (0.5 * map.resolution())) / 2);
}

}  // namespace
