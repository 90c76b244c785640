// Graph files: parse, validate, override parameters.
//
// A graph file is JSON (see README "Graph format"):
//   { "name", "doc", "plugins": [...], "inputs": {name: type}, "nodes": [{id, stage, params, in}],
//     "outputs": {name: "node.port"}, "on_error": "stop"|"skip_frame", "max_in_flight": N,
//     "params": {exposed: "node.param"} }
// A node runs a stage (`stage`) or a subgraph file (`graph`, relative to the including file); with `map`
// ({body_port: "list source"}) it runs that body once per element of a list and its outputs are lists.
// read_graph_file reads subgraph files too (the whole tree, with the path rules of README "Graph files
// are data"); load_plugins and validate cover the whole tree, and report a problem inside a subgraph at
// the outer node, the message holding the chain: `outer.json:/nodes/1/graph: [node detect] -> inner.json:
// /nodes/0/params/hue: [node red] ...`. compile() flattens subgraphs (flatten()), so they cost nothing per
// frame.
// Validation is complete: it reports every problem at once, each with the file, a JSON pointer, the node
// id and the valid choices, and it never throws or crashes on any input (the malformed-graph corpus in
// tests/core/graphs_bad/ holds that to account).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "graspflow/core/error.hpp"
#include "graspflow/core/registry.hpp"

namespace gf {

class PluginLoader;
struct GraphSpec;

enum class ErrorPolicy { Stop, SkipFrame };

struct NodeSpec {
  std::string id;
  std::string stage;
  Json params = Json::object();
  std::vector<std::pair<std::string, std::string>> in;  // port -> "graph_input" or "node.port", file order
  std::string pointer;                                  // "/nodes/3"
  std::map<std::string, std::string> param_origin;      // param -> "--set id.param=..." when overridden
  std::string file;   // the graph file this node was written in when not GraphSpec::file (subgraphs)
  std::string graph;  // subgraph file as written in the node ("" for a stage node)
  std::shared_ptr<GraphSpec> sub;  // that file, read (null when it could not be read or was refused)
  std::vector<std::pair<std::string, std::string>> map;  // body port -> list source (a map node)
  // Set by flatten() on a node that came out of a subgraph and feeds something in its own file (another
  // node, or the file's outputs): it runs only while the including graph uses what it feeds.
  bool feeds_in_its_file = false;
};

struct GraphSpec {
  std::string file;  // for messages; empty for graphs built in code
  std::string name, doc;
  std::vector<std::string> plugins;
  std::vector<std::pair<std::string, std::string>> inputs;  // name -> port type
  std::vector<NodeSpec> nodes;
  std::vector<std::pair<std::string, std::string>> outputs;  // name -> "node.port"
  ErrorPolicy on_error = ErrorPolicy::Stop;
  int max_in_flight = 0;                                    // 0: the executor's default (2 x threads)
  std::vector<std::pair<std::string, std::string>> params;  // exposed name -> "node.param" (subgraphs)

  const NodeSpec* node(const std::string& id) const;
  NodeSpec* node(const std::string& id);
};

// Parse JSON text into a spec. Structural problems (not JSON, wrong types, missing keys) are appended to
// `diags`; the returned spec holds whatever could be read.
GraphSpec parse_graph(const std::string& text, const std::string& file, std::vector<Diagnostic>& diags);
GraphSpec parse_graph_json(const Json& doc, const std::string& file, std::vector<Diagnostic>& diags);
// Read a file and the subgraph files it names; a missing or unreadable file is a diagnostic too.
GraphSpec read_graph_file(const std::string& path, std::vector<Diagnostic>& diags);
// Read the subgraph files `spec` names (read_graph_file does this; call it for specs parsed from text).
// Relative paths resolve against the folder of `spec.file` (the working directory for specs built in code).
void read_subgraphs(GraphSpec& spec, std::vector<Diagnostic>& diags);

// Apply "node.param=VALUE" (VALUE is JSON; a bare word is taken as a string). Problems go to `diags`
// with pointer "--set" so the user sees which argument was wrong.
void apply_override(GraphSpec& spec, const std::string& assignment, std::vector<Diagnostic>& diags);

// Load the plugins the graph names (unknown or broken plugins become diagnostics at /plugins/i).
void load_plugins(const GraphSpec& spec, PluginLoader& loader, std::vector<Diagnostic>& diags);

// Check the spec against the registry: stages, ports, types, connections, params, ids, cycles, outputs.
void validate(const GraphSpec& spec, const Registry& registry, std::vector<Diagnostic>& diags);

// Split "node.port" into its two parts; no dot gives {ref, ""} (a graph input).
std::pair<std::string, std::string> split_ref(const std::string& ref);

// The contract a node presents to the rest of its graph: its stage's, a subgraph's (its inputs, outputs and
// exposed params), or a map's (the body's, with the mapped port taking the list and every output a
// `list<T>`). nullptr when it cannot be derived (unknown stage, unreadable subgraph): validate says why.
std::shared_ptr<const Contract> node_contract(const NodeSpec& node, const Registry& registry);
// A subgraph file's contract: inputs, outputs (types resolved through its nodes) and exposed params
// (the inner param's spec under the exposed name, its default the value the file sets). Name = the file.
std::shared_ptr<const Contract> graph_contract(const GraphSpec& spec, const Registry& registry);
// The same spec with every subgraph node replaced by its nodes (ids "outer/inner"), outer param values
// applied to the inner nodes they expose, references rewritten; map bodies stay as they are (the executor
// compiles each body on its own). An inner node is left out when it feeds only subgraph outputs that
// the including graph does not use (find_cylinders.json takes detect_red.json's masks, not its blobs, so
// `detect/blobs` does not run); the graph's own nodes all stay, and so does an inner node that feeds
// nothing in its own file (a sink: it writes something). Assumes `spec` is valid.
GraphSpec flatten(const GraphSpec& spec);

}  // namespace gf
