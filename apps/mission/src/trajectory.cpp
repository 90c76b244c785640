#include "graspflow/mission/trajectory.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gf::mission {
namespace {

constexpr int kCoeffs = 8;  // 7th order
constexpr int kRestDerivs = 3;
constexpr int kContinuity = 4;  // up to snap

// d^n/dtau^n of tau^k, the factor k!/(k-n)!
double falling(int k, int n) {
  double f = 1;
  for (int i = 0; i < n; ++i) f *= double(k - i);
  return f;
}

// Row of the n-th derivative (normalised time) at tau (0 or 1), per coefficient.
Eigen::Matrix<double, 1, kCoeffs> deriv_row(int n, double tau) {
  Eigen::Matrix<double, 1, kCoeffs> r = Eigen::Matrix<double, 1, kCoeffs>::Zero();
  for (int k = n; k < kCoeffs; ++k) r(k) = falling(k, n) * std::pow(tau, k - n);
  return r;
}

}  // namespace

Trajectory::Trajectory(std::vector<double> durations, std::vector<Eigen::MatrixXd> coeffs)
    : durations_(std::move(durations)), coeffs_(std::move(coeffs)) {}

double Trajectory::duration() const {
  double s = 0;
  for (double d : durations_) s += d;
  return s;
}

Eigen::VectorXd Trajectory::eval(double t, int derivative) const {
  if (coeffs_.empty()) return {};
  t = std::clamp(t, 0.0, duration());
  std::size_t i = 0;
  while (i + 1 < durations_.size() && t > durations_[i]) t -= durations_[i++];
  const double T = durations_[i];
  const double tau = std::clamp(t / T, 0.0, 1.0);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(coeffs_[i].rows());
  for (int k = derivative; k < kCoeffs; ++k)
    r += coeffs_[i].col(k) * (falling(k, derivative) * std::pow(tau, k - derivative));
  return r / std::pow(T, derivative);
}

std::vector<TrajectorySample> Trajectory::sample(double rate_hz) const {
  std::vector<TrajectorySample> out;
  if (coeffs_.empty() || rate_hz <= 0) return out;
  const double total = duration(), dt = 1.0 / rate_hz;
  const auto n = std::size_t(std::ceil(total / dt - 1e-9));
  out.reserve(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    double t = std::min(total, double(i) * dt);
    out.push_back({t, eval(t, 0), eval(t, 1), eval(t, 2)});
  }
  return out;
}

Trajectory::Peaks Trajectory::peaks(int translational_dims, double rate_hz) const {
  Peaks p;
  const int td = std::min(translational_dims, dims());
  for (const auto& s : sample(rate_hz)) {
    p.v = std::max(p.v, s.vel.head(td).norm());
    p.a = std::max(p.a, s.acc.head(td).norm());
    for (int d = td; d < dims(); ++d) p.angular_rate = std::max(p.angular_rate, std::abs(s.vel(d)));
  }
  return p;
}

