// The autonomous grasp mission in closed loop against the simulator (issue 5).
//
// An explicit state machine (State below; every transition is logged with its reason):
//   TAKE_OFF -> SCAN (next lawn-mower window) -> DETECT (graphs/detect.json) -> APPROACH (nearest new blob,
//   camera above it at a height that keeps the whole object in view) -> CLASSIFY (graphs/top_grasp.json:
//   initial centroid, circularity, verify) ->
//     top:  TOP_ALIGN (yaw the gripper axis onto the fitted cylinder axis) -> TOP_PLAN (top_grasp again:
//           grasp centroid + verify) -> GRASP
//     side: SIDE_EDGE (graphs/side_grasp.json: plane edge distance vs d_max, approach pose; near the
//           threshold it looks once more from a pose shifted outwards past the object, because from straight
//           above a standing object's silhouette can overhang an edge it stands close to: the edge line is
//           taken from that view and so is the object's axis, the centre of its top cap in that view: the
//           distance is relative within one image, the pose error cancels) ->
//           SIDE_APPROACH (0.7 m from the edge at object height) -> SIDE_CLIMB (1 m) -> SIDE_ROLL (90 deg
//           into horizontal mode) -> SIDE_FACE (yaw to face the object) -> SIDE_DESCEND -> SIDE_PLAN
//           (side_grasp on the forward view: grasp centroid + verify; the plan combines it with the edge
//           found from above through pose_estimator) -> GRASP
//     neither: NOT_GRASPABLE (with the reason) -> back to DETECT at the same window
//   GRASP (fly the gripper to the plan; success is judged against the simulator's ground truth) -> LEAVE
//   (back to tricopter mode and scan altitude) -> DETECT ... after the last window: RETURN -> LAND -> DONE.
// The machine is a table (state_table.hpp): each handler returns an outcome, the table gives the next state,
// and every transition is labelled with the progress it makes; the table is checked when it is built so that
// no cycle of transitions makes no progress, and the run loop checks each transition's progress. A mission
// therefore ends: each object is opened once and closed for good (grasped or refused), a refused perception
// step is retried from a better pose (re-centred on the latest estimate, higher for a wider view) at most
// `max_retries` times, a window opens at most `max_objects_per_window` objects, and once the flight budget
// (`flight_budget_s`; 0: the scan path at v_max plus `budget_per_window_s` per window) is spent the drone
// climbs out of whatever it was doing, returns and lands (BUDGET -> RETURN from every state).
// The grasp-centroid steps (TOP_PLAN, SIDE_PLAN) average the plans of `plan_frames` views taken while
// hovering, each with its own odometry sample: the white odometry noise averages down by sqrt(frames).
// Objects are tracks in the world (odometry) frame (memory.hpp): a blob joins the track whose gate holds it
// (the pose error of the view, and the bound of the blob centre's offset from the object's axis), a closed
// track, grasped or refused, is never opened again, and an object seen from close that turns out to be a
// closed track is left at once. Each perception step renders the frame from the drone's TRUE pose and gives
// the graph the ESTIMATED (odometry) pose; the ground truth only scores (ObjectReport.id, grasp success).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/core/executor.hpp"
#include "graspflow/core/plugin.hpp"
#include "graspflow/mission/drone.hpp"
#include "graspflow/mission/planner.hpp"
#include "graspflow/stages/sim/world.hpp"
#include "graspflow/stages/types.hpp"

