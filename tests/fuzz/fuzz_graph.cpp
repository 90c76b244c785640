// libFuzzer target: the graph loader and validator, with the shipped plugins registered (vision, geometry,
// grasp, io, sim), i.e. what `graspflow validate` does with a graph file, then the compiler for graphs that
// validate. Any input either gives diagnostics, each naming the file and a JSON pointer, or validates and
// compiles to a plan with the graph's outputs; nothing else may escape (a ValidationError from compile would
// mean the validator let an invalid graph through, unless a stage constructor refused and is named), nothing
// may crash.
//
// The plugins are the suite's own build (their folder in GF_FUZZ_PLUGIN_DIR); the runtime (core) is compiled
// into this fuzzer with coverage, and the plugins bind to it (same soname), so every registry and validator
// branch is instrumented. Nodes of source and sink stages are not compiled (constructing them opens and
// creates files the fuzzer names); everything else is.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_plugins.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  gf::fuzz::shipped_plugins("fuzz_graph");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<gf::Diagnostic> diags;
  gf::fuzz::Plugins& p = gf::fuzz::shipped_plugins("fuzz_graph");
  gf::GraphSpec spec = gf::parse_graph(text, "fuzz.json", diags);
  gf::load_plugins(spec, p.loader, diags);
  gf::validate(spec, p.registry, diags);
  gf::fuzz::check_diagnostics(diags, [](const std::string& f) { return f == "fuzz.json"; });
  if (!diags.empty()) return 0;
  // A subgraph node names a file, not a stage (the fuzz input has no folder its files could come from;
  // fuzz_subgraph fuzzes trees of files): nothing more to compile here.
  for (const auto& n : spec.nodes)
    if (!n.graph.empty()) return 0;
  gf::fuzz::check_compiles(spec, p.registry, "fuzz_graph");
  return 0;
}
