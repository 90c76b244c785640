#include "graspflow/mission/drone.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace gf::mission {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

const char* to_string(Odometry o) {
  return o == Odometry::Noisy ? "noisy" : "perfect";
}
const char* to_string(FlightMode m) {
  return m == FlightMode::Horizontal ? "horizontal" : "tricopter";
}

Odometry parse_odometry(const std::string& s) {
  if (s == "perfect") return Odometry::Perfect;
  if (s == "noisy") return Odometry::Noisy;
  throw std::invalid_argument("unknown odometry mode `" + s + "` (choices: perfect, noisy)");
}

Eigen::Isometry3d DroneModel::T_body_camera() const {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();  // image x
  R.col(1) = -Eigen::Vector3d::UnitX();  // image y
  R.col(2) = -Eigen::Vector3d::UnitZ();  // optical axis
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = camera_offset_m;
  return T;
}

TrajectoryLimits DroneModel::limits() const {
  TrajectoryLimits l;
  l.v_max = v_max_mps;
  l.a_max = a_max_mps2;
  l.angular_rate_max = yaw_rate_max_dps * kDeg;
  l.translational_dims = 3;
  return l;
}

double DroneModel::planned_reach_m() const {
  // Noisy: the arm also holds the gripper through the hover wander and the odometry's noise (3 sigma),
  // the same allowance as the planner's clearance.
  return std::max(0.0, arm_reach_m - (odometry == Odometry::Noisy ? hover_peak_m + 3 * odom_sigma_m : 0.0));
}

std::vector<Eigen::Vector2d> DroneModel::arm_offsets(double reach_m) {
  std::vector<Eigen::Vector2d> out{Eigen::Vector2d::Zero()};
  const int rings = reach_m > 1e-9 ? int(std::ceil(reach_m / 0.05 - 1e-9)) : 0;
  for (int r = 1; r <= rings; ++r)
    for (int k = 0; k < kArmRing; ++k) {
      const double a = k * 2 * M_PI / kArmRing, d = reach_m * r / rings;
      out.emplace_back(d * std::cos(a), d * std::sin(a));
    }
  return out;
}

std::string DroneModel::describe() const {
  char buf[512];
  if (odometry == Odometry::Perfect) {
    std::snprintf(buf, sizeof buf,
                  "drone model: odometry perfect; v_max %.2f m/s, a_max %.2f m/s^2, control %.0f Hz",
                  v_max_mps, a_max_mps2, control_rate_hz);
  } else {
    std::snprintf(
        buf, sizeof buf,
        "drone model: odometry noisy; hover wander OU tau %.2f s, low-pass %.2f s, sigma %.1f cm/axis, "
        "peak %.1f cm; odometry delay %.0f ms, white noise %.1f cm/axis, %.2f deg yaw; v_max %.2f m/s, "
        "a_max %.2f m/s^2, control %.0f Hz",
        hover_tau_s, hover_smooth_s, hover_sigma_m * 100, hover_peak_m * 100, odom_delay_ms,
        odom_sigma_m * 100, odom_yaw_sigma_deg, v_max_mps, a_max_mps2, control_rate_hz);
  }
  return buf;
}

Eigen::Isometry3d BodyPose::T_world_body() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p;
  T.linear() =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-roll, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  return T;
}

FlightMode BodyPose::mode() const {
  return roll > kPi / 4 ? FlightMode::Horizontal : FlightMode::Tricopter;
}

Eigen::VectorXd BodyPose::vec() const {
  Eigen::VectorXd v(5);
  v << p.x(), p.y(), p.z(), yaw, roll;
  return v;
}

BodyPose BodyPose::from_vec(const Eigen::VectorXd& v) {
  return {v.head<3>(), v(3), v(4)};
}

bool boxes_overlap(const Eigen::Vector3d& ca, const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ha,
                   const Eigen::Vector3d& cb, const Eigen::Matrix3d& Rb, const Eigen::Vector3d& hb) {
  const Eigen::Vector3d d = cb - ca;
  auto separated = [&](const Eigen::Vector3d& axis) {
    double n = axis.norm();
    if (n < 1e-9) return false;  // parallel edges: covered by the face axes
    Eigen::Vector3d u = axis / n;
    double ra = 0, rb = 0;
    for (int i = 0; i < 3; ++i) {
      ra += ha(i) * std::abs(Ra.col(i).dot(u));
      rb += hb(i) * std::abs(Rb.col(i).dot(u));
    }
    return std::abs(d.dot(u)) > ra + rb;
  };
  for (int i = 0; i < 3; ++i)
    if (separated(Ra.col(i)) || separated(Rb.col(i))) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separated(Ra.col(i).cross(Rb.col(j)))) return false;
  return true;
}

Drone::Drone(const DroneModel& model, const BodyPose& start, uint64_t seed, std::vector<Obstacle> obstacles)
    : model_(model), setpoint_(start), rng_(seed), obstacles_(std::move(obstacles)) {
  if (!(model_.control_rate_hz > 0)) throw std::invalid_argument("drone model: control_rate_hz must be > 0");
  // Burn in the wander so that it starts from its stationary distribution, without counting the time.
  if (model_.odometry == Odometry::Noisy) {
    const double dt = 1.0 / model_.control_rate_hz;
    for (int i = 0; i < int(10 * model_.hover_tau_s / dt); ++i) step(setpoint_, dt);
    t_ = 0;
    history_.clear();
    path_.clear();
    distance_ = 0;
  }
  history_.emplace_back(0.0, true_pose());
  path_.push_back(true_pose().p);
}

