// One graph over one stream, as `graspflow run` does it, shared by `run` and `batch`: read the graph file
// (and its subgraphs), bind the stream, apply the --set overrides, validate, resolve read paths, confine
// write paths to the output folder, compile; then each delivered frame as one JSON Lines line.
#pragma once

#include <string>
#include <vector>

#include "graspflow/cli.hpp"
#include "graspflow/core/graspflow.hpp"

namespace gf::cli {

struct GraphRunOptions {
  std::string graph, stream, source;  // stream "": the graph has its own source node
  std::string out;                    // "": sinks write under kDefaultOutDir
  std::vector<std::string> sets;      // "node.param=VALUE"
  bool write_anywhere = false;
};

// The spec ready to compile; every problem at once as a ValidationError (nothing is created on the file
// system: create the output folder, then Graph::compile).
GraphSpec prepare_graph(const GraphRunOptions& o, Runtime& rt);

// {"frame": i, "t": seconds, "outputs": {name: JSON or null}}: a line of outputs.jsonl.
Json frame_json(const Frame& f);

// summary.json of a run that ended: frames, delivered, dropped, interrupted, wall_s, threads, nodes.
Json run_summary_json(const GraphRunOptions& o, const RunSummary& sum, const Graph& g, int threads);

// "(source: missing file 1, sync: unsynced 1)" or "": why frames were dropped, for the stderr line.
std::string dropped_reasons(const Graph& g);

}  // namespace gf::cli
