// Minimum-snap trajectories: through the way-points, at rest at both ends, continuous up to snap (and, as
// the optimum of the QP must be, up to the 6th derivative), within the speed and acceleration limits.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "graspflow/mission/trajectory.hpp"

using gf::mission::plan_min_snap;
using gf::mission::solve_min_snap;
using gf::mission::Trajectory;
using gf::mission::TrajectoryLimits;

namespace {

std::vector<Eigen::VectorXd> random_waypoints(int n, int dims, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Eigen::VectorXd> w;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd v(dims);
    for (int d = 0; d < dims; ++d) v(d) = u(rng);
    w.push_back(v);
  }
  return w;
}

// Time at the start of each segment.
std::vector<double> knots(const Trajectory& t) {
  std::vector<double> k{0};
  for (double d : t.durations()) k.push_back(k.back() + d);
  return k;
}

// The n-th derivative just before and just after an interior knot, evaluated from each segment's polynomial.
double jump(const Trajectory& t, double knot, int n) {
  const double eps = 1e-7;
  return (t.eval(knot - eps, n) - t.eval(knot + eps, n)).cwiseAbs().maxCoeff();
}

}  // namespace

TEST(MinSnap, PassesThroughWaypointsAtRestAtTheEnds) {
  auto w = random_waypoints(6, 4, 1);
  Trajectory t = plan_min_snap(w, TrajectoryLimits{});
  auto k = knots(t);
  ASSERT_EQ(t.segments(), 5);
  for (std::size_t i = 0; i < w.size(); ++i)
    EXPECT_LT((t.eval(k[i]) - w[i]).norm(), 1e-6) << "way-point " << i;
  for (int n = 1; n <= 3; ++n) {
    EXPECT_LT(t.eval(0, n).norm(), 1e-6) << "derivative " << n << " at the start";
    EXPECT_LT(t.eval(t.duration(), n).norm(), 1e-6) << "derivative " << n << " at the end";
  }
}

TEST(MinSnap, ContinuousUpToSnapAndOptimalUpToSixthDerivative) {
  auto w = random_waypoints(7, 3, 2);
  // Unequal durations stress the continuity constraints.
  Trajectory t = solve_min_snap(w, {1.0, 2.5, 0.7, 1.8, 3.0, 1.2});
  auto k = knots(t);
  for (std::size_t i = 1; i + 1 < k.size(); ++i) {
    for (int n = 0; n <= 4; ++n) {
      double scale = std::max(1.0, t.eval(k[i], n).cwiseAbs().maxCoeff());
      EXPECT_LT(jump(t, k[i], n) / scale, 1e-4) << "derivative " << n << " at knot " << i;
    }
    // Derivatives 5 and 6 are not constrained; they are continuous only because the QP found the optimum
    // (Euler-Lagrange: the optimal spline is C6 at free interior knots).
    for (int n = 5; n <= 6; ++n) {
      double scale = std::max(1.0, t.eval(k[i], n).cwiseAbs().maxCoeff());
      EXPECT_LT(jump(t, k[i], n) / scale, 1e-3) << "derivative " << n << " at knot " << i;
    }
  }
}

TEST(MinSnap, SnapIsLowerThanAnyPerturbedFeasibleTrajectory) {
  // Two segments: the interior velocity is the free variable; moving it away from the optimum costs snap.
  std::vector<Eigen::VectorXd> w{Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 1.0),
                                 Eigen::VectorXd::Constant(1, 3.0)};
  Trajectory t = solve_min_snap(w, {1.0, 1.5});
  auto snap_cost = [](const Trajectory& tr) {
    double c = 0, dt = 1e-3;
    for (double s = 0; s < tr.duration(); s += dt) c += tr.eval(s, 4).squaredNorm() * dt;
    return c;
  };
  // A C4 but non-optimal alternative: each segment its own rest-to-rest polynomial (zero velocity at the
  // knot).
  Trajectory a = solve_min_snap({w[0], w[1]}, {1.0});
  Trajectory b = solve_min_snap({w[1], w[2]}, {1.5});
  EXPECT_LT(snap_cost(t), snap_cost(a) + snap_cost(b));
}

TEST(MinSnap, TimeAllocationRespectsLimits) {
  for (uint64_t seed = 10; seed < 20; ++seed) {
    auto w = random_waypoints(5, 5, seed);  // x, y, z, yaw, roll
    TrajectoryLimits lim;
    lim.v_max = 0.8;
    lim.a_max = 0.6;
    lim.angular_rate_max = 0.7;
    Trajectory t = plan_min_snap(w, lim);
    auto p = t.peaks(3, 1000.0);  // finer than the planner's own check
    EXPECT_LE(p.v, lim.v_max * 1.01) << "seed " << seed;
    EXPECT_LE(p.a, lim.a_max * 1.01) << "seed " << seed;
    EXPECT_LE(p.angular_rate, lim.angular_rate_max * 1.01) << "seed " << seed;
    // And not needlessly slow: one of the limits is nearly reached.
    double use = std::max({p.v / lim.v_max, p.a / lim.a_max, p.angular_rate / lim.angular_rate_max});
    EXPECT_GT(use, 0.8) << "seed " << seed;
  }
}

TEST(MinSnap, SampledAtTheControlRate) {
  auto w = random_waypoints(3, 3, 5);
  Trajectory t = plan_min_snap(w, TrajectoryLimits{});
  auto s = t.sample(50.0);
  ASSERT_GE(s.size(), 2u);
  EXPECT_NEAR(s[1].t - s[0].t, 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(s.back().t, t.duration());
  EXPECT_LT((s.back().pos - w.back()).norm(), 1e-6);
}

TEST(MinSnap, BadInputIsAClearError) {
  std::vector<Eigen::VectorXd> one{Eigen::Vector3d::Zero()};
  EXPECT_THROW(plan_min_snap(one, TrajectoryLimits{}), std::invalid_argument);
  std::vector<Eigen::VectorXd> two{Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()};
  EXPECT_THROW(solve_min_snap(two, {0.0}), std::invalid_argument);
  EXPECT_THROW(solve_min_snap(two, {1.0, 1.0}), std::invalid_argument);
}
