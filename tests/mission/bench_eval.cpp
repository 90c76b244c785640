// bench_eval: the full evaluation figures (50 trials, seed 1) of both protocols with perfect and noisy
// odometry, and the default-world mission in both modes, for the README. Accuracy figures, not timings:
// the eval runs in closed loop against the simulator's ground truth.
#include <iostream>

#include "bench_figures.hpp"
#include "graspflow/mission/eval.hpp"
#include "graspflow/stages/sim/world.hpp"

using namespace gf::mission;

int main() {
  gf::Registry registry;
  gf::PluginLoader loader(registry);
  Perception per(loader, default_graphs_dir());
  nlohmann::json fig;
  for (Protocol p : {Protocol::Top, Protocol::Side}) {
    for (Odometry o : {Odometry::Perfect, Odometry::Noisy}) {
      EvalConfig cfg;
      cfg.protocol = p;
      cfg.odometry = o;
      cfg.trials = 50;
      cfg.seed = 1;
      EvalReport rep = run_eval(cfg, per);
      std::cout << rep.table() << "\n";
      nlohmann::json j = rep.to_json();
      const std::string k = std::string("eval_") + to_string(p) + "_" + to_string(o) + "_";
      fig[k + "grasp_err2d_cm_mean"] = j["grasp_centroid"]["err2d_cm"]["mean"];
      fig[k + "grasp_err3d_cm_mean"] = j["grasp_centroid"]["err3d_cm"]["mean"];
      fig[k + "grasp_err2d_cm_max"] = j["grasp_centroid"]["err2d_cm"]["max"];
      fig[k + "yaw_err_deg_mean"] = j["yaw_err_deg"]["mean"];
      fig[k + "yaw_err_deg_max"] = j["yaw_err_deg"]["max"];
      if (p == Protocol::Side) fig[k + "edge_distance_err_cm_max"] = j["edge_distance_err_cm"]["max"];
      fig[k + "decisions_correct"] = j["decisions"]["correct"];
      fig[k + "grasp_success"] = j["grasp_success"]["ok"];
      fig[k + "grasp_due"] = j["grasp_success"]["total"];
      fig[k + "collisions"] = j["collisions"];
    }
  }
  for (Odometry o : {Odometry::Perfect, Odometry::Noisy}) {
    MissionConfig cfg;
    cfg.drone.odometry = o;
    MissionReport r = Mission(gf::sim::builtin_world("mission"), cfg, per).run();
    const std::string k = std::string("mission_") + to_string(o) + "_";
    fig[k + "grasped"] = r.grasped;
    fig[k + "graspable"] = r.graspable;
    fig[k + "collisions"] = r.collisions;
    fig[k + "revisits"] = r.revisits;
    fig[k + "flight_time_s"] = r.flight_time_s;
  }
  gf::bench::write_figures("bench_eval", fig);
  return 0;
}
