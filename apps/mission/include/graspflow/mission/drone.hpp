// The drone model of the mission: body pose, the two flight modes, where the camera and the gripper sit on
// the body, the body's collision box, and odometry that is perfect or noisy.
//
// Frames. Body: x forward, y left, z up (FLU). T_world_body = translation(p) * Rz(yaw) * Ry(-roll), where
// `roll` is the 90-degree turn about the body's lateral axis that takes the drone from tricopter mode
// (roll 0: rotor disc horizontal, camera and arm under the body, looking down) to horizontal mode (roll 90
// deg: the underside faces forward, so camera and arm look along the heading). In both modes `yaw` is the
// heading and the gripper axis (the line its jaws close across, parallel to the grasped cylinder) is the
// body x axis: horizontal along the heading in tricopter mode, vertical in horizontal mode.
//
// Noisy odometry follows the reference drone: the controller flies on noisy odometry, so the true position
// wanders around each set-point. The wander is an Ornstein-Uhlenbeck process (time constant
// `hover_tau_s`) smoothed by a first-order low-pass (`hover_smooth_s`, so it is band-limited), scaled to a
// stationary standard deviation of `hover_sigma_m` per axis and bounded to a norm of `hover_peak_m`. The
// odometry reported to the pipeline is the true pose `odom_delay_ms` earlier plus white noise
// (`odom_sigma_m` per axis, `odom_yaw_sigma_deg` in yaw).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "graspflow/mission/trajectory.hpp"

namespace gf::mission {

enum class Odometry { Perfect, Noisy };
enum class FlightMode { Tricopter, Horizontal };
const char* to_string(Odometry o);
const char* to_string(FlightMode m);
// "perfect" / "noisy"; throws std::invalid_argument naming the valid choices.
Odometry parse_odometry(const std::string& s);

struct DroneModel {
  // Flight
  double v_max_mps = 0.8;
  double a_max_mps2 = 0.8;
  double yaw_rate_max_dps = 45;
  double control_rate_hz = 50;
  double mode_change_s = 3.0;  // the 90-degree roll between the flight modes
  // Body geometry (body frame)
  Eigen::Vector3d body_half_extents_m{0.35, 0.35, 0.08};  // collision box: rotor disc and frame
  Eigen::Vector3d camera_offset_m{0.10, 0.0, -0.05};      // camera centre in the body frame
  Eigen::Vector3d gripper_offset_m{0.0, 0.0, -0.35};      // gripper (arm extended) in the body frame
  double arm_compensation_m = 0.01;                       // the delta arm absorbs +-1 cm of approach depth
  // The delta arm is a translational 3-DOF arm: its gripper reaches up to this far sideways of the offset
  // above (in the body's x-y plane), the same reach that takes it d_max (0.15 m) past a shelf edge. The
  // execution uses it to hold the gripper on the plan while the body wanders; a plan may use the rest
  // (planned_reach_m) to stand the body off furniture beside the object.
  double arm_reach_m = 0.15;
  // Odometry
  Odometry odometry = Odometry::Perfect;
  double hover_tau_s = 1.0;
  double hover_smooth_s = 0.2;
  double hover_sigma_m = 0.023;
  double hover_peak_m = 0.07;
  double odom_delay_ms = 30;
  double odom_sigma_m = 0.01;
  double odom_yaw_sigma_deg = 0.5;

