#include "flight.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace gf::mission {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Flight::Flight(const DroneModel& model, Drone& drone, const sim::World& w, const FlightConfig& cfg,
               uint64_t seed)
    : model_(model), drone_(drone), use_map_(cfg.use_map) {
  const auto& a = w.drone.scan_area;
  const Eigen::Vector3d start = start_pose(w, model).p;
  BodyPose cruise;  // the body at the scan altitude (tricopter, yaw 0)
  cruise = body_for_camera({start.x(), start.y(), w.drone.scan_altitude_m}, 0, 0);
  const double reach = model.body_half_extents_m.head<2>().norm() + 1.0;
  Eigen::Vector3d lo(std::min(a[0], start.x()) - reach, std::min(a[1], start.y()) - reach, -0.3);
  Eigen::Vector3d hi(std::max(a[2], start.x()) + reach, std::max(a[3], start.y()) + reach,
                     cruise.p.z() + 1.0);
  OccupancyMapConfig mc;
  mc.resolution_m = cfg.map_resolution_m;
  mc.max_range_m = cfg.map_max_range_m;
  mc.pixel_step = cfg.map_pixel_step;
  mc.bounds_min = lo;
  mc.bounds_max = hi;
  map_ = std::make_unique<OccupancyMap>(mc);
  PlannerConfig pc =
      Planner::for_model(model, lo + Eigen::Vector3d(0.5, 0.5, 0.3), hi - Eigen::Vector3d(0.5, 0.5, 0.3));
  pc.bounds_min.z() = model.body_half_extents_m.z();
  pc.bounds_max.z() = cruise.p.z() + 0.3;
  pc.clearance_m = cfg.clearance_m >= 0 ? cfg.clearance_m : Planner::clearance_for(model, mc.resolution_m);
  pc.plan_iterations = cfg.plan_iterations;
  pc.seed = seed;
  planner_ = std::make_unique<Planner>(*map_, model, pc);
  // The scan layer: unknown space above the body's bottom at the scan altitude (less the clearance and a
  // voxel) is free.
  const double layer = cruise.p.z() - model.body_half_extents_m.z() - pc.clearance_m - mc.resolution_m;
  map_->set_unknown_below_z(layer);
  // The launch column.
  const Eigen::Vector3d m = Eigen::Vector3d::Constant(model.body_half_extents_m.head<2>().norm() +
                                                      pc.clearance_m + mc.resolution_m);
  map_->assume_free(
      {start.x() - m.x(), start.y() - m.y(), -0.3},
      {start.x() + m.x(), start.y() + m.y(), cruise.p.z() + model.body_half_extents_m.z() + m.z()});
}

Flight::~Flight() = default;

BodyPose Flight::start_pose(const sim::World& w, const DroneModel& m) {
  BodyPose b;
  b.p = w.drone.start;
  b.p.z() = std::max(b.p.z(), 0.0) + m.body_half_extents_m.z();  // resting on its frame
  return b;
}

std::vector<Obstacle> Flight::obstacles(const sim::World& w) {
  std::vector<Obstacle> o;
  for (std::size_t i = 0; i < w.shelves.size(); ++i)
    o.push_back({"shelf " + std::to_string(i), w.shelves[i].center, w.shelves[i].size, w.shelves[i].yaw_deg});
  return o;
}

BodyPose Flight::body_for_camera(const Eigen::Vector3d& cam, double yaw, double roll) const {
  BodyPose b{Eigen::Vector3d::Zero(), yaw, roll};
  b.p = cam - b.T_world_body().linear() * model_.camera_offset_m;
  return b;
}

BodyPose Flight::body_for_gripper(const Eigen::Vector3d& g, double yaw, double roll) const {
  BodyPose b{Eigen::Vector3d::Zero(), yaw, roll};
  b.p = g - b.T_world_body().linear() * model_.gripper_offset_m;
  return b;
}

