// The stage registry: contracts and factories of every stage that plugins registered.
//
// A plugin's registration function adds its stages here. Registering a name twice is an error that names
// both plugin files. The registry is filled while plugins load (single-threaded) and then only read.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "graspflow/core/contract.hpp"
#include "graspflow/core/stage.hpp"

namespace gf {

using StageFactory = std::function<std::unique_ptr<Stage>(const Params&)>;

struct StageEntry {
  Contract contract;
  StageFactory factory;
  std::string plugin;       // short plugin name ("vision"), empty for stages registered in code
  std::string plugin_file;  // absolute path of the .so
};

class Registry {
 public:
  // Throws PluginError when `contract.name` is already registered (naming both providers).
  void add(Contract contract, StageFactory factory);

  // Register a stage class with a static `contract()` and a constructor taking Params.
  template <typename S>
  void add() {
    add(S::contract(), [](const Params& p) { return std::make_unique<S>(p); });
  }

  const StageEntry* find(const std::string& name) const;
  void remove(const std::string& name) { entries_.erase(name); }
  std::vector<std::string> names() const;
  const std::map<std::string, StageEntry>& entries() const { return entries_; }

  // Set by the plugin loader while a plugin's registration function runs.
  void set_current_plugin(std::string name, std::string file) {
    current_plugin_ = std::move(name);
    current_file_ = std::move(file);
  }

 private:
  std::map<std::string, StageEntry> entries_;
  std::string current_plugin_, current_file_;
};

}  // namespace gf
