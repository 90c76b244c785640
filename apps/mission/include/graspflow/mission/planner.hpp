// Collision-checked flight against the occupancy map (never against the world file).
//
// Check: a trajectory is sampled so densely that no sample moves any point of the body by more than half
// a voxel (translation plus the yaw and roll sweep of the body's farthest corner); at each sample the body
// box, at its yaw and roll, inflated by `clearance_m`, must overlap no blocked voxel (OccupancyMap::blocked).
// The clearance covers the odometry error: for_model() derives it from the DroneModel (noisy: the hover
// wander's peak plus three sigmas of the odometry's white noise, at least 0.10 m; perfect: 0.03 m, the
// depth noise, since the map is already conservative by up to a voxel).
//
// Plan: the drone's own minimum-snap trajectory through the way-points (plan_flight in drone.hpp) is
// checked first. Where it is blocked, each leg whose straight line (a rest-to-rest piece is a straight line
// in (x, y, z, yaw, roll)) is blocked is replaced by an OMPL RRT-Connect path over position and yaw at
// the leg's roll, with the map check as the validity checker, stopped after `plan_iterations` or at the
// first path (counted, so that a plan does not depend on the machine's load), then shortened by OMPL's
// simplifier (vertex reduction and shortcuts). RRT-Connect rather than RRT*: RRT*'s rewiring costs a
// motion check per neighbour per sample (tens of body-box checks each), and the shortcut path is as good
// in a room of boxes at a fraction of the time. The way-points are smoothed into one min-snap
// trajectory that is checked again; a piece that collides gets the midpoint of its (collision-free)
// straight line inserted, at most `smoothing_rounds` times, after which the plan flies the straight lines
// rest-to-rest (each one checked). The volume the body occupies at the start is excused (the drone is
// there), so it can always leave a tight pose it reached, but not move nearer to what it grazes there.
//
//   Planner planner(map, model, Planner::for_model(model, map_bounds_min, map_bounds_max));
//   FlightPlan f = planner.plan(drone.setpoint(), {target});
//   if (f.ok) for (const auto& t : f.pieces) drone.fly(t);
//   else refuse(f.reason);
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "graspflow/mission/drone.hpp"
#include "graspflow/mission/occupancy_map.hpp"
#include "graspflow/mission/trajectory.hpp"

namespace gf::mission {

struct PlannerConfig {
  double clearance_m = 0.10;   // least distance from the body to anything blocked
  int plan_iterations = 3000;  // RRT-Connect iterations per blocked leg (it stops at the first path)
  double plan_time_s = 30.0;   // wall-time cap per blocked leg: a guard, far above what plan_iterations take
                               // (2 s was reached on a loaded 2-core machine, so plans depended on the load)
  double range_m = 0.8;        // RRT-Connect extension length
  int smoothing_rounds = 8;    // midpoint insertions before falling back to straight rest-to-rest pieces
  Eigen::Vector3d bounds_min{-4, -4, 0.05};  // planning volume of the body centre
  Eigen::Vector3d bounds_max{4, 4, 2.5};
  uint64_t seed = 1;  // OMPL's sampler and planner (a mission replays exactly)
};

// What a mission's map and planner are built with (MissionConfig::flight).
struct FlightConfig {
  // Fly through the map-checked planner (below): the default. The mission then surveys the room into the
  // map before it approaches anything, and searches free view poses (higher, beside, other yaws).
  bool use_map = true;  // false: every flight flown as asked, unchecked, no map (--no-map)
  double map_resolution_m = 0.05;
  double map_max_range_m = 3.5;
  int map_pixel_step = 16;     // depth image downsampling per axis for the map
  double clearance_m = -1;     // < 0: Planner::clearance_for(the drone model)
  int plan_iterations = 3000;  // RRT-Connect iterations per blocked leg
};

struct TrajectoryCheck {
  bool free = true;
  int samples = 0;
  double t = 0;                                     // first blocked sample (s)
  BodyPose pose;                                    // the body there
  Eigen::Vector3d voxel = Eigen::Vector3d::Zero();  // a blocked voxel it overlaps
};

struct FlightPlan {
  bool ok = false;
  std::vector<Trajectory> pieces;  // flown one after the other (each checked)
  std::string how;                 // direct / planned ... (for the log)
  std::string reason;              // why not ok
  int ompl_legs = 0, midpoints = 0;
};

class Planner {
 public:
  Planner(const OccupancyMap& map, const DroneModel& model, PlannerConfig cfg);
  // The config for a drone model: its clearance (see the header comment) and the given planning volume.
  static PlannerConfig for_model(const DroneModel& model, const Eigen::Vector3d& bounds_min,
                                 const Eigen::Vector3d& bounds_max);
  static double clearance_for(const DroneModel& model, double resolution_m);

  const PlannerConfig& config() const { return cfg_; }
  // The body box of a pose, grown by `inflate` on every side.
  OrientedBox body_box(const BodyPose& b, double inflate) const;
  // Is the inflated body free at this pose? (`excuse`: see OccupancyMap::box_blocked.)
  bool pose_free(const BodyPose& b, Eigen::Vector3d* voxel = nullptr, const Excuse* excuse = nullptr) const;
  // Distance from the (not inflated) body to the nearest blocked voxel, up to `search_m`.
  double clearance(const BodyPose& b, double search_m = 0.3) const;
  // Among candidate yaws for a pose, the index of the one with the largest clearance if that reaches
  // clearance_m, else -1; `clearances` receives each candidate's.
  int choose_yaw(const BodyPose& b, const std::vector<double>& yaws,
                 std::vector<double>* clearances = nullptr) const;
  TrajectoryCheck check(const Trajectory& t, const Excuse* excuse = nullptr) const;
  FlightPlan plan(const BodyPose& from, const std::vector<BodyPose>& waypoints) const;

 private:
  // OMPL path from a to b (positions and yaw, at roll a.roll); empty when none was found in time.
  std::vector<BodyPose> search(const BodyPose& a, const BodyPose& b, const Excuse& excuse,
                               std::string* why) const;

  const OccupancyMap& map_;
  DroneModel model_;
  PlannerConfig cfg_;
  mutable uint64_t calls_ = 0;
};

}  // namespace gf::mission