namespace gf::mission {

enum class State {
  TakeOff,
  Scan,
  Detect,
  Approach,
  Classify,
  TopAlign,
  TopPlan,
  SideEdge,
  SideApproach,
  SideClimb,
  SideRoll,
  SideFace,
  SideDescend,
  SidePlan,
  Grasp,
  NotGraspable,
  Leave,
  Return,
  Land,
  Done
};
const char* to_string(State s);

struct MissionConfig {
  DroneModel drone;
  double gripper_margin_cm = -1;     // < 0: 2.0 with perfect odometry, 6.0 with noisy
  double gripper_axis_tol_deg = 10;  // gripper axis vs cylinder axis
  double approach_height_m = 0.55;   // camera above the object's top for the decision frames
  double retry_climb_m = 0.35;       // each retry views from this much higher
  int max_retries = 2;
  int plan_frames = 3;            // views averaged by TOP_PLAN / SIDE_PLAN (hovering between them)
  double plan_frame_gap_s = 0.2;  // hover between those views
  double scan_overlap = 0.3;
  double scan_clearance_m = 0.8;       // the scan altitude is at least this far above every support: the
                                       // lawn-mower's footprints cover the plane this far below it (with the
                                       // overlap of 0.3, surfaces up to 0.56 m below the altitude are covered
                                       // without gaps). Never from the world's shelves (scoring only).
  double object_radius_m = 0.05;       // a blob centre on the object lies within this of its axis
  double object_half_extent_m = 0.15;  // ... a blob cut by the image border or merged from parts: within this
  double max_region_m = 0.45;  // a connected blob wider than this in view (its box's longer side at its
                               // centre's depth) is no object the mission grasps (cans are 8-20 cm long):
                               // furniture or floor of the object's colour, never opened (blobs merged from
                               // parts stay candidates: two objects near each other; 0: every blob is one)
  double occluder_margin_m = 0.03;   // two blobs of one image are parts of one object when every pixel on
                                     // the line between their centres that neither holds is nearer the
                                     // camera than both by this (a can seen past a shelf's edge), and the
                                     // track of one holds the other
  int max_objects_per_window = 8;    // objects one scan window may open
  double flight_budget_s = 0;        // 0: from the scan (see above)
  double budget_per_window_s = 150;  // the default budget's allowance per scan window
  double side_climb_m = 1.0;
  double side_closer_max_m = 0.2;  // SIDE_DESCEND may come this much nearer the object than the approach pose
  // ... and where that is blocked, on until the camera is this near the object: where it is at the grasp
  // pose (the gripper 0.35 m ahead of the body, the camera 0.05 m), so the forward view is taken no nearer
  // than the grasp. Each pose is flown only where the object lies whole in the forward image.
  double side_view_min_m = 0.30;
  double edge_view_offset_m = 0.15;  // SIDE_EDGE looks again from this far outwards of the object
  double d_max_m = 0.15;             // side-grasp feasibility (ground truth decision; the graph has its own)
  FlightConfig flight;               // the occupancy map and the planner (planner.hpp)
  uint64_t seed = 1;
  std::string graphs_dir;                       // "" = default_graphs_dir()
  std::string out_dir;                          // "" = no overlays
  std::function<void(const std::string&)> log;  // state log lines (nullptr = silent)
};

// One processed object (one pass through CLASSIFY).
struct ObjectReport {
  std::string id;                 // ground-truth id of the object it turned out to be ("?" when none near)
  std::string decision = "none";  // top / side / none
  std::string truth_decision = "none";
  bool grasped = false;
  std::string reason;  // why not grasped
  int retries = 0;
  bool have_blob = false, have_initial = false, have_grasp = false;
  Eigen::Vector3d blob_center = Eigen::Vector3d::Zero();       // back-projected blob centre (estimate)
  Eigen::Vector3d initial_centroid = Eigen::Vector3d::Zero();  // first centroid of the visible surface
  Eigen::Vector3d grasp_point = Eigen::Vector3d::Zero();       // final plan
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();             // object centre (ground truth)
  Eigen::Vector3d approach_dir = -Eigen::Vector3d::UnitZ();    // true approach direction (top: down)
  double yaw_err_deg = -1;  // top: cylinder axis; side: approach yaw (< 0: not measured)
  double edge_distance_m = -1, edge_distance_truth_m = -1;
  double exec_err2d_cm = -1, exec_depth_cm = 0, axis_err_deg = -1;  // grasp execution check
  std::vector<std::string> overlays;
};

struct MissionReport {
  std::vector<ObjectReport> objects;
  std::vector<std::string> log;
  int graspable = 0;  // ground truth: objects a correct mission grasps
  int grasped = 0;
  int collisions = 0;
  int revisits = 0;  // objects processed more than once
  double flight_time_s = 0;
  double distance_m = 0;
  int windows = 0;
  std::vector<std::string> collision_log;
  std::vector<Eigen::Vector3d> path;
  std::string odometry;
  double gripper_margin_cm = 0;
  double budget_s = 0;        // the flight budget of this mission
  bool budget_spent = false;  // it ran out before the scan was done
  nlohmann::json to_json() const;
};

// The ground-truth decision for an object: lying red cylinder -> top; standing within d_max of its
// shelf's edge -> side; anything else -> none. Non-red or non-cylinder objects are distractors (none).
std::string truth_decision(const sim::World& w, const sim::Object& o, double d_max_m,
                           double* edge_m = nullptr, Eigen::Vector3d* approach_dir = nullptr);
bool is_target(const sim::Object& o);  // red cylinder

// "" when the upright cylinder around the vertical line through `axis_xy`, from height z_lo up to z_hi, of
// radius r (sixteen points on its two rims), projects inside `cam`'s image seen from T_world_camera with
// `margin` of the image's width and height to spare on each side; else which rim leaves the image, and
// where. SIDE_DESCEND flies a view pose only where the object, as the view from above left it, passes.
std::string upright_cylinder_cut(const Eigen::Isometry3d& T_world_camera, const gf::Camera& cam,
                                 const Eigen::Vector2d& axis_xy, double z_lo, double z_hi, double r,
                                 double margin);

// The three graphs, loaded once and reused across missions (an evaluation flies hundreds).
class Perception {
 public:
  Perception(PluginLoader& loader, const std::string& graphs_dir);
  Graph& detect() { return detect_; }
  Graph& top() { return top_; }
  Graph& side() { return side_; }
  // The forward view of SIDE_PLAN: side_forward.json, or side_grasp.json when the folder has none.
  Graph& forward() { return forward_; }
  // p50/p99 in ms per "graph.node" over every call so far.
  nlohmann::json latency_json() const;

 private:
  Graph detect_, top_, side_, forward_;
};

// The graphs/ folder: $GRASPFLOW_GRAPHS, else ./graphs, else the source tree's, else the install prefix's.
std::string default_graphs_dir();
// The folder of scripts/plot_eval.py (./scripts, else the source tree's); "" when absent.
std::string default_scripts_dir();

// A top view of the flight (PNG, drawn with OpenCV): scan area, shelves, objects coloured by outcome, the
// path flown, the windows. Written to a temporary file, then renamed.
void write_flight_plot(const sim::World& world, const MissionReport& report, const std::string& path);

class Mission {
 public:
  Mission(const sim::World& world, MissionConfig cfg, Perception& perception);
  ~Mission();
  MissionReport run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gf::mission
