// graspflow eval --protocol top|side: the reference's 50-trial test protocols, graspflow beside the
// reference; --protocol mission: the mission campaign over generated or given worlds (issue 8).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "graspflow/cli.hpp"
#include "graspflow/eval_files.hpp"
#include "graspflow/mission/campaign.hpp"
#include "graspflow/mission/eval.hpp"
#include "graspflow/shard.hpp"

namespace gf::cli {
namespace {

// The *.json files of a folder, sorted by name (trial k = the k-th).
std::vector<std::string> world_files(const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw std::runtime_error("eval: --worlds `" + dir + "` is not a folder");
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") v.push_back(e.path().string());
  std::sort(v.begin(), v.end());
  if (v.empty()) throw std::runtime_error("eval: --worlds `" + dir + "` holds no .json world files");
  return v;
}

// The shard this run is (0/1 without --shard), and the trials of `total` it takes.
Shard shard_of(const std::string& spec, int total) {
  Shard s;
  if (!spec.empty()) s.shard = parse_shard(spec);
  s.kind = "eval";
  s.total_trials = total;
  s.trials = s.shard.trials(total);
  if (s.trials.empty())
    std::cerr << "eval: warning: shard " << s.shard.str() << " of " << total
              << " trials has none to run; it writes an empty shard\n";
  return s;
}

int run_mission_campaign(const std::string& worlds, int trials, uint64_t seed, const std::string& odometry,
                         int jobs, bool use_map, const std::string& graphs,
                         const std::vector<std::string>& plugin_paths, const std::string& out, bool json,
                         const std::string& shard_spec) {
  mission::CampaignConfig cfg;
  if (!worlds.empty()) cfg.world_files = world_files(worlds);
  cfg.trials = trials;
  cfg.seed = seed;
  cfg.odometry = mission::parse_odometry(odometry);
  cfg.jobs = jobs;
  cfg.use_map = use_map;
  cfg.graphs_dir = graphs;
  cfg.plugin_paths = plugin_paths;
  const bool tty = ::isatty(2);
  cfg.progress = [tty](int done, int total, double el) {
    const double eta = done > 0 ? el / done * (total - done) : 0;
    if (tty)
      std::fprintf(stderr, "\reval: world %d/%d, %.0f s, ETA %.0f s ", done, total, el, eta);
    else if (done % 10 == 0 || done == total || total <= 20)
      std::fprintf(stderr, "eval: world %d/%d, %.0f s, ETA %.0f s\n", done, total, el, eta);
    if (tty && done == total) std::fprintf(stderr, "\n");
  };
  if (cfg.odometry == mission::Odometry::Noisy) {
    mission::DroneModel m;
    m.odometry = cfg.odometry;
    std::cerr << m.describe() << "\n";
  }
  Shard shard = shard_of(shard_spec, cfg.world_files.empty() ? cfg.trials : int(cfg.world_files.size()));
  shard.identity = campaign_identity(cfg);
  cfg.only = shard.trials;
  mission::CampaignReport rep;
  if (shard.trials.empty()) {  // a shard with nothing to fly: the report of no trials
    rep.cfg = cfg;
    rep.cfg.progress = nullptr;
    rep.drone_model = drone_model_text(cfg.odometry);
    rep.latency_ms = nlohmann::json::array();
  } else {
    rep = mission::run_campaign(cfg);
  }
  for (const auto& t : rep.trials) shard.records.push_back(mission::to_record(t));
  nlohmann::json j = rep.to_json();
  if (shard.shard.count > 1) j["shard"] = shard.shard.str();
  std::string table = rep.table();
  if (!out.empty()) write_campaign_files(out, rep, rep.timing_json(), shard);
  if (json) {
    j["timing"] = rep.timing_json();
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << table;
  }
  return kOk;
}

Registrar reg(
    "eval",
    "Evaluate the top or side grasp protocol over N simulated trials (beside the reference's figures), or "
    "the "
    "whole mission over N random worlds",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string protocol = "top", odometry = "perfect", out, graphs, worlds, shard;
        int trials = 50, jobs = 1;
        uint64_t seed = 1;
        bool json = false, map = true;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("--protocol", o->protocol,
                     "top (lying cylinder on the floor), side (standing on a shelf), or mission (the whole "
                     "mission over random rooms, issue 8)")
          ->check(CLI::IsMember({"top", "side", "mission"}));
      app.add_option("--trials", o->trials, "Number of trials (mission: generated worlds 0..N-1 of --seed)")
          ->check(CLI::Range(1, 100000));
      app.add_option(
          "--worlds", o->worlds,
          "mission: fly the *.json world files of this folder (sorted by name) instead of generated "
          "ones (`graspflow worlds` writes such a folder)");
      app.add_option("--jobs", o->jobs, "mission: worlds flown in parallel (each job its own perception)")
          ->check(CLI::Range(1, 256));
      app.add_option("--seed", o->seed, "Seed of the trial worlds, the sensor noise and the odometry");
      app.add_option("--odometry", o->odometry, "Odometry model: perfect or noisy")
          ->check(CLI::IsMember({"perfect", "noisy"}));
      app.add_option(
          "--out", o->out,
          "Folder for trials.csv, eval.json, table.txt and the PNG plots (mission: also timing.json)");
      app.add_option("--graphs", o->graphs,
                     "Folder holding detect.json, top_grasp.json, side_grasp.json (and side_forward.json for "
                     "the forward view; else side_grasp.json)");
      app.add_option(
             "--shard", o->shard,
             "Run shard i of N (i from 0 to N-1, as Slurm's $SLURM_ARRAY_TASK_ID): the trials k with k "
             "mod N = i, each with the world and seed it has in a whole run. --out then holds that "
             "shard's files; `graspflow merge` joins the shards")
          ->type_name("i/N")
          ->check(shard_check());
      app.add_flag("--json", o->json, "Print one JSON object instead of the table");
      app.add_flag("--map,!--no-map", o->map,
                   "mission: check every flight against the occupancy map and plan around what blocks it "
                   "(OctoMap + OMPL; the default); --no-map flies unchecked");
      o->plugins.add_to(app);
      app.footer(
          "Examples:\n"
          "  graspflow eval --protocol side --trials 50 --odometry noisy --out out/eval_side\n"
          "  graspflow eval --protocol mission --trials 200 --seed 1 --odometry noisy --jobs 2 --out "
          "out/campaign\n"
          "Mission figures: worlds, graspable (red cylinders whose truth is top or side), grasped, "
          "false_grasps\n"
          "(grasp attempts on anything else), refused_graspable / missed_graspable with the reasons "
          "tallied,\n"
          "clear_graspable (truth grasp pose clear of furniture and other objects by 0.10 m) and\n"
          "grasped_clear, collisions,\n"
          "revisits, unfinished (guard hit, exception or broken world file: a row with its error),\n"
          "flight_time_s {mean, max}; wall time apart, in timing.json. eval.json is the same for any "
          "--jobs.\n"
          "Shards (--shard i/N, every protocol): shard i runs trials i, i+N, i+2N, ... and its --out holds\n"
          "trials.csv, eval.json (with \"shard\": \"i/N\"), table.txt, plots and timing.json of those "
          "trials,\n"
          "and shard.json: their records and the SHA-256 of the graph files, worlds and params. Then\n"
          "  graspflow merge out/s0 out/s1 out/s2 out/s3 --out out/all\n"
          "writes what one unsharded run writes (eval.json byte for byte), or names the missing or\n"
          "doubled trials. scripts/slurm/ submits the shards as a Slurm array.");
      return [o] {
        if (o->protocol == "mission")
          return run_mission_campaign(o->worlds, o->trials, o->seed, o->odometry, o->jobs, o->map, o->graphs,
                                      o->plugins.paths, o->out, o->json, o->shard);
        if (!o->worlds.empty() || o->jobs != 1) {
          std::cerr << "error: --worlds and --jobs apply to --protocol mission only\n";
          return kUsage;
        }
        mission::EvalConfig cfg;
        cfg.protocol = mission::parse_protocol(o->protocol);
        cfg.odometry = mission::parse_odometry(o->odometry);
        cfg.trials = o->trials;
        cfg.seed = o->seed;
        Shard shard = shard_of(o->shard, cfg.trials);
        shard.identity = protocol_identity(cfg, o->graphs);
        cfg.only = shard.trials;
        Runtime rt(o->plugins);
        mission::Perception per(rt.loader, o->graphs.empty() ? mission::default_graphs_dir() : o->graphs);
        const bool tty = ::isatty(2);
        cfg.progress = [tty](int done, int total) {
          if (tty) {
            std::fprintf(stderr, "\reval: trial %d/%d ", done, total);
            if (done == total) std::fprintf(stderr, "\n");
          } else if (done % 10 == 0 || done == total) {
            std::fprintf(stderr, "eval: trial %d/%d\n", done, total);
          }
        };
        mission::EvalReport rep;
        if (shard.trials.empty()) {
          rep.cfg = cfg;
          rep.drone_model = drone_model_text(cfg.odometry);
        } else {
          rep = mission::run_eval(cfg, per);
        }
        for (const auto& t : rep.trials) shard.records.push_back(mission::to_record(t));
        nlohmann::json j = rep.to_json();
        if (shard.shard.count > 1) j["shard"] = shard.shard.str();
        if (!o->out.empty()) write_protocol_files(o->out, rep, rep.timing_json(), shard);
        if (o->json) {
          j["timing"] = rep.timing_json();
          std::cout << j.dump(2) << "\n";
        } else {
          std::cout << rep.table();
        }
        return kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
