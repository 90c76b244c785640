// graspflow batch GRAPH --recordings LIST|DIR [--set ...] [--sweep node.param=[...]]... [--shard i/N] --out
// DIR: one graph over many recordings and parameter combinations (batch.hpp), shardable (shard.hpp).
#include <chrono>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>

#include "graspflow/batch.hpp"
#include "graspflow/cli.hpp"
#include "graspflow/graph_run.hpp"
#include "graspflow/shard.hpp"

namespace gf::cli {
namespace {

namespace fs = std::filesystem;

// "c1_detect.hue=100,130": the combination's folder (the index keeps names unique).
std::string combination_folder(int c, const std::vector<std::string>& params) {
  std::string s = "c" + std::to_string(c);
  for (const auto& p : params) {
    s += "_";
    for (char ch : p)
      if (std::isalnum((unsigned char)ch) || ch == '.' || ch == '=' || ch == ',' || ch == '-')
        s += ch;
      else if (ch != '[' && ch != ']' && ch != '"' && ch != ' ')
        s += '_';
  }
  return s.size() > 100 ? s.substr(0, 100) : s;
}

// Runs one item; a problem with it is its error, never the batch's end.
BatchItem run_item(const GraphRunOptions& base, const Recording& rec, int trial, int c,
                   const std::vector<std::string>& params, bool sweeping, const fs::path& out, int threads,
                   Runtime& rt) {
  const auto t0 = std::chrono::steady_clock::now();
  BatchItem it;
  it.trial = trial;
  it.recording = rec.name;
  it.kind = rec.kind;
  it.folder = sweeping ? rec.name + "/" + combination_folder(c, params) : rec.name;
  it.params = params;
  GraphRunOptions o = base;
  o.stream = rec.path;
  o.out = (out / it.folder).string();
  o.sets.insert(o.sets.end(), params.begin(), params.end());
  try {
    const GraphSpec spec = prepare_graph(o, rt);
    fs::create_directories(o.out);
    Graph g = Graph::compile(spec, rt.registry);
    if (!g.has_source()) throw std::runtime_error("the graph has no source node after binding the recording");
    std::ostringstream lines;
    StreamOptions so;
    so.threads = threads;
    const RunSummary sum = g.stream(so, [&](const Frame& f) {
      const Json line = frame_json(f);
      add_output_figures(it, line);
      lines << line.dump() << "\n";
    });
    it.frames = sum.frames;
    it.delivered = sum.delivered;
    it.dropped = g.profiler().dropped_total();
    for (const auto& n : g.profiler().stats())
      for (const auto& [r, count] : n.dropped) it.dropped_reasons[n.node + ": " + r] = count;
    const std::string text = lines.str();
    it.outputs_sha256 = sha256_hex(text);
    write_file_atomic(o.out + "/outputs.jsonl", text);
    write_file_atomic(o.out + "/summary.json", run_summary_json(o, sum, g, threads).dump(2) + "\n");
  } catch (const std::exception& e) {
    std::string why = e.what();
    while (!why.empty() && why.back() == '\n') why.pop_back();
    for (std::size_t k; (k = why.find('\n')) != std::string::npos;) why.replace(k, 1, " | ");
    BatchItem failed;  // no figures of a run that did not happen
    failed.trial = trial;
    failed.recording = rec.name;
    failed.kind = rec.kind;
    failed.folder = it.folder;
    failed.params = params;
    failed.error = why;
    it = std::move(failed);
  }
  it.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return it;
}

Registrar reg(
    "batch",
    "Run one graph over many recordings (TUM folders, PCD files or folders, world files), and over a "
    "parameter sweep; shardable",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string graph, recordings, out, source, shard;
        std::vector<std::string> sets, sweeps;
        int threads = 1;
        bool write_anywhere = false;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("graph", o->graph, "Graph file (as for `graspflow run`)")->required();
      app.add_option(
             "--recordings", o->recordings,
             "A folder whose entries are recordings (TUM RGB-D folders, .pcd files or folders of them, "
             ".json world files; other entries are skipped and listed), or a text file naming one "
             "recording a line (relative to the file; # starts a comment)")
          ->type_name("LIST|DIR")
          ->required();
      app.add_option(
             "--out", o->out,
             "Output folder: OUT/<recording>/ (OUT/<recording>/c<k>_<params>/ under --sweep) holds "
             "that run's outputs.jsonl, summary.json and sink files; OUT holds eval.json, summary.csv, "
             "table.txt, timing.json and shard.json")
          ->required();
      add_repeatable(app, "--set", o->sets,
                     "Override a param for every item: node.param=VALUE (VALUE is JSON)");
      add_repeatable(app, "--sweep", o->sweeps,
                     "Run every item once per value: node.param=[v1,v2,...] (a JSON array); repeated, the "
                     "cross product (the first --sweep varies slowest), each combination a row");
      app.add_option(
             "--shard", o->shard,
             "Run shard i of N (i from 0, as $SLURM_ARRAY_TASK_ID): the items k with k mod N = i, where "
             "item k is recording k / C with combination k mod C (C combinations)")
          ->type_name("i/N")
          ->check(shard_check());
      app.add_option("--source", o->source,
                     "Source stage for every recording (default: chosen per recording)");
      app.add_option("--threads", o->threads, "Worker threads of each run (outputs are the same for any)")
          ->check(CLI::Range(1, 256));
      app.add_flag("--allow-write-anywhere", o->write_anywhere,
                   "Let the graph's output paths be absolute or leave the item's folder");
      o->plugins.add_to(app);
      app.footer(
          "Each item runs as `graspflow run GRAPH --stream REC --set ... --out OUT/<folder>` would. A\n"
          "recording the graph cannot read is a row with its error (the batch goes on, exit 0); a bad --set "
          "or\n"
          "--sweep is an error before anything runs (exit 1).\n"
          "eval.json: per item (and summed, and per combination) frames in, delivered, dropped, and per\n"
          "graph output the frames with a value, list elements and error entries, and the SHA-256 of the\n"
          "item's outputs.jsonl; no timing (timing.json has it), so it is the same bytes for the same "
          "inputs.\n"
          "Shards: each --shard i/N writes its items' folders, and eval.json, summary.csv, table.txt of its\n"
          "items, and shard.json (their records, the SHA-256 of the graph files, recordings and params);\n"
          "  graspflow merge OUT0 OUT1 ... --out OUT\n"
          "copies the item folders together and writes what one unsharded batch writes.\n"
          "Examples:\n"
          "  graspflow batch graphs/find_cylinders.json --recordings tests/data --out out/batch\n"
          "  graspflow batch graphs/find_cylinders.json --recordings tests/data --sweep "
          "blobs.min_area_px=[150,3000] --shard 0/2 --out out/b0");
      return [o] {
        const Recordings recs = find_recordings(o->recordings);
        std::vector<Sweep> sweeps;
        for (const auto& s : o->sweeps) sweeps.push_back(parse_sweep(s));
        const auto combos = combinations(sweeps);
        const int C = int(combos.size()), total = int(recs.list.size()) * C;
        Shard shard;
        shard.kind = "batch";
        if (!o->shard.empty()) shard.shard = parse_shard(o->shard);
        shard.total_trials = total;
        shard.trials = shard.shard.trials(total);
        Runtime rt(o->plugins);
        const fs::path out(o->out);
        const GraphRunOptions base{o->graph, "", o->source, "", o->sets, o->write_anywhere};
        // Before anything runs: the graph with --set, bound to a recording of each kind, then with each
        // sweep combination. A combination that fails where the plain graph validates is a bad --sweep value
        // and stops the batch; a kind the graph cannot read at all fails its items one by one (rows with the
        // error), unless no kind validates: then nothing could run.
        std::set<std::string> kinds;
        std::string first_error;
        int kinds_ok = 0;
        for (const auto& r : recs.list) {
          if (!kinds.insert(r.kind).second) continue;
          GraphRunOptions v = base;
          v.stream = r.path;
          v.out = (out / r.name).string();
          try {
            prepare_graph(v, rt);
          } catch (const std::exception& e) {
            if (first_error.empty()) first_error = std::string(e.what());
            continue;
          }
          ++kinds_ok;
          for (std::size_t c = 0; c < combos.size(); ++c) {
            GraphRunOptions vc = v;
            vc.sets.insert(vc.sets.end(), combos[c].begin(), combos[c].end());
            try {
              prepare_graph(vc, rt);
            } catch (const std::exception& e) {
              std::string params;
              for (const auto& p : combos[c]) params += " " + p;
              throw std::runtime_error("batch: --sweep combination " + std::to_string(c) + " (" +
                                       params.substr(1) + ") does not validate on " + r.path + ":\n" +
                                       e.what());
            }
          }
        }
        if (kinds_ok == 0)
          throw std::runtime_error("batch: the graph does not validate on any recording:\n" + first_error);
        BatchReport rep;
        rep.identity = batch_identity(o->graph, o->source, o->sets, sweeps, recs, total);
        shard.identity = rep.identity;
        const auto t0 = std::chrono::steady_clock::now();
        int done = 0;
        for (int k : shard.trials) {
          const int r = k / C, c = k % C;
          BatchItem it = run_item(base, recs.list[std::size_t(r)], k, c, combos[std::size_t(c)],
                                  !sweeps.empty(), out, o->threads, rt);
          std::cerr << "batch: " << ++done << "/" << shard.trials.size() << " " << it.folder
                    << (it.error.empty() ? ": " + std::to_string(it.delivered) + " frames with outputs"
                                         : ": failed: " + it.error)
                    << "\n";
          shard.records.push_back(to_record(it));
          rep.items.push_back(std::move(it));
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        write_batch_files(out, rep, rep.timing_json(wall, o->threads), shard);
        std::cout << rep.table();
        return kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