BodyPose Drone::true_pose() const {
  BodyPose b = setpoint_;
  b.p += wander();
  return b;
}

Eigen::Isometry3d Drone::camera_from(const BodyPose& b) const {
  return b.T_world_body() * model_.T_body_camera();
}
Eigen::Isometry3d Drone::true_camera() const {
  return camera_from(true_pose());
}
Eigen::Vector3d Drone::gripper_from(const BodyPose& b) const {
  return b.T_world_body() * model_.gripper_offset_m;
}

BodyPose Drone::odometry() {
  if (model_.odometry == Odometry::Perfect) return true_pose();
  // The true pose odom_delay_ms ago, interpolated in the history.
  const double when = t_ - model_.odom_delay_ms * 1e-3;
  BodyPose b = history_.front().second;
  for (std::size_t i = 1; i < history_.size(); ++i) {
    if (history_[i].first < when) continue;
    const auto& [t0, b0] = history_[i - 1];
    const auto& [t1, b1] = history_[i];
    double a = t1 > t0 ? std::clamp((when - t0) / (t1 - t0), 0.0, 1.0) : 1.0;
    b.p = b0.p + a * (b1.p - b0.p);
    b.yaw = b0.yaw + a * (b1.yaw - b0.yaw);
    b.roll = b0.roll + a * (b1.roll - b0.roll);
    break;
  }
  if (history_.back().first < when) b = history_.back().second;
  for (int i = 0; i < 3; ++i) b.p(i) += model_.odom_sigma_m * normal_(rng_);
  b.yaw += model_.odom_yaw_sigma_deg * kDeg * normal_(rng_);
  return b;
}

void Drone::step(const BodyPose& sp, double dt) {
  setpoint_ = sp;
  t_ += dt;
  if (model_.odometry == Odometry::Noisy) {
    const double tau = model_.hover_tau_s, ts = model_.hover_smooth_s;
    const double a = std::exp(-dt / tau);
    const double sigma_ou =
        model_.hover_sigma_m * std::sqrt((tau + ts) / tau);  // Var(low-passed) = s^2 tau/(tau+ts)
    for (int i = 0; i < 3; ++i) ou_(i) = a * ou_(i) + sigma_ou * std::sqrt(1 - a * a) * normal_(rng_);
    smooth_ += (ou_ - smooth_) * (ts > 0 ? 1 - std::exp(-dt / ts) : 1.0);
    const double n = smooth_.norm();
    if (n > model_.hover_peak_m) smooth_ *= model_.hover_peak_m / n;
  }
  const BodyPose now = true_pose();
  history_.emplace_back(t_, now);
  while (history_.size() > 2 && history_.front().first < t_ - 0.5) history_.pop_front();
  if (!path_.empty()) distance_ += (now.p - path_.back()).norm();
  path_.push_back(now.p);

  // Collisions of the body box with the obstacles.
  const Eigen::Isometry3d T = now.T_world_body();
  bool contact = false;
  std::string what;
  for (const auto& o : obstacles_) {
    Eigen::Matrix3d R = Eigen::AngleAxisd(o.yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (boxes_overlap(T.translation(), T.linear(), model_.body_half_extents_m, o.center, R, o.size / 2)) {
      contact = true;
      what = o.id;
      break;
    }
  }
  if (contact && !in_contact_) {
    ++collisions_;
    char buf[160];
    std::snprintf(buf, sizeof buf, "t=%.2f s: body hit `%s` at (%.2f, %.2f, %.2f)", t_, what.c_str(),
                  now.p.x(), now.p.y(), now.p.z());
    collision_log_.push_back(buf);
  }
  in_contact_ = contact;
}

Trajectory plan_flight(const DroneModel& model, const BodyPose& from,
                       const std::vector<BodyPose>& waypoints) {
  std::vector<Eigen::VectorXd> w{from.vec()};
  for (const auto& b : waypoints) {
    Eigen::VectorXd v = b.vec();
    // Turn the short way round in yaw.
    double dy = std::remainder(v(3) - w.back()(3), 2 * kPi);
    v(3) = w.back()(3) + dy;
    if ((v - w.back()).norm() > 1e-9) w.push_back(v);
  }
  if (w.size() < 2) return {};
  TrajectoryLimits lim = model.limits();
  // The roll between the modes is slow: its rate limit follows mode_change_s.
  const double roll_rate =
      (kPi / 2) / std::max(0.5, model.mode_change_s) * 1.875;  // peak of a rest-to-rest poly
  lim.angular_rate_max = std::min(lim.angular_rate_max, std::max(roll_rate, 1e-3));
  return plan_min_snap(w, lim);
}

double Drone::fly(const std::vector<BodyPose>& waypoints) {
  if (waypoints.empty()) return 0;
  return fly(plan_flight(model_, setpoint_, waypoints));
}

double Drone::fly(const Trajectory& traj) {
  if (traj.segments() == 0) {
    hover(0.2);
    return 0.2;
  }
  const double dt = 1.0 / model_.control_rate_hz;
  const double T = traj.duration();
  for (double t = dt; t < T + dt / 2; t += dt) step(BodyPose::from_vec(traj.eval(std::min(t, T))), dt);
  setpoint_.yaw = std::remainder(setpoint_.yaw, 2 * kPi);
  hover(0.3);  // settle
  return T + 0.3;
}

void Drone::hover(double seconds) {
  const double dt = 1.0 / model_.control_rate_hz;
  const BodyPose sp = setpoint_;
  for (double t = 0; t < seconds - 1e-9; t += dt) step(sp, dt);
}

}  // namespace gf::mission
