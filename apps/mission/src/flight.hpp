// The mission's flight: the body poses that put the camera or the gripper at a point, the occupancy map
// built from every depth frame the drone perceives, and every flight the state machine asks for, checked
// against that map and planned around what blocks it (planner.hpp). The world's shelves are the drone's
// collision boxes for scoring only: nothing here reads them.
//
// The map (occupancy_map.hpp) gets every frame through observe(), with the camera pose the odometry gives.
// Unknown space counts as blocked below the scan layer: the bottom of the body at the scan altitude, less
// the clearance and a voxel (the layer the lawn-mower flies in is free unless seen occupied). Before
// take-off the launch column (the body at the start and the column above it to the scan layer) is
// declared free: the drone stands there and climbs straight up into space nobody has seen yet.
//
// With FlightConfig::use_map off (--no-map) nothing is checked and no map is built: every
// flight is flown as asked, as before the map existed.
//
// A refused flight leaves the drone where it was (set-point unchanged) and says why, in words a person can
// check against the map: the goal's clearance against the one required, or where no path was found.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "graspflow/mission/drone.hpp"
#include "graspflow/mission/occupancy_map.hpp"
#include "graspflow/mission/planner.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "graspflow/stages/sim/world.hpp"
#include "graspflow/stages/types.hpp"

namespace gf::mission {

// The outcome of a flight request: ok, or refused with a reason a person can check (then the drone has not
// moved: it still holds its set-point).
struct FlightResult {
  bool ok = true;
  std::string reason;
  explicit operator bool() const { return ok; }
};

// Figures of one mission's map and planner (for the report and the benchmark).
struct FlightStats {
  int frames = 0, flights = 0, planned = 0, ompl_legs = 0, refused = 0;
  double map_ms = 0, plan_ms = 0;  // wall time inserting frames / checking and planning
};

class Flight {
 public:
  // `world` gives the drone's start, scan area and altitude only; `seed` the planner's.
  Flight(const DroneModel& model, Drone& drone, const sim::World& world, const FlightConfig& cfg,
         uint64_t seed);
  ~Flight();

  // The body resting on its frame at the world's start.
  static BodyPose start_pose(const sim::World& w, const DroneModel& m);
  // The world's shelves as the drone's collision boxes (scoring only: the mission never reads them).
  static std::vector<Obstacle> obstacles(const sim::World& w);

  // Body pose that puts the camera at `cam` with heading `yaw` and mode roll `roll`.
  BodyPose body_for_camera(const Eigen::Vector3d& cam, double yaw, double roll) const;
  // Body pose that puts the gripper at `g`.
  BodyPose body_for_gripper(const Eigen::Vector3d& g, double yaw, double roll) const;
  // Body poses that put the gripper at `g` with the delta arm displaced up to `reach_m` sideways (in the
  // body's x-y plane): the centred pose first, then rings at most 0.05 m apart, eight poses on each, the
  // poses of a ring in order of falling clearance. The body stands off by the arm's displacement.
  std::vector<BodyPose> bodies_for_gripper(const Eigen::Vector3d& g, double yaw, double roll,
                                           double reach_m) const;

  // Fly there horizontally first at the higher of the two altitudes, then vertically; checked, and
  // planned around what blocks it.
  FlightResult fly_safe(const BodyPose& to);
  // Through the way-points (checked, and planned around what blocks it).
  FlightResult fly(const std::vector<BodyPose>& waypoints);
  FlightResult fly_to(const BodyPose& to) { return fly({to}); }

  // Is the body, inflated by the clearance, free at this pose? "" when it is, else the reason
  // ("clearance 0.04 m < 0.10 m at (x, y, z) yaw Y deg").
  std::string unsafe(const BodyPose& b) const;
  double clearance(const BodyPose& b) const;  // of the body itself, searched to 0.3 m
  double required_clearance() const { return planner_->config().clearance_m; }
  // Among candidate yaws for a pose, the safest one if it is safe, else -1 (see Planner::choose_yaw).
  int choose_yaw(const BodyPose& b, const std::vector<double>& yaws,
                 std::vector<double>* clearances = nullptr) const;

  // Every depth frame the mission perceives, with the camera pose the odometry gives (the map's input).
  void observe(const sim::Frame& frame, const Eigen::Isometry3d& T_est_camera, const gf::Camera& camera);

  // How the drone takes one more depth frame into the map (render from where it is, observe()). With it,
  // a fly_safe whose descent is blocked by space not seen yet flies the transit above the goal first,
  // looks, and plans the descent again (then a refusal leaves the drone above the goal).
  void set_look(std::function<void()> look) { look_ = std::move(look); }

  const OccupancyMap& map() const { return *map_; }
  const FlightStats& stats() const { return stats_; }
  const std::string& last_plan() const { return last_plan_; }  // how the last flight was planned

 private:
  FlightResult execute(const std::vector<BodyPose>& waypoints);

  const DroneModel& model_;
  Drone& drone_;
  bool use_map_;  // FlightConfig::use_map: false = fly as asked, unchecked, no map built
  std::unique_ptr<OccupancyMap> map_;
  std::unique_ptr<Planner> planner_;
  FlightStats stats_;
  std::string last_plan_;
  std::function<void()> look_;
};

}  // namespace gf::mission
