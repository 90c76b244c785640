// The evaluation protocols of the reference (DESIGN.md section 6), each trial a whole mission in closed
// loop on a generated world:
//   top:  one red cylinder lying on the floor at a random yaw, 0.8-1.2 m from the drone's start in x and y;
//   side: one red cylinder standing at a random place on the front half of a shelf (the half facing the
//         start), so that its distance to the edge straddles d_max: some trials are feasible, some not.
// Figures per trial (against the simulator's ground truth): blob-centre, initial-centroid and
// grasp-centroid errors (2D = across the approach direction, 3D), yaw error (top: cylinder axis; side:
// approach yaw), edge-distance error (side), the decision against the true one, the grasp execution.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "graspflow/mission/mission.hpp"

namespace gf::mission {

enum class Protocol { Top, Side };
const char* to_string(Protocol p);
Protocol parse_protocol(const std::string& s);  // throws std::invalid_argument naming the choices

// The world of one trial (deterministic in seed and trial).
sim::World make_trial_world(Protocol p, uint64_t seed, int trial);

struct EvalConfig {
  Protocol protocol = Protocol::Top;
  int trials = 50;
  uint64_t seed = 1;
  Odometry odometry = Odometry::Perfect;
  std::string graphs_dir;  // "" = default_graphs_dir()
  std::vector<int> only;   // when non-empty: run only these trials (increasing), as `eval --shard` does
  std::function<void(int done, int total)> progress;
};

struct TrialResult {
  int trial = 0;
  std::string object_id;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  double truth_yaw_deg = 0;
  double truth_edge_m = -1;
  std::string truth_decision, decision = "none";
  bool processed = false, grasped = false;
  ObjectReport object;  // valid when processed
  std::string no_plan;  // why no plan (empty when there is one or none was due)
  int collisions = 0;
  double flight_time_s = 0;
};

struct EvalReport {
  EvalConfig cfg;
  std::string drone_model;  // DroneModel::describe()
  std::vector<TrialResult> trials;
  nlohmann::json latency_ms;  // "graph.node" -> {p50, p99}: timing, in timing_json(), never in to_json()
  double wall_s = 0;
  nlohmann::json to_json() const;      // the figures: the same bytes for the same trials and seed
  nlohmann::json timing_json() const;  // wall_s, trials_per_min, latency_ms
  std::string table() const;           // graspflow's figures beside the reference's
  std::string csv() const;             // one row per trial
};

EvalReport run_eval(const EvalConfig& cfg, Perception& perception);

// A trial as JSON and back, losslessly, as a shard stores it (see campaign.hpp's to_record).
nlohmann::json to_record(const TrialResult& r);
TrialResult trial_result_from_record(const nlohmann::json& j);

}  // namespace gf::mission
