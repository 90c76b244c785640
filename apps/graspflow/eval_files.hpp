// The files of a `graspflow eval --out DIR` run, written alike by `eval` (whole or one shard) and by
// `merge` (the shards joined), so a merge writes what an unsharded run writes:
//   trials.csv, eval.json (the figures: deterministic), table.txt, the PNG plots (scripts/plot_eval.py),
//   timing.json (wall time, throughput, per-node latency: never in eval.json) and shard.json (shard.hpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "graspflow/mission/campaign.hpp"
#include "graspflow/mission/eval.hpp"
#include "graspflow/shard.hpp"

namespace gf::cli {

// What must be equal for eval shards to join: protocol, odometry, seed, --map, the trial count, the
// worlds (world files by name and SHA-256; generated or protocol worlds by the SHA-256 of their JSON, so a
// changed generator is caught too) and the graph files the mission loads (with their subgraphs).
nlohmann::json campaign_identity(const mission::CampaignConfig& cfg);
nlohmann::json protocol_identity(const mission::EvalConfig& cfg, const std::string& graphs_dir);

// DroneModel::describe() of the model with this odometry: a report's drone_model.
std::string drone_model_text(mission::Odometry odometry);

// The report a shard's records make (every trial of a joined shard: the report of the unsharded run).
mission::CampaignReport campaign_from_shard(const Shard& s);
mission::EvalReport protocol_from_shard(const Shard& s);

// Writes every file of the run into `out` (each to a temporary file, then renamed). `timing` goes to
// timing.json as given.
void write_campaign_files(const std::filesystem::path& out, const mission::CampaignReport& rep,
                          const nlohmann::json& timing, const Shard& shard);
void write_protocol_files(const std::filesystem::path& out, const mission::EvalReport& rep,
                          const nlohmann::json& timing, const Shard& shard);

}  // namespace gf::cli
