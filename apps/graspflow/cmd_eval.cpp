// graspflow eval --protocol top|side: the reference's 50-trial test protocols, graspflow beside the
// reference.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "graspflow/cli.hpp"
#include "graspflow/mission/eval.hpp"

namespace gf::cli {
namespace {

// Quote for /bin/sh.
std::string sh(const std::string& s) {
  std::string r = "'";
  for (char c : s) r += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return r + "'";
}

Registrar reg(
    "eval", "Evaluate the top or side grasp protocol over N simulated trials, beside the reference's figures",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string protocol = "top", odometry = "perfect", out, graphs;
        int trials = 50;
        uint64_t seed = 1;
        bool json = false;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("--protocol", o->protocol,
                     "top (lying cylinder on the floor) or side (standing on a shelf)")
          ->check(CLI::IsMember({"top", "side"}));
      app.add_option("--trials", o->trials, "Number of trials")->check(CLI::Range(1, 100000));
      app.add_option("--seed", o->seed, "Seed of the trial worlds, the sensor noise and the odometry");
      app.add_option("--odometry", o->odometry, "Odometry model: perfect or noisy")
          ->check(CLI::IsMember({"perfect", "noisy"}));
      app.add_option("--out", o->out, "Folder for trials.csv, eval.json, table.txt and the PNG plots");
      app.add_option("--graphs", o->graphs, "Folder holding detect.json, top_grasp.json, side_grasp.json");
      app.add_flag("--json", o->json, "Print one JSON object instead of the table");
      o->plugins.add_to(app);
      app.footer("Example: graspflow eval --protocol side --trials 50 --odometry noisy --out out/eval_side");
      return [o] {
        Runtime rt(o->plugins);
        mission::Perception per(rt.loader, o->graphs.empty() ? mission::default_graphs_dir() : o->graphs);
        mission::EvalConfig cfg;
        cfg.protocol = mission::parse_protocol(o->protocol);
        cfg.odometry = mission::parse_odometry(o->odometry);
        cfg.trials = o->trials;
        cfg.seed = o->seed;
        const bool tty = ::isatty(2);
        cfg.progress = [tty](int done, int total) {
          if (tty) {
            std::fprintf(stderr, "\reval: trial %d/%d ", done, total);
            if (done == total) std::fprintf(stderr, "\n");
          } else if (done % 10 == 0 || done == total) {
            std::fprintf(stderr, "eval: trial %d/%d\n", done, total);
          }
        };
        mission::EvalReport rep = mission::run_eval(cfg, per);
        nlohmann::json j = rep.to_json();
        std::string table = rep.table();
        if (!o->out.empty()) {
          namespace fs = std::filesystem;
          fs::path out(o->out);
          write_file_atomic((out / "trials.csv").string(), rep.csv());
          write_file_atomic((out / "eval.json").string(), j.dump(2) + "\n");
          write_file_atomic((out / "table.txt").string(), table);
          std::string scripts = mission::default_scripts_dir();
          if (scripts.empty()) {
            std::cerr << "warning: scripts/plot_eval.py not found; no plots\n";
          } else {
            std::string cmd = "/usr/bin/python3 " + sh((fs::path(scripts) / "plot_eval.py").string()) + " " +
                              sh((out / "trials.csv").string()) + " " + sh(out.string()) + " " +
                              sh(o->protocol);
            if (std::system(cmd.c_str()) != 0) std::cerr << "warning: plotting failed: " << cmd << "\n";
          }
          std::cerr << "eval: wrote " << (out / "trials.csv").string()
                    << ", eval.json, table.txt and plots\n";
        }
        if (o->json)
          std::cout << j.dump(2) << "\n";
        else
          std::cout << table;
        return kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
