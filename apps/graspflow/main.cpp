// graspflow: run, inspect and check RGB-D perception graphs; simulate, fly and evaluate the grasp mission.
#include <malloc.h>

#include <iostream>

#include "graspflow/cli.hpp"
#include "graspflow/plugins/types.hpp"

int main(int argc, char** argv) {
  // Per-frame images (a 640x480 mask, depth, clouds) are freed and allocated again every frame. Keep
  // them in the heap instead of returning them to the kernel: a fresh page costs ~10 us on a VM, so
  // mmap-per-frame would dominate stages that take a fraction of a millisecond.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  gf::ensure_port_types_registered();  // port type names for JSON output and errors
  CLI::App app{
      "graspflow: a dataflow runtime for RGB-D perception and grasp planning.\n"
      "Graphs (JSON) wire stages from plugins; every graph is validated completely before it runs.\n"
      "Exit codes: 0 success, 1 invalid input or failed validation, 2 usage error.",
      "graspflow"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "graspflow 0.1.0");
  std::vector<std::pair<CLI::App*, gf::cli::Action>> actions;
  for (auto& c : gf::cli::commands()) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    actions.emplace_back(sub, c.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : gf::cli::kUsage;
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const gf::ValidationError& e) {
    std::cerr << e.what();
    return gf::cli::kInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return gf::cli::kInvalidInput;
  }
  return gf::cli::kUsage;
}