std::vector<BodyPose> Flight::bodies_for_gripper(const Eigen::Vector3d& g, double yaw, double roll,
                                                 double reach_m) const {
  const std::vector<Eigen::Vector2d> offsets = DroneModel::arm_offsets(reach_m);
  std::vector<std::pair<double, BodyPose>> poses;
  for (const auto& o : offsets) {
    BodyPose b{Eigen::Vector3d::Zero(), yaw, roll};
    b.p = g - b.T_world_body().linear() * (model_.gripper_offset_m + Eigen::Vector3d(o.x(), o.y(), 0));
    poses.emplace_back(use_map_ && poses.size() > 0 ? clearance(b) : 0.0, b);
  }
  // Each ring (after the centred pose) in order of falling clearance.
  for (auto it = poses.begin() + 1; it != poses.end(); it += DroneModel::kArmRing)
    std::stable_sort(it, it + DroneModel::kArmRing,
                     [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<BodyPose> out;
  for (const auto& [c, b] : poses) out.push_back(b);
  return out;
}

FlightResult Flight::execute(const std::vector<BodyPose>& waypoints) {
  if (!use_map_) {  // unchecked: the drone flies the way-points as given
    ++stats_.flights;
    last_plan_ = "direct, unchecked (no map)";
    drone_.fly(waypoints);
    return {};
  }
  const auto t0 = std::chrono::steady_clock::now();
  FlightPlan f = planner_->plan(drone_.setpoint(), waypoints);
  stats_.plan_ms += ms_since(t0);
  ++stats_.flights;
  last_plan_ = f.ok ? f.how : "refused: " + f.reason;
  if (!f.ok) {
    ++stats_.refused;
    return {false, f.reason};
  }
  if (f.ompl_legs > 0) ++stats_.planned;
  stats_.ompl_legs += f.ompl_legs;
  for (const auto& t : f.pieces) drone_.fly(t);
  return {};
}

FlightResult Flight::fly_safe(const BodyPose& to) {
  const BodyPose& from = drone_.setpoint();
  double z = std::max(from.p.z(), to.p.z());
  std::vector<BodyPose> w;
  if (from.p.z() < z - 0.05) w.push_back({{from.p.x(), from.p.y(), z}, from.yaw, from.roll});
  if ((Eigen::Vector2d(from.p.x(), from.p.y()) - Eigen::Vector2d(to.p.x(), to.p.y())).norm() > 0.02 ||
      std::abs(to.yaw - from.yaw) > 1e-3)
    w.push_back({{to.p.x(), to.p.y(), z}, to.yaw, to.roll});
  w.push_back(to);
  if (w.size() < 2 || !look_ || !use_map_) return execute(w);
  // Transit first when the whole flight is refused: above the goal the camera sees what the descent needs.
  {
    FlightPlan whole = planner_->plan(drone_.setpoint(), w);
    if (whole.ok) return execute(w);
  }
  std::vector<BodyPose> transit(w.begin(), w.end() - 1);
  if (auto r = execute(transit); !r) return r;
  look_();
  return execute({to});
}

FlightResult Flight::fly(const std::vector<BodyPose>& waypoints) {
  if (waypoints.empty()) return {};
  return execute(waypoints);
}

std::string Flight::unsafe(const BodyPose& b) const {
  if (!use_map_) return "";
  Eigen::Vector3d v;
  if (planner_->pose_free(b, &v)) return "";
  return fmt(
      "clearance %.2f m < %.2f m at (%.2f, %.2f, %.2f) yaw %.0f deg (blocked voxel at (%.2f, %.2f, %.2f))",
      clearance(b), required_clearance(), b.p.x(), b.p.y(), b.p.z(), b.yaw * 180 / kPi, v.x(), v.y(), v.z());
}

double Flight::clearance(const BodyPose& b) const {
  return planner_->clearance(b, 0.3);
}

int Flight::choose_yaw(const BodyPose& b, const std::vector<double>& yaws, std::vector<double>* c) const {
  return planner_->choose_yaw(b, yaws, c);
}

void Flight::observe(const sim::Frame& frame, const Eigen::Isometry3d& T_est_camera,
                     const gf::Camera& camera) {
  if (!use_map_) return;
  const auto t0 = std::chrono::steady_clock::now();
  map_->insert_depth(frame.depth, {camera.fx, camera.fy, camera.cx, camera.cy}, T_est_camera);
  stats_.map_ms += ms_since(t0);
  ++stats_.frames;
}

}  // namespace gf::mission
