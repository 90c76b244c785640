// Shards: how `graspflow eval --shard i/N` and `graspflow batch --shard i/N` split their trials, what each
// shard writes beside its usual files (shard.json), and how `graspflow merge` checks that shards join into
// one run.
//
// Trials are numbered 0..T-1 in the run's own order (eval: trial k = world k or the k-th protocol trial;
// batch: recording r, sweep combination c -> k = r * C + c). Shard i of N takes the trials k with
// k mod N == i, numbered from 0 like Slurm's array task ids; a trial's world and seed depend on k only, so
// the work of a shard is a pure function of (inputs, seed, i, N).
//
// shard.json (written by every run, sharded or not: an unsharded run is shard 0/1):
//   {"format": "graspflow-shard 1", "kind": "eval" | "batch",
//    "identity": {...},          what must be equal for shards to join: the command, its params, the
//                                graph files' and input files' SHA-256 (not the shard, not --jobs/--threads)
//    "identity_sha256": "...",   SHA-256 of identity.dump()
//    "shard": {"index": i, "count": N}, "total_trials": T,
//    "trials": [k...],           the trials this shard ran, increasing
//    "records": [{...}...]}      one per trial, in that order: everything the reports are made from,
//                                without timing (so shard.json of a merge equals an unsharded run's)
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace gf::cli {

struct ShardSpec {
  int index = 0, count = 1;
  bool takes(int k) const { return k % count == index; }
  std::vector<int> trials(int total) const;  // the k < total this shard takes
  std::string str() const { return std::to_string(index) + "/" + std::to_string(count); }
};

// "i/N" with 0 <= i < N. Throws std::invalid_argument in the user's words:
// "--shard 4/4: i must be in 0..3 (shards are numbered from 0, as Slurm array task ids)".
ShardSpec parse_shard(const std::string& text);
// The same check as a CLI11 validator (a bad --shard is a usage error, exit 2).
std::function<std::string(const std::string&)> shard_check();

std::string sha256_hex(const std::string& bytes);
// SHA-256 of a file's bytes; throws std::runtime_error naming the file when it cannot be read.
std::string file_sha256(const std::string& path);

// A graph file and every subgraph file it includes (depth first, each once): [{"file", "sha256"}], files
// named relative to the folder of `graph` so shards run from other working folders agree.
nlohmann::json graph_files_identity(const std::string& graph);

struct Shard {
  std::string dir;  // where it was read from (messages)
  std::string kind;
  nlohmann::json identity;
  std::string identity_sha256;
  ShardSpec shard;
  int total_trials = 0;
  std::vector<int> trials;
  nlohmann::json records = nlohmann::json::array();
};

// DIR/shard.json, written atomically.
void write_shard(const std::string& dir, const Shard& s);
// Reads and checks DIR/shard.json (format, types, records matching trials); errors name the file.
Shard read_shard(const std::string& dir);

// The shards joined: every trial 0..T-1 exactly once, the same kind and identity in all. Throws
// std::runtime_error listing every problem: which keys of the identity differ (and in which folders),
// which trials are missing (and the shard i/N that would have run them), which are doubled (and where).
// The result is shard 0/1 with the records in trial order.
Shard join_shards(const std::vector<Shard>& shards);

}  // namespace gf::cli