  // T_body_camera: the camera looks along -z of the body; image x = -y (right), image y = -x (backward).
  Eigen::Isometry3d T_body_camera() const;
  TrajectoryLimits limits() const;
  // The sideways reach a grasp plan may use: the arm's reach less the hover wander and odometry noise it
  // must still absorb (perfect odometry: all of it).
  double planned_reach_m() const;
  // The arm's sideways displacements (body x, y) a grasp plan tries, up to `reach_m`: none first, then
  // rings at most 0.05 m apart, eight on each (kArmRing), nearest ring first. The body stands off by
  // minus the displacement.
  static constexpr int kArmRing = 8;
  static std::vector<Eigen::Vector2d> arm_offsets(double reach_m);
  // One line per parameter group, printed by every noisy evaluation.
  std::string describe() const;
};

// A set-point or a pose of the body: position, heading, and the roll between the flight modes (rad).
struct BodyPose {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double yaw = 0;
  double roll = 0;  // 0 tricopter, pi/2 horizontal
  Eigen::Isometry3d T_world_body() const;
  FlightMode mode() const;
  Eigen::VectorXd vec() const;  // (x, y, z, yaw, roll), the trajectory dimensions
  static BodyPose from_vec(const Eigen::VectorXd& v);
};

// An axis-aligned-in-yaw box obstacle (a shelf), world frame.
struct Obstacle {
  std::string id;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  double yaw_deg = 0;
};

// Do two oriented boxes (centre, rotation, half extents) overlap? Separating-axis test.
bool boxes_overlap(const Eigen::Vector3d& ca, const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ha,
                   const Eigen::Vector3d& cb, const Eigen::Matrix3d& Rb, const Eigen::Vector3d& hb);

// The min-snap trajectory the drone flies from `from` through `waypoints` (yaw the short way round, the
// roll at the rate of mode_change_s): what Drone::fly(waypoints) flies, so a planner can check it first.
// No segments when there is nothing to move.
Trajectory plan_flight(const DroneModel& model, const BodyPose& from, const std::vector<BodyPose>& waypoints);

// The simulated drone: flies trajectories at the control rate, integrates the hover wander, keeps the
// history of true poses for the delayed odometry, and counts collisions with obstacles.
class Drone {
 public:
  Drone(const DroneModel& model, const BodyPose& start, uint64_t seed, std::vector<Obstacle> obstacles = {});

  const DroneModel& model() const { return model_; }
  double time_s() const { return t_; }
  int64_t time_ns() const { return int64_t(t_ * 1e9); }
  const BodyPose& setpoint() const { return setpoint_; }
  // The true body pose now: set-point plus wander.
  BodyPose true_pose() const;
  // What the odometry reports now (the true pose odom_delay_ms ago, plus white noise; exact when perfect).
  BodyPose odometry();
  Eigen::Isometry3d true_camera() const;                   // T_world_camera from the true pose
  Eigen::Isometry3d camera_from(const BodyPose& b) const;  // T_world_camera from any body pose
  Eigen::Vector3d gripper_from(const BodyPose& b) const;   // gripper position in the world

  // Fly a min-snap trajectory from the current set-point through `waypoints` (set-points); returns the
  // flight time. The set-points are in the controller's (odometry) frame: with noisy odometry the true
  // pose follows them plus the wander.
  double fly(const std::vector<BodyPose>& waypoints);
  double fly_to(const BodyPose& target) { return fly({target}); }
  // Fly a trajectory made by plan_flight() from the current set-point (an empty one hovers 0.2 s).
  double fly(const Trajectory& traj);
  // Hover in place for `seconds` (lets the wander evolve).
  void hover(double seconds);

  // Collisions: distinct contacts (a contact that lasts many control steps counts once).
  int collisions() const { return collisions_; }
  const std::vector<std::string>& collision_log() const { return collision_log_; }
  // The path flown: true positions at the control rate (for the top-view plot).
  const std::vector<Eigen::Vector3d>& path() const { return path_; }
  double distance_flown_m() const { return distance_; }

 private:
  void step(const BodyPose& sp, double dt);
  Eigen::Vector3d wander() const { return smooth_; }

  DroneModel model_;
  BodyPose setpoint_;
  double t_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d ou_ = Eigen::Vector3d::Zero(), smooth_ = Eigen::Vector3d::Zero();
  std::deque<std::pair<double, BodyPose>> history_;  // (t, true pose), the last ~0.5 s
  std::vector<Obstacle> obstacles_;
  bool in_contact_ = false;
  int collisions_ = 0;
  std::vector<std::string> collision_log_;
  std::vector<Eigen::Vector3d> path_;
  double distance_ = 0;
};

}  // namespace gf::mission
