#include "graspflow/core/plugin.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "graspflow/core/error.hpp"

namespace fs = std::filesystem;

namespace gf {

namespace {

// The folder holding libgraspflow_core.so, found from one of its own symbols.
std::string core_library_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&core_library_dir), &info) && info.dli_fname)
    return fs::path(info.dli_fname).parent_path().string();
  return {};
}

std::string list(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "\n  " + x;
  return s.empty() ? "\n  (no folders)" : s;
}

bool looks_like_path(const std::string& s) {
  return s.find('/') != std::string::npos || (s.size() > 3 && s.substr(s.size() - 3) == ".so");
}

}  // namespace

void PluginLoader::add_search_path(const std::string& folder) {
  paths_.push_back(folder);
}

std::vector<std::string> PluginLoader::search_path() const {
  std::vector<std::string> out = paths_;
  if (const char* env = std::getenv("GRASPFLOW_PLUGIN_PATH")) {
    std::string s = env;
    std::size_t pos = 0;
    while (pos <= s.size()) {
      std::size_t next = s.find(':', pos);
      if (next == std::string::npos) next = s.size();
      if (next > pos) out.push_back(s.substr(pos, next - pos));
      pos = next + 1;
    }
  }
  std::string core = core_library_dir();
  if (!core.empty()) {
    out.push_back(
        (fs::path(core).parent_path() / "plugins").string());  // build tree: build/lib, build/plugins
    out.push_back(
        (fs::path(core) / "graspflow" / "plugins").string());  // install: <prefix>/lib/graspflow/plugins
  }
#ifdef GF_INSTALL_PLUGIN_DIR
  out.push_back(GF_INSTALL_PLUGIN_DIR);
#endif
  std::vector<std::string> unique;
  std::set<std::string> seen;
  for (auto& p : out) {
    std::error_code ec;
    auto canon = fs::weakly_canonical(p, ec).string();
    if (seen.insert(ec ? p : canon).second) unique.push_back(ec ? p : canon);
  }
  return unique;
}

std::string PluginLoader::find(const std::string& name) const {
  const std::string file = "libgraspflow_" + name + ".so";
  for (const auto& dir : search_path()) {
    std::error_code ec;
    fs::path p = fs::path(dir) / file;
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return {};
}

const LoadedPlugin& PluginLoader::load(const std::string& name_or_path) {
  if (auto it = loaded_.find(name_or_path); it != loaded_.end()) return it->second;
  for (const auto& [n, p] : loaded_)
    if (p.file == name_or_path) return p;

  std::string file;
  if (looks_like_path(name_or_path)) {
    file = name_or_path;
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) throw PluginError("plugin file `" + file + "` does not exist");
  } else {
    file = find(name_or_path);
    if (file.empty())
      throw PluginError("plugin `" + name_or_path + "` not found: no libgraspflow_" + name_or_path +
                        ".so in the plugin search path (--plugin-path, GRASPFLOW_PLUGIN_PATH, build and "
                        "install folders):" +
                        list(search_path()));
  }

  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* err = dlerror();
    throw PluginError("plugin `" + name_or_path + "`: cannot load " + file + ": " +
                      (err ? err : "unknown dlopen error"));
  }
  dlerror();
  void* sym = dlsym(handle, GF_PLUGIN_ENTRY_SYMBOL);
  if (!sym) {
    const char* e = dlerror();
    const std::string err = e ? e : "symbol not found";  // copy before dlclose frees it
    dlclose(handle);
    throw PluginError("`" + file + "` is not a graspflow plugin: it does not export the entry point `" +
                      GF_PLUGIN_ENTRY_SYMBOL + "` (define it with GF_PLUGIN(...)); dlsym: " + err);
  }
  auto entry = reinterpret_cast<gf_plugin_entry_fn>(sym);
  const gf_plugin_info* info = entry();
  if (!info) {
    dlclose(handle);
    throw PluginError("`" + file + "`: entry point `" GF_PLUGIN_ENTRY_SYMBOL "` returned null");
  }
  if (info->abi_version != GF_PLUGIN_ABI_VERSION) {
    int theirs = info->abi_version;
    dlclose(handle);
    throw PluginError("plugin `" + file + "` was built for plugin ABI version " + std::to_string(theirs) +
                      ", this graspflow runtime has ABI version " + std::to_string(GF_PLUGIN_ABI_VERSION) +
                      "; rebuild the plugin against this graspflow");
  }
  if (!info->name || !info->register_stages) {
    dlclose(handle);
    throw PluginError("`" + file + "`: plugin info has no name or no registration function");
  }

  LoadedPlugin lp{info->name, info->version ? info->version : "", file, {}};
  auto before = registry_.names();
  registry_.set_current_plugin(lp.name, file);
  try {
    info->register_stages(&registry_);
  } catch (...) {
    // All or nothing: a plugin whose registration fails leaves no stage behind.
    registry_.set_current_plugin({}, {});
    std::set<std::string> old(before.begin(), before.end());
    for (const auto& n : registry_.names())
      if (!old.count(n)) registry_.remove(n);
    throw;
  }
  registry_.set_current_plugin({}, {});
  std::set<std::string> old(before.begin(), before.end());
  for (const auto& n : registry_.names())
    if (!old.count(n)) lp.stages.push_back(n);
  // Handles stay open for the life of the process: registered factories and types live in them.
  return loaded_.emplace(lp.name, std::move(lp)).first->second;
}

std::vector<std::string> PluginLoader::load_all() {
  std::vector<std::string> errors;
  std::set<std::string> names;
  for (const auto& dir : search_path()) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string f = e.path().filename().string();
      if (f.rfind("libgraspflow_", 0) == 0 && e.path().extension() == ".so") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::string stem = f.filename().string();
      stem = stem.substr(13, stem.size() - 16);
      if (!names.insert(stem).second) continue;
      if (loaded_.count(stem)) continue;
      try {
        load(f.string());
      } catch (const PluginError& e) {
        errors.push_back(e.what());
      }
    }
  }
  return errors;
}

}  // namespace gf
