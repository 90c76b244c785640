// The mission campaign (issue 8): the whole mission flown over many worlds nobody tuned against, either
// generated (gf::sim::generate_world(seed, k), the worlds `graspflow worlds` writes) or read from files,
// scored against the simulator's ground truth (truth is for scoring only: the mission never sees it).
//
//   CampaignConfig cfg;  cfg.trials = 40;  cfg.seed = 1;  cfg.odometry = Odometry::Noisy;  cfg.jobs = 2;
//   CampaignReport rep = run_campaign(cfg);
//   write(rep.to_json().dump(2));  // deterministic: the same bytes for any number of jobs
//
// Figures (to_json()), summed over the worlds:
//   worlds             worlds flown (rows), including those that failed
//   graspable          red cylinders whose truth decision is top (lying) or side (standing within d_max of
//                      the edge of the top it stands on)
//   grasped            graspable objects grasped (success judged by the mission against the truth)
//   false_grasps       grasp attempts on anything else: a distractor, an object whose truth is `none`, or
//                      nothing at all
//   refused_graspable  graspable objects the mission processed and did not grasp, with `reasons`: the
//                      mission's reasons, numbers replaced by `#`, tallied
//   missed_graspable   graspable objects the mission never processed (not detected, or the mission ended)
//   clear_graspable    graspable objects whose grasp pose (the body box at the gripper's yaw, at the height
//                      the gripper needs) keeps kClearance from all furniture in the truth geometry, and
//                      `grasped_clear` of them: refusals of the others are expected, of these not
//   collisions, revisits   as the mission counts them
//   unfinished         worlds without a mission report: the guard hit, an exception, a broken world file;
//                      each is a row with its error (`unfinished_reasons` tallied), never the campaign's end
//   flight_time_s      {mean, max} over the finished worlds
// Timing (timing_json(): wall_s, worlds_per_min, jobs, per-node latency) is kept apart because it is
// not deterministic.
//
// Jobs: `jobs` worker threads, each with its own plugin loader and Perception (graphs are not shared
// between threads), pull the next world from a counter; results land in trial order, so every output but
// the timing is the same for any number of jobs.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "graspflow/mission/mission.hpp"
#include "graspflow/stages/sim/world_gen.hpp"

namespace gf::mission {

struct CampaignConfig {
  std::vector<std::string> world_files;  // fly these (trial k = file k); when empty, generate:
  int trials = 50;                       // worlds generate_world(seed, first + k), k < trials
  int first = 0;
  // When non-empty: fly only these trials (indices k into the files or the generated worlds, increasing),
  // as `eval --shard` does; trial k gets the same world and seed whichever process flies it.
  std::vector<int> only;
  uint64_t seed = 1;           // the generated worlds, the sensor noise and the odometry
  sim::WorldGenRanges ranges;  // of the generated worlds (the defaults are issue 8's)
  Odometry odometry = Odometry::Perfect;
  int jobs = 1;
  bool use_map = true;                    // FlightConfig::use_map of every mission (eval --no-map: off)
  std::string graphs_dir;                 // "" = default_graphs_dir()
  std::vector<std::string> plugin_paths;  // searched first (then GRASPFLOW_PLUGIN_PATH, build, install)
  // Called after each world, serialized (from the worker threads): worlds done, total, seconds since start.
  std::function<void(int done, int total, double elapsed_s)> progress;
};

// One object of one world (its truth, and what the mission did with it).
struct CampaignObject {
  std::string id, shape, color;  // color: "red" or "other"
  std::string truth_decision = "none";
  bool standing = false;
  double furniture_m = -1;  // centre to the nearest side of any furniture (-1: no furniture; 0: on it)
  double edge_m = -1;       // standing on a top: centre to the top's nearest edge
  double pose_clear_m =
      -1;  // graspable: clearance of the grasp pose's body box from furniture and the other objects (truth)
  int processed = 0;  // passes through CLASSIFY
  std::string decision = "none";
  bool attempted = false, grasped = false;
  std::string reason;  // why not grasped (the mission's words), or "not processed"
};

struct CampaignTrial {
  int trial = 0;
  std::string world;  // the file, or "generated: seed S, world K"
  std::string error;  // non-empty: unfinished, with why
  int graspable = 0, grasped = 0, false_grasps = 0, collisions = 0, revisits = 0;
  double flight_time_s = 0;
  std::vector<CampaignObject> objects;  // every object of the world, then detections of nothing (id "?")
  std::vector<std::string> collision_log;
  double wall_s = 0;  // timing: not in to_json()
};

struct CampaignReport {
  CampaignConfig cfg;
  std::string drone_model;  // DroneModel::describe()
  std::vector<CampaignTrial> trials;
  double wall_s = 0;
  nlohmann::json latency_ms;           // "graph.node" -> {p50, p99}, merged over the jobs
  nlohmann::json to_json() const;      // the figures: deterministic
  nlohmann::json timing_json() const;  // wall_s, worlds_per_min, jobs, latency_ms
  std::string table() const;           // figures, reasons and the failed worlds, for a person
  std::string csv() const;             // a row per world and object
};

// The grasp pose clearance that counts as safe in clear_graspable: the noisy-odometry clearance of issue 8.
constexpr double kClearance = 0.10;

CampaignReport run_campaign(const CampaignConfig& cfg);

// Clearance of the body box at the pose that puts the gripper on object `o` (top: tricopter mode, yaw along
// the cylinder; side: horizontal mode facing the nearest edge) from every piece of furniture but the one it
// stands on for a side grasp... and that one too (the body is beside it). The best of the poses that
// stand the body off across the gripper's axis by up to the model's planned arm reach (DroneModel::
// planned_reach_m), as the mission does. Truth geometry; -1 when `o` has no grasp pose (truth decision
// none).
double grasp_pose_clearance(const sim::World& w, const sim::Object& o, const DroneModel& model,
                            double d_max_m);

// "no safe approach: clearance 0.04 m < 0.10 m" -> "no safe approach: clearance # m < # m".
std::string reason_class(const std::string& reason);

// A trial as JSON and back, losslessly (doubles round-trip), without its timing: what a shard of a
// campaign stores so that `graspflow merge` rebuilds the report an unsharded run makes. from_record
// throws std::runtime_error naming the key that is missing or of the wrong type.
nlohmann::json to_record(const CampaignTrial& t);
CampaignTrial campaign_trial_from_record(const nlohmann::json& j);

}  // namespace gf::mission
