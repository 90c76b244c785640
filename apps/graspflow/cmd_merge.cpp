// graspflow merge DIR... --out DIR: join the shards of an eval or a batch run into the files one unsharded
// run writes (shard.hpp has the checks; eval_files.hpp and batch.hpp the files).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "graspflow/batch.hpp"
#include "graspflow/cli.hpp"
#include "graspflow/eval_files.hpp"
#include "graspflow/shard.hpp"

namespace gf::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// The shards' timing.json, side by side, and what they add up to: the wall time of the merged run is the
// slowest shard's (the shards ran at once), its throughput the trials over that.
struct Timing {
  Json json = Json::object();
  double wall_max = 0;
  int jobs = 0;
};
Timing merged_timing(const std::vector<Shard>& shards, int total, const char* per_min_key) {
  Timing t;
  Json per = Json::array();
  double sum = 0;
  for (const Shard& s : shards) {
    Json e{{"dir", s.dir}, {"shard", s.shard.str()}};
    std::ifstream f(fs::path(s.dir) / "timing.json");
    Json j = f ? Json::parse(f, nullptr, false) : Json();
    if (j.is_object()) {
      const double w = j.value("wall_s", 0.0);
      e["wall_s"] = w;
      sum += w;
      t.wall_max = std::max(t.wall_max, w);
      const int jobs = j.value("jobs", j.value("threads", 1));
      e["jobs"] = jobs;
      t.jobs += jobs;
      if (j.contains("latency_ms")) e["latency_ms"] = j["latency_ms"];
    } else {
      e["wall_s"] = nullptr;  // no timing.json: the shard's time is unknown
    }
    per.push_back(e);
  }
  t.json = {{"wall_s", t.wall_max},
            {"wall_s_sum", sum},
            {per_min_key, t.wall_max > 0 ? 60.0 * total / t.wall_max : 0.0},
            {"jobs", t.jobs},
            {"shards", per}};
  return t;
}

// DIR/<folder> of a shard into OUT/<folder>: copied to a temporary name, then renamed over the old one.
void copy_folder(const fs::path& from, const fs::path& to) {
  if (!fs::exists(from))
    throw std::runtime_error("merge: `" + from.string() + "` is missing (its shard.json names it)");
  if (fs::exists(to) && fs::equivalent(from, to)) return;
  fs::create_directories(to.parent_path());
  fs::path tmp = to;
  tmp += ".tmp" + std::to_string(::getpid());
  fs::remove_all(tmp);
  fs::copy(from, tmp, fs::copy_options::recursive);
  fs::remove_all(to);
  fs::rename(tmp, to);
}

Registrar reg(
    "merge",
    "Join the shards of a `graspflow eval --shard` or `graspflow batch --shard` run into one run's files",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::vector<std::string> dirs;
        std::string out;
        bool json = false;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("dirs", o->dirs, "The shards' --out folders (each holds shard.json)")->required();
      app.add_option("--out", o->out, "Folder for the merged files")->required();
      app.add_flag("--json", o->json, "Print eval.json instead of the table");
      app.footer(
          "Checks, before anything is written: every folder holds a shard.json of the same kind (eval or\n"
          "batch) with the same identity (graph files, worlds or recordings, and params, by SHA-256; the\n"
          "keys that differ are named), and the shards cover every trial exactly once (missing trials are\n"
          "listed with the shard i/N that runs them, doubled ones with the folders holding them). Exit 1,\n"
          "nothing written, when they do not.\n"
          "Writes what the unsharded run writes: eval: trials.csv, eval.json (byte for byte the unsharded\n"
          "run's), table.txt, plots, timing.json (the shards' wall times; the merged wall time is the\n"
          "slowest shard's) and shard.json (0/1, equal to the unsharded run's); batch: eval.json (byte for\n"
          "byte), summary.csv, table.txt, timing.json, shard.json and every item's folder, copied from its "
          "shard.\n"
          "Example:\n"
          "  graspflow eval --protocol mission --trials 40 --shard 0/2 --out out/s0   (and --shard 1/2 ...)\n"
          "  graspflow merge out/s0 out/s1 --out out/campaign");
      return [o] {
        std::vector<Shard> shards;
        for (const auto& d : o->dirs) shards.push_back(read_shard(d));
        Shard all = join_shards(shards);
        const fs::path out(o->out);
        std::string table;
        Json figures;
        if (all.kind == "eval" && all.identity.value("protocol", "") == "mission") {
          mission::CampaignReport rep = campaign_from_shard(all);
          Timing t = merged_timing(shards, all.total_trials, "worlds_per_min");
          rep.wall_s = t.wall_max;
          rep.cfg.jobs = std::max(1, t.jobs);
          write_campaign_files(out, rep, t.json, all);
          table = rep.table();
          figures = rep.to_json();
        } else if (all.kind == "eval") {
          mission::EvalReport rep = protocol_from_shard(all);
          Timing t = merged_timing(shards, all.total_trials, "trials_per_min");
          write_protocol_files(out, rep, t.json, all);
          table = rep.table();
          figures = rep.to_json();
        } else if (all.kind == "batch") {
          BatchReport rep = batch_from_shard(all);
          for (const Shard& s : shards)
            for (const auto& r : s.records)
              copy_folder(fs::path(s.dir) / r.at("folder").get<std::string>(),
                          out / r.at("folder").get<std::string>());
          Timing t = merged_timing(shards, all.total_trials, "items_per_min");
          write_batch_files(out, rep, t.json, all);
          table = rep.table();
          figures = rep.to_json();
        } else {
          throw std::runtime_error("merge: shards of kind `" + all.kind +
                                   "` are not known to this graspflow");
        }
        std::cerr << "merge: " << shards.size() << " shards, " << all.total_trials << " trials into "
                  << o->out << "\n";
        std::cout << (o->json ? figures.dump(2) + "\n" : table);
        return kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
