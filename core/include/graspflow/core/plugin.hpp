// Plugins: shared libraries that register stages.
//
// A plugin is `libgraspflow_<name>.so` exporting one C function:
//
//   extern "C" const gf_plugin_info* graspflow_plugin(void);
//
// returning its ABI version (must equal GF_PLUGIN_ABI_VERSION), name, version and a registration
// function. Use GF_PLUGIN(name, version, fn) to define it. Graphs name plugins by their short name.
//
// Search order for a short name: the folders given with --plugin-path, then GRASPFLOW_PLUGIN_PATH
// (colon-separated), then the build tree's plugin folder, then the install prefix's. A plugin that cannot
// load throws PluginError saying exactly why: the folders searched, the dlerror() text, the missing entry
// point, or both ABI versions.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "graspflow/core/registry.hpp"

#define GF_PLUGIN_ABI_VERSION 1

extern "C" {
typedef void (*gf_register_fn)(gf::Registry* registry);
struct gf_plugin_info {
  int abi_version;
  const char* name;
  const char* version;
  gf_register_fn register_stages;
};
typedef const gf_plugin_info* (*gf_plugin_entry_fn)(void);
}

#define GF_PLUGIN_ENTRY_SYMBOL "graspflow_plugin"

#define GF_PLUGIN(NAME, VERSION, REGISTER_FN)                                                  \
  extern "C" __attribute__((visibility("default"))) const gf_plugin_info* graspflow_plugin() { \
    static const gf_plugin_info info{GF_PLUGIN_ABI_VERSION, NAME, VERSION, REGISTER_FN};       \
    return &info;                                                                              \
  }

namespace gf {

struct LoadedPlugin {
  std::string name, version, file;
  std::vector<std::string> stages;
};

class PluginLoader {
 public:
  explicit PluginLoader(Registry& registry) : registry_(registry) {}

  void add_search_path(const std::string& folder);  // --plugin-path, searched first, in order added
  // Search folders in order: added paths, GRASPFLOW_PLUGIN_PATH, build tree, install prefix.
  std::vector<std::string> search_path() const;

  // Load by short name ("vision") or by path to a .so. Loading the same plugin twice is a no-op.
  const LoadedPlugin& load(const std::string& name_or_path);
  // Every libgraspflow_*.so in the search path (first hit per name wins); errors are returned, not thrown.
  std::vector<std::string> load_all();
  // Resolve a short name to a file, or "" when absent.
  std::string find(const std::string& name) const;

  const std::map<std::string, LoadedPlugin>& loaded() const { return loaded_; }
  Registry& registry() { return registry_; }
  const Registry& registry() const { return registry_; }

 private:
  Registry& registry_;
  std::vector<std::string> paths_;
  std::map<std::string, LoadedPlugin> loaded_;  // by short name
};

}  // namespace gf
