// Minimum-snap trajectories through way-points (Richter, Bry and Roy, "Polynomial trajectory planning for
// aggressive quadrotor flight in dense indoor environments", ISRR 2013).
//
// A trajectory is piecewise: one 7th-order polynomial per segment and per dimension, in normalised time
// tau = t / T_i in [0, 1]. The coefficients minimise the integral of the squared snap (4th derivative)
// subject to: each segment starts and ends at its way-points; the trajectory starts and ends at rest (1st
// to 3rd derivatives zero); consecutive segments join continuously up to snap (derivatives 1-4). That is
// an equality-constrained QP, solved exactly through its KKT linear system with Eigen; its optimum is in
// fact continuous up to the 6th derivative.
//
// Time allocation: each segment first gets the duration of a rest-to-rest trapezoidal velocity profile
// over its length (from `v_max` and `a_max`); then all durations are rescaled by one factor until the
// sampled speed and acceleration lie within the limits (a uniform time scale s multiplies velocity by
// 1/s and acceleration by 1/s^2, so the loop converges in one or two steps).
//
// Dimensions: any number. The first `translational_dims` (usually 3: x, y, z) share the speed and
// acceleration limits (norm of the vector); the remaining ones (yaw, roll, radians) have their own rate
// limit `angular_rate_max`.
//
//   gf::mission::TrajectoryLimits lim{.v_max = 1.0, .a_max = 1.0};
//   auto traj = gf::mission::plan_min_snap({p0, p1, p2}, lim);
//   for (const auto& s : traj.sample(50.0)) fly(s.t, s.pos);
#pragma once

#include <Eigen/Core>
#include <vector>

namespace gf::mission {

struct TrajectoryLimits {
  double v_max = 1.0;             // m/s, norm of the translational velocity
  double a_max = 1.0;             // m/s^2, norm of the translational acceleration
  double angular_rate_max = 0.8;  // rad/s, each angular dimension
  int translational_dims = 3;     // the first dims that the v/a limits apply to
  double min_segment_s = 0.5;     // shortest segment duration (also for zero-length moves, e.g. yaw only)
};

struct TrajectorySample {
  double t = 0;  // s from the start
  Eigen::VectorXd pos, vel, acc;
};

class Trajectory {
 public:
  Trajectory() = default;
  // Coefficients: coeffs[segment] is (dims x 8), column k multiplies tau^k.
  Trajectory(std::vector<double> durations, std::vector<Eigen::MatrixXd> coeffs);

  int dims() const { return coeffs_.empty() ? 0 : int(coeffs_.front().rows()); }
  int segments() const { return int(durations_.size()); }
  const std::vector<double>& durations() const { return durations_; }
  double duration() const;  // total, s
  // The n-th time derivative (0 = position) at time t (clamped to [0, duration]).
  Eigen::VectorXd eval(double t, int derivative = 0) const;
  // Samples at `rate_hz` from 0 to the end, the end included.
  std::vector<TrajectorySample> sample(double rate_hz) const;
  // Largest sampled norm of the translational velocity / acceleration, and largest angular rate.
  struct Peaks {
    double v = 0, a = 0, angular_rate = 0;
  };
  Peaks peaks(int translational_dims, double rate_hz = 200.0) const;

 private:
  std::vector<double> durations_;
  std::vector<Eigen::MatrixXd> coeffs_;
};

// The min-snap polynomials through `waypoints` with the given segment durations (no time allocation).
// Throws std::invalid_argument for fewer than 2 way-points, a dimension mismatch or a duration <= 0.
Trajectory solve_min_snap(const std::vector<Eigen::VectorXd>& waypoints,
                          const std::vector<double>& durations);

// Time allocation and rescaling as described above, then solve_min_snap.
Trajectory plan_min_snap(const std::vector<Eigen::VectorXd>& waypoints, const TrajectoryLimits& limits);

}  // namespace gf::mission
