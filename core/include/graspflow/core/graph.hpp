// Graph files: parse, validate, override parameters.
//
// A graph file is JSON (see README "Graph format"):
//   { "name", "doc", "plugins": [...], "inputs": {name: type}, "nodes": [{id, stage, params, in}],
//     "outputs": {name: "node.port"}, "on_error": "stop"|"skip_frame", "max_in_flight": N }
// Validation is complete: it reports every problem at once, each with the file, a JSON pointer, the node
// id and the valid choices, and it never throws or crashes on any input (the malformed-graph corpus in
// tests/core/graphs_bad/ holds that to account).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "graspflow/core/error.hpp"
#include "graspflow/core/registry.hpp"

namespace gf {

class PluginLoader;

enum class ErrorPolicy { Stop, SkipFrame };

struct NodeSpec {
  std::string id;
  std::string stage;
  Json params = Json::object();
  std::vector<std::pair<std::string, std::string>> in;  // port -> "graph_input" or "node.port", file order
  std::string pointer;                                  // "/nodes/3"
  std::map<std::string, std::string> param_origin;      // param -> "--set id.param=..." when overridden
};

struct GraphSpec {
  std::string file;  // for messages; empty for graphs built in code
  std::string name, doc;
  std::vector<std::string> plugins;
  std::vector<std::pair<std::string, std::string>> inputs;  // name -> port type
  std::vector<NodeSpec> nodes;
  std::vector<std::pair<std::string, std::string>> outputs;  // name -> "node.port"
  ErrorPolicy on_error = ErrorPolicy::Stop;
  int max_in_flight = 0;  // 0: the executor's default (2 x threads)

  const NodeSpec* node(const std::string& id) const;
  NodeSpec* node(const std::string& id);
};

// Parse JSON text into a spec. Structural problems (not JSON, wrong types, missing keys) are appended to
// `diags`; the returned spec holds whatever could be read.
GraphSpec parse_graph(const std::string& text, const std::string& file, std::vector<Diagnostic>& diags);
GraphSpec parse_graph_json(const Json& doc, const std::string& file, std::vector<Diagnostic>& diags);
// Read a file; a missing or unreadable file is a diagnostic too.
GraphSpec read_graph_file(const std::string& path, std::vector<Diagnostic>& diags);

// Apply "node.param=VALUE" (VALUE is JSON; a bare word is taken as a string). Problems go to `diags`
// with pointer "--set" so the user sees which argument was wrong.
void apply_override(GraphSpec& spec, const std::string& assignment, std::vector<Diagnostic>& diags);

// Load the plugins the graph names (unknown or broken plugins become diagnostics at /plugins/i).
void load_plugins(const GraphSpec& spec, PluginLoader& loader, std::vector<Diagnostic>& diags);

// Check the spec against the registry: stages, ports, types, connections, params, ids, cycles, outputs.
void validate(const GraphSpec& spec, const Registry& registry, std::vector<Diagnostic>& diags);

// Split "node.port" into its two parts; no dot gives {ref, ""} (a graph input).
std::pair<std::string, std::string> split_ref(const std::string& ref);

}  // namespace gf