Trajectory solve_min_snap(const std::vector<Eigen::VectorXd>& waypoints,
                          const std::vector<double>& durations) {
  if (waypoints.size() < 2) throw std::invalid_argument("min-snap trajectory: needs at least 2 way-points");
  if (durations.size() + 1 != waypoints.size())
    throw std::invalid_argument("min-snap trajectory: " + std::to_string(waypoints.size()) +
                                " way-points need " + std::to_string(waypoints.size() - 1) +
                                " durations, got " + std::to_string(durations.size()));
  const int dims = int(waypoints.front().size());
  for (const auto& w : waypoints)
    if (int(w.size()) != dims)
      throw std::invalid_argument("min-snap trajectory: way-points differ in dimension");
  for (double T : durations)
    if (!(T > 0) || !std::isfinite(T))
      throw std::invalid_argument("min-snap trajectory: durations must be > 0");

  const int M = int(durations.size()), n = kCoeffs * M;
  // Cost: sum_i integral_0^T_i (d^4 p / dt^4)^2 dt = sum_i T_i^-7 integral_0^1 (d^4 p / dtau^4)^2 dtau.
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < M; ++i) {
    const double w = 1.0 / std::pow(durations[std::size_t(i)], 2 * kContinuity - 1);
    for (int j = kContinuity; j < kCoeffs; ++j)
      for (int k = kContinuity; k < kCoeffs; ++k)
        Q(kCoeffs * i + j, kCoeffs * i + k) =
            w * falling(j, kContinuity) * falling(k, kContinuity) / double(j + k - 2 * kContinuity + 1);
  }
  // Equality constraints A c = b (one b column per dimension).
  const int m = 2 * M + 2 * kRestDerivs + kContinuity * (M - 1);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n), b = Eigen::MatrixXd::Zero(m, dims);
  int row = 0;
  for (int i = 0; i < M; ++i) {
    A.block(row, kCoeffs * i, 1, kCoeffs) = deriv_row(0, 0);
    b.row(row++) = waypoints[std::size_t(i)].transpose();
    A.block(row, kCoeffs * i, 1, kCoeffs) = deriv_row(0, 1);
    b.row(row++) = waypoints[std::size_t(i) + 1].transpose();
  }
  for (int d = 1; d <= kRestDerivs; ++d) {
    A.block(row++, 0, 1, kCoeffs) = deriv_row(d, 0);
    A.block(row++, kCoeffs * (M - 1), 1, kCoeffs) = deriv_row(d, 1);
  }
  for (int i = 0; i + 1 < M; ++i)
    for (int d = 1; d <= kContinuity; ++d) {
      // Rows scaled by T_i^d so that their entries stay O(1).
      const double r = std::pow(durations[std::size_t(i)] / durations[std::size_t(i) + 1], d);
      A.block(row, kCoeffs * i, 1, kCoeffs) = deriv_row(d, 1);
      A.block(row, kCoeffs * (i + 1), 1, kCoeffs) = -r * deriv_row(d, 0);
      ++row;
    }
  // KKT system [Q A'; A 0] [c; lambda] = [0; b].
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = 2 * Q;
  K.topRightCorner(n, m) = A.transpose();
  K.bottomLeftCorner(m, n) = A;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + m, dims);
  rhs.bottomRows(m) = b;
  Eigen::MatrixXd sol = K.fullPivLu().solve(rhs);

  std::vector<Eigen::MatrixXd> coeffs(std::size_t(M), Eigen::MatrixXd(dims, kCoeffs));
  for (int i = 0; i < M; ++i) coeffs[std::size_t(i)] = sol.block(kCoeffs * i, 0, kCoeffs, dims).transpose();
  return Trajectory(durations, std::move(coeffs));
}

Trajectory plan_min_snap(const std::vector<Eigen::VectorXd>& waypoints, const TrajectoryLimits& lim) {
  if (waypoints.size() < 2) throw std::invalid_argument("min-snap trajectory: needs at least 2 way-points");
  if (!(lim.v_max > 0) || !(lim.a_max > 0) || !(lim.angular_rate_max > 0))
    throw std::invalid_argument("min-snap trajectory: limits must be > 0");
  const int td = std::min<int>(lim.translational_dims, int(waypoints.front().size()));
  // Rest-to-rest trapezoid duration over distance d with speed v and acceleration a.
  auto trapezoid = [](double d, double v, double a) {
    return d < v * v / a ? 2 * std::sqrt(d / a) : d / v + v / a;
  };
  std::vector<double> T;
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    Eigen::VectorXd delta = waypoints[i + 1] - waypoints[i];
    double t = trapezoid(delta.head(td).norm(), lim.v_max, lim.a_max);
    for (int d = td; d < int(delta.size()); ++d)
      t = std::max(t, trapezoid(std::abs(delta(d)), lim.angular_rate_max, lim.angular_rate_max));
    T.push_back(std::max(t, lim.min_segment_s));
  }
  Trajectory traj = solve_min_snap(waypoints, T);
  for (int iter = 0; iter < 12; ++iter) {
    auto p = traj.peaks(td);
    double s = std::max({p.v / lim.v_max, std::sqrt(p.a / lim.a_max), p.angular_rate / lim.angular_rate_max});
    if (s <= 1.0 && s >= 0.9) break;
    if (s < 1e-9) break;                        // no motion at all: keep the minimum durations
    s = s > 1.0 ? s * 1.01 : std::max(s, 0.9);  // a little margin for peaks between samples
    bool changed = false;
    for (double& t : T) {
      double nt = std::max(t * s, lim.min_segment_s);
      changed |= nt != t;
      t = nt;
    }
    if (!changed) break;
    traj = solve_min_snap(waypoints, T);
  }
  return traj;
}

}  // namespace gf::mission
