// Plumbing shared by the `graspflow` subcommands: registration, plugin search options, exit codes,
// atomic file output, and the progress bar.
//
// A subcommand is one file with a static registrar:
//   static gf::cli::Registrar reg("dot", "Graphviz DOT of a graph", [](CLI::App& app) {
//     auto opts = std::make_shared<Opts>();  app.add_option(...);
//     return [opts] { ...; return gf::cli::kOk; };
//   });
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "graspflow/core/graspflow.hpp"

namespace gf::cli {

constexpr int kOk = 0;
constexpr int kInvalidInput = 1;  // invalid input, failed validation, a stage error
constexpr int kUsage = 2;         // bad command line

using Action = std::function<int()>;
using Setup = std::function<Action(CLI::App& sub)>;

struct Registrar {
  Registrar(const char* name, const char* description, Setup setup);
};

struct CommandInfo {
  std::string name, description;
  Setup setup;
};
std::vector<CommandInfo>& commands();

// An option that takes one value per use and may be repeated (`--set a=1 --set b=2`), collected in order.
CLI::Option* add_repeatable(CLI::App& app, const std::string& name, std::vector<std::string>& into,
                            const std::string& doc);

// --plugin-path DIR and --plugin-file PATH (both repeatable) on a subcommand. Runtime builds a loader with
// those folders searched first and those files loaded up front: the only ways to load a plugin from a
// chosen place (a graph's `plugins` are short names on the search path).
struct PluginOptions {
  std::vector<std::string> paths, files;
  void add_to(CLI::App& app);
};
struct Runtime {
  Registry registry;
  PluginLoader loader{registry};
  explicit Runtime(const PluginOptions& opts);
};

// Write `content` to `path` atomically: a temporary file in the same folder, then rename.
void write_file_atomic(const std::string& path, const std::string& content);

// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  void update(uint64_t done, int64_t total);
  void done();

 private:
  std::string label_;
  bool tty_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{}, start_;
};

}  // namespace gf::cli
