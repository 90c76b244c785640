#include "graspflow/core/registry.hpp"

#include "graspflow/core/error.hpp"

namespace gf {

void Registry::add(Contract contract, StageFactory factory) {
  const std::string name = contract.name;
  if (auto it = entries_.find(name); it != entries_.end()) {
    auto who = [](const StageEntry& e) {
      return e.plugin_file.empty() ? std::string("code in this program")
                                   : "plugin `" + e.plugin + "` (" + e.plugin_file + ")";
    };
    StageEntry now{Contract{}, {}, current_plugin_, current_file_};
    throw PluginError("stage `" + name + "` is registered twice: by " + who(it->second) + " and by " +
                      who(now) + "; stage names must be unique across plugins");
  }
  entries_.emplace(name, StageEntry{std::move(contract), std::move(factory), current_plugin_, current_file_});
}

const StageEntry* Registry::find(const std::string& name) const {
  auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : &it->second;
}

std::vector<std::string> Registry::names() const {
  std::vector<std::string> v;
  for (const auto& [n, e] : entries_) v.push_back(n);
  return v;
}

}  // namespace gf
