#include "graspflow/cli.hpp"

#include <cerrno>
#include <cstring>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace gf::cli {

std::vector<CommandInfo>& commands() {
  static std::vector<CommandInfo> c;
  return c;
}

Registrar::Registrar(const char* name, const char* description, Setup setup) {
  commands().push_back({name, description, std::move(setup)});
}

CLI::Option* add_repeatable(CLI::App& app, const std::string& name, std::vector<std::string>& into,
                            const std::string& doc) {
  return app.add_option(name, into, doc)
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void PluginOptions::add_to(CLI::App& app) {
  add_repeatable(app, "--plugin-path", paths,
                 "Folder searched for libgraspflow_<name>.so before GRASPFLOW_PLUGIN_PATH and the build and "
                 "install plugin folders (repeatable)")
      ->type_name("DIR");
  add_repeatable(app, "--plugin-file", files,
                 "Load this plugin file (a libgraspflow_<name>.so anywhere); graphs then use it by its name "
                 "(repeatable). Graph files cannot load plugin files themselves")
      ->type_name("PATH");
}

Runtime::Runtime(const PluginOptions& opts) {
  for (const auto& p : opts.paths) loader.add_search_path(p);
  for (const auto& f : opts.files) {
    std::filesystem::path p(f);
    if (!p.has_parent_path()) p = std::filesystem::path(".") / p;  // a file, never a short name
    try {
      loader.load(p.string());
    } catch (const PluginError& e) {
      throw PluginError(std::string("--plugin-file ") + f + ": " + e.what());
    }
  }
}

void write_file_atomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  fs::path tmp = p;
  tmp += ".tmp" + std::to_string(::getpid());
  // On any failure the temporary is removed: nothing half-written is left behind.
  auto fail = [&](const std::string& why) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write `" + p.string() + "`: " + why);
  };
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) fail(std::strerror(errno));
    f << content;
    f.flush();
    if (!f.good()) fail(std::strerror(errno));
  }
  std::error_code ec;
  fs::rename(tmp, p, ec);
  if (ec) fail(ec.message());
}

Progress::Progress(std::string label)
    : label_(std::move(label)), tty_(::isatty(2)), start_(std::chrono::steady_clock::now()) {}
Progress::~Progress() {
  done();
}

void Progress::update(uint64_t done, int64_t total) {
  if (!tty_) return;
  auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  drawn_ = true;
  double el = std::chrono::duration<double>(now - start_).count();
  double fps = el > 0 ? double(done) / el : 0;
  if (total > 0) {
    int width = 30, fill = int(width * double(done) / double(total));
    std::string bar(std::size_t(std::min(fill, width)), '#');
    bar.resize(std::size_t(width), '.');
    std::fprintf(stderr, "\r%s [%s] %llu/%lld frames %.1f fps ", label_.c_str(), bar.c_str(),
                 (unsigned long long)done, (long long)total, fps);
  } else {
    std::fprintf(stderr, "\r%s %llu frames %.1f fps ", label_.c_str(), (unsigned long long)done, fps);
  }
  std::fflush(stderr);
}

void Progress::done() {
  if (tty_ && drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

}  // namespace gf::cli
