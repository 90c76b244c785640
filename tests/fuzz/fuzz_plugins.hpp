// What fuzz_graph and fuzz_subgraph share: the shipped plugins loaded once (from GF_FUZZ_PLUGIN_DIR, the
// suite's build/plugins), the checks every diagnostic must pass, and the compile of a graph that validated.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

#include "graspflow/core/graspflow.hpp"

#define FUZZ_CHECK(cond)                                                                   \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "fuzz: check failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)

namespace gf::fuzz {

struct Plugins {
  Registry registry;
  PluginLoader loader{registry};
};

// The registry with the shipped plugins (types, vision, geometry, grasp, io, sim); exits 2 when one cannot
// be loaded (a broken build, not a finding).
inline Plugins& shipped_plugins(const char* target) {
  static Plugins* p = [&] {
    const char* dir = std::getenv("GF_FUZZ_PLUGIN_DIR");
    if (!dir) {
      std::fprintf(stderr, "%s: set GF_FUZZ_PLUGIN_DIR to the build's plugins folder\n", target);
      std::exit(2);
    }
    unsetenv("GRASPFLOW_PLUGIN_PATH");
    auto* q = new Plugins;
    q->loader.add_search_path(dir);
    for (const char* name : {"types", "vision", "geometry", "grasp", "io", "sim"}) {
      try {
        q->loader.load(name);
      } catch (const std::exception& e) {
        if (std::string(name) == "types") continue;  // a library, not necessarily a plugin
        std::fprintf(stderr, "%s: %s\n", target, e.what());
        std::exit(2);
      }
    }
    return q;
  }();
  return *p;
}

// Every diagnostic names a file (one that `in_tree` accepts), points into it with a JSON pointer and says
// what is wrong; its text starts with the file.
template <class InTree>
void check_diagnostics(const std::vector<Diagnostic>& diags, InTree in_tree) {
  for (const auto& d : diags) {
    FUZZ_CHECK(!d.file.empty() && in_tree(d.file));
    FUZZ_CHECK(d.pointer.empty() || d.pointer[0] == '/');
    FUZZ_CHECK(!d.message.empty());
    FUZZ_CHECK(d.str().rfind(d.file, 0) == 0);
  }
}

// A spec that validated compiles, with its outputs, unless a stage constructor refuses (a param combination
// its contract cannot express), and then that node is named; anything else means the validator let an
// invalid graph through. Graphs holding a source or a sink are not compiled: constructing those opens and
// creates files the input names.
inline bool opens_files(const GraphSpec& spec, const Registry& registry) {
  for (const auto& n : spec.nodes) {
    if (!n.graph.empty()) {  // a map over a subgraph: its body
      FUZZ_CHECK(n.sub);     // validation read every file
      if (opens_files(*n.sub, registry)) return true;
      continue;
    }
    const StageEntry* e = registry.find(n.stage);
    FUZZ_CHECK(e);  // validation checked every stage name
    if (e->contract.source || n.stage.find("_sink") != std::string::npos) return true;
  }
  return false;
}
inline void check_compiles(const GraphSpec& spec, const Registry& registry, const char* target) {
  if (opens_files(spec, registry)) return;
  try {
    Graph g = Graph::compile(spec, registry);
    FUZZ_CHECK(g.output_names().size() == spec.outputs.size());
  } catch (const ValidationError& e) {
    for (const auto& d : e.diagnostics()) {
      const bool ctor = d.message.find("could not start") != std::string::npos && !d.node.empty();
      if (!ctor)
        std::fprintf(stderr, "%s: validated, then refused by compile: %s\n", target, d.str().c_str());
      FUZZ_CHECK(ctor);
    }
  }
}

}  // namespace gf::fuzz
