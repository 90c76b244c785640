// libFuzzer target: a tree of graph files, as `graspflow validate` reads it: the top file, the subgraph
// files it names (relative to its folder), theirs, with map nodes over subgraphs, exposed params, cycles of
// files, paths that try to leave the folder. The input is up to four files separated by a line "=====":
// g0.json (the top graph), g1.json, g2.json, g3.json, written into a private folder (a file the input does
// not hold is absent there: a missing subgraph). Invariants: reading, loading plugins and validating give
// diagnostics, each naming one of those files (never one outside the folder) and a JSON pointer, or a tree
// that flattens into a graph without subgraph nodes (map bodies stay) and compiles to a plan with the top
// graph's outputs; nothing else escapes, nothing crashes. Flattening a valid tree must keep every output.
// The shipped plugins come from GF_FUZZ_PLUGIN_DIR, as for fuzz_graph.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz_plugins.hpp"

namespace {
namespace fs = std::filesystem;
constexpr int kFiles = 4;
const char* const kNames[kFiles] = {"g0.json", "g1.json", "g2.json", "g3.json"};
fs::path g_dir;

void remove_dir() {
  std::error_code ec;
  fs::remove_all(g_dir, ec);
}

// The input's files: split on lines that are exactly "=====".
std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> files(1);
  std::size_t at = 0;
  while (at <= text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(at, end - at);
    if (line == "=====" && int(files.size()) < kFiles)
      files.emplace_back();
    else
      files.back() += line + (end < text.size() ? "\n" : "");
    at = end + 1;
  }
  return files;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  gf::fuzz::shipped_plugins("fuzz_subgraph");
  std::string tmpl = (fs::temp_directory_path() / "fuzz_subgraph.XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    std::perror("fuzz_subgraph: mkdtemp");
    std::exit(2);
  }
  g_dir = fs::canonical(tmpl);
  std::atexit(remove_dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> files = split(std::string(reinterpret_cast<const char*>(data), size));
  for (int k = 0; k < kFiles; ++k) {
    const fs::path f = g_dir / kNames[k];
    if (k < int(files.size())) {
      std::ofstream(f, std::ios::binary) << files[std::size_t(k)];
    } else {
      std::error_code ec;
      fs::remove(f, ec);
    }
  }
  gf::fuzz::Plugins& p = gf::fuzz::shipped_plugins("fuzz_subgraph");
  std::vector<gf::Diagnostic> diags;
  gf::GraphSpec spec = gf::read_graph_file((g_dir / kNames[0]).string(), diags);
  gf::load_plugins(spec, p.loader, diags);
  gf::validate(spec, p.registry, diags);
  const std::string dir = g_dir.string() + "/";
  gf::fuzz::check_diagnostics(diags, [&](const std::string& f) {
    // A file of the tree: in the folder, by a path that does not climb out of it.
    return f.rfind(dir, 0) == 0 && f.find("/..") == std::string::npos;
  });
  if (!diags.empty()) return 0;
  const gf::GraphSpec flat = gf::flatten(spec);
  FUZZ_CHECK(flat.outputs.size() == spec.outputs.size());
  for (const auto& n : flat.nodes) FUZZ_CHECK(n.graph.empty() || !n.map.empty());  // only map bodies stay
  gf::fuzz::check_compiles(spec, p.registry, "fuzz_subgraph");
  return 0;
}
