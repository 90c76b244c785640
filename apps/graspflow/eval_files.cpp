#include "graspflow/eval_files.hpp"

#include <cstdlib>
#include <iostream>
#include <set>

#include "graspflow/cli.hpp"
#include "graspflow/stages/sim/world.hpp"
#include "graspflow/stages/sim/world_gen.hpp"

namespace gf::cli {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr const char* kVersion = "graspflow 0.1.0";

// Quote for /bin/sh.
std::string sh(const std::string& s) {
  std::string r = "'";
  for (char c : s) r += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return r + "'";
}

// scripts/plot_eval.py TRIALS OUT PROTOCOL, or a warning why there are no plots.
void plot(const fs::path& out, const std::string& protocol) {
  std::string scripts = mission::default_scripts_dir();
  if (scripts.empty()) {
    std::cerr << "warning: scripts/plot_eval.py not found; no plots\n";
    return;
  }
  std::string cmd = "/usr/bin/python3 " + sh((fs::path(scripts) / "plot_eval.py").string()) + " " +
                    sh((out / "trials.csv").string()) + " " + sh(out.string()) + " " + sh(protocol);
  if (std::system(cmd.c_str()) != 0) std::cerr << "warning: plotting failed: " << cmd << "\n";
}

// The graphs Perception loads from `dir` (mission.hpp), with their subgraphs, each file once.
Json mission_graphs_identity(const std::string& dir) {
  Json out = Json::array();
  std::set<std::string> seen;
  for (const char* g : {"detect.json", "top_grasp.json", "side_grasp.json", "side_forward.json"}) {
    const fs::path p = fs::path(dir) / g;
    if (!fs::exists(p)) continue;
    for (const auto& f : graph_files_identity(p.string()))
      if (seen.insert(f["file"].get<std::string>()).second) out.push_back(f);
  }
  return out;
}

std::string graphs_dir_or_default(const std::string& d) {
  return d.empty() ? mission::default_graphs_dir() : d;
}

template <class Trial, class Read>
std::vector<Trial> records(const Shard& s, Read read) {
  std::vector<Trial> v;
  for (std::size_t i = 0; i < s.records.size(); ++i) {
    try {
      v.push_back(read(s.records[i]));
    } catch (const std::exception& e) {
      throw std::runtime_error("`" + s.dir + "/shard.json`: trial " + std::to_string(s.trials[i]) + ": " +
                               e.what());
    }
  }
  return v;
}

}  // namespace

std::string drone_model_text(mission::Odometry odometry) {
  mission::DroneModel model;
  model.odometry = odometry;
  return model.describe();
}

Json campaign_identity(const mission::CampaignConfig& cfg) {
  Json worlds = Json::array();
  std::string generated;
  if (!cfg.world_files.empty()) {
    for (const auto& f : cfg.world_files)
      worlds.push_back({{"file", fs::path(f).filename().string()}, {"sha256", file_sha256(f)}});
  } else {
    for (int k = 0; k < cfg.trials; ++k)
      generated += sim::world_json(sim::generate_world(cfg.seed, cfg.first + k, cfg.ranges)).dump() + "\n";
  }
  Json j{{"command", "eval"},
         {"graspflow", kVersion},
         {"protocol", "mission"},
         {"odometry", mission::to_string(cfg.odometry)},
         {"seed", cfg.seed},
         {"map", cfg.use_map},
         {"trials", cfg.world_files.empty() ? cfg.trials : int(cfg.world_files.size())},
         {"graphs", mission_graphs_identity(graphs_dir_or_default(cfg.graphs_dir))}};
  if (cfg.world_files.empty()) {
    j["worlds_from"] = "generated";
    j["first"] = cfg.first;
    j["worlds_sha256"] = sha256_hex(generated);
  } else {
    j["worlds_from"] = "files";
    j["worlds"] = worlds;
  }
  return j;
}

Json protocol_identity(const mission::EvalConfig& cfg, const std::string& graphs_dir) {
  std::string worlds;
  for (int t = 0; t < cfg.trials; ++t)
    worlds += sim::world_json(mission::make_trial_world(cfg.protocol, cfg.seed, t)).dump() + "\n";
  return {{"command", "eval"},
          {"graspflow", kVersion},
          {"protocol", mission::to_string(cfg.protocol)},
          {"odometry", mission::to_string(cfg.odometry)},
          {"seed", cfg.seed},
          {"trials", cfg.trials},
          {"worlds_sha256", sha256_hex(worlds)},
          {"graphs", mission_graphs_identity(graphs_dir_or_default(graphs_dir))}};
}

mission::CampaignReport campaign_from_shard(const Shard& s) {
  const Json& id = s.identity;
  mission::CampaignReport rep;
  rep.cfg.odometry = mission::parse_odometry(id.at("odometry").get<std::string>());
  rep.cfg.seed = id.at("seed").get<uint64_t>();
  rep.cfg.use_map = id.at("map").get<bool>();
  rep.cfg.trials = id.at("trials").get<int>();
  if (id.at("worlds_from") == "files") {
    for (const auto& w : id.at("worlds")) rep.cfg.world_files.push_back(w.at("file").get<std::string>());
  } else {
    rep.cfg.first = id.at("first").get<int>();
  }
  rep.drone_model = drone_model_text(rep.cfg.odometry);
  rep.trials = records<mission::CampaignTrial>(s, mission::campaign_trial_from_record);
  return rep;
}

mission::EvalReport protocol_from_shard(const Shard& s) {
  const Json& id = s.identity;
  mission::EvalReport rep;
  rep.cfg.protocol = mission::parse_protocol(id.at("protocol").get<std::string>());
  rep.cfg.odometry = mission::parse_odometry(id.at("odometry").get<std::string>());
  rep.cfg.seed = id.at("seed").get<uint64_t>();
  rep.cfg.trials = id.at("trials").get<int>();
  rep.drone_model = drone_model_text(rep.cfg.odometry);
  rep.trials = records<mission::TrialResult>(s, mission::trial_result_from_record);
  return rep;
}

namespace {
void write_files(const fs::path& out, Json figures, const std::string& csv, const std::string& table,
                 const Json& timing, const Shard& shard, const std::string& protocol) {
  if (shard.shard.count > 1) figures["shard"] = shard.shard.str();  // never in a whole run's, nor a merge's
  write_file_atomic((out / "trials.csv").string(), csv);
  write_file_atomic((out / "eval.json").string(), figures.dump(2) + "\n");
  write_file_atomic((out / "timing.json").string(), timing.dump(2) + "\n");
  write_file_atomic((out / "table.txt").string(), table);
  write_shard(out.string(), shard);
  plot(out, protocol);
  std::cerr << "eval: wrote " << (out / "trials.csv").string()
            << ", eval.json, timing.json, table.txt, shard.json and plots\n";
}
}  // namespace

void write_campaign_files(const fs::path& out, const mission::CampaignReport& rep, const Json& timing,
                          const Shard& shard) {
  write_files(out, rep.to_json(), rep.csv(), rep.table(), timing, shard, "mission");
}

void write_protocol_files(const fs::path& out, const mission::EvalReport& rep, const Json& timing,
                          const Shard& shard) {
  write_files(out, rep.to_json(), rep.csv(), rep.table(), timing, shard,
              mission::to_string(rep.cfg.protocol));
}

}  // namespace gf::cli
