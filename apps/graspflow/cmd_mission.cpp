// graspflow mission [WORLD]: the autonomous grasp mission in closed loop against the simulator.
#include <filesystem>
#include <iostream>

#include "graspflow/cli.hpp"
#include "graspflow/mission/mission.hpp"
#include "graspflow/stages/sim/world.hpp"

namespace gf::cli {
namespace {

Registrar reg(
    "mission",
    "Fly the autonomous grasp mission (scan, detect, approach, classify, grasp) against the simulator",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string world, odometry = "perfect", out, graphs;
        uint64_t seed = 1;
        double budget_s = 0;
        bool json = false, map = true;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("world", o->world, "World file (default: the embedded mission world)");
      app.add_option("--odometry", o->odometry, "Odometry model: perfect or noisy")
          ->check(CLI::IsMember({"perfect", "noisy"}));
      app.add_option("--seed", o->seed, "Seed of the sensor noise and the hover wander");
      app.add_option("--out", o->out,
                     "Folder for report.json, log.txt, the overlay images and flight_path.png");
      app.add_option("--graphs", o->graphs,
                     "Folder holding detect.json, top_grasp.json, side_grasp.json (and side_forward.json for "
                     "the forward view; else side_grasp.json)");
      app.add_flag("--json", o->json, "Print one JSON object (the state log goes to stderr)");
      app.add_option("--budget", o->budget_s,
                     "Flight budget (s): then the drone returns and lands (default: from the scan)")
          ->check(CLI::NonNegativeNumber);
      app.add_flag(
          "--map,!--no-map", o->map,
          "Check every flight against the occupancy map built from the depth frames (a survey of the "
          "room first) and plan around what blocks it (OctoMap + OMPL; the default). --no-map flies "
          "every flight as asked, unchecked: the drone then hits furniture in unseen rooms");
      o->plugins.add_to(app);
      app.footer("Example: graspflow mission --odometry noisy --out out/mission");
      return [o] {
        sim::World world;
        try {
          world = o->world.empty() ? sim::builtin_world("mission") : sim::load_world(o->world);
        } catch (const sim::WorldError& e) {
          std::cerr << "error: world rejected before take-off:\n";
          for (const auto& p : e.problems()) std::cerr << "  " << p << "\n";
          return kInvalidInput;
        }
        Runtime rt(o->plugins);
        mission::Perception per(rt.loader, o->graphs.empty() ? mission::default_graphs_dir() : o->graphs);
        mission::MissionConfig cfg;
        cfg.drone.odometry = mission::parse_odometry(o->odometry);
        cfg.seed = o->seed;
        cfg.flight_budget_s = o->budget_s;
        cfg.flight.use_map = o->map;
        cfg.out_dir = o->out;
        std::ostream& logs = o->json ? std::cerr : std::cout;
        cfg.log = [&logs](const std::string& line) { logs << line << "\n"; };
        mission::MissionReport rep = mission::Mission(world, cfg, per).run();
        nlohmann::json j = rep.to_json();
        j["world"] = o->world.empty() ? "<embedded mission world>" : o->world;
        j["seed"] = o->seed;
        j["latency_ms"] = per.latency_json();
        if (!o->out.empty()) {
          namespace fs = std::filesystem;
          std::string log;
          for (const auto& l : rep.log) log += l + "\n";
          write_file_atomic((fs::path(o->out) / "log.txt").string(), log);
          mission::write_flight_plot(world, rep, (fs::path(o->out) / "flight_path.png").string());
          write_file_atomic((fs::path(o->out) / "report.json").string(), j.dump(2) + "\n");
          logs << "report: " << (fs::path(o->out) / "report.json").string() << " (log.txt, flight_path.png, "
               << "overlays/ beside it)\n";
        }
        if (o->json) {
          std::cout << j.dump(2) << "\n";
        } else {
          std::cout << "\nobject           decision  grasped  err2d_cm  err3d_cm  note\n";
          for (const auto& ob : j["objects"]) {
            auto num = [](const nlohmann::json& v) {
              char b[32];
              if (v.is_null()) return std::string("-");
              std::snprintf(b, sizeof b, "%.2f", v.get<double>());
              return std::string(b);
            };
            std::printf("%-16s %-9s %-8s %-9s %-9s %s\n", ob["id"].get<std::string>().c_str(),
                        ob["decision"].get<std::string>().c_str(), ob["grasped"].get<bool>() ? "yes" : "no",
                        num(ob["grasp_err2d_cm"]).c_str(), num(ob["grasp_err3d_cm"]).c_str(),
                        ob.contains("reason") ? ob["reason"].get<std::string>().c_str() : "");
          }
          std::printf("summary: %d/%d graspable grasped, %d collisions, %d revisits, flight %.1f s\n",
                      rep.grasped, rep.graspable, rep.collisions, rep.revisits, rep.flight_time_s);
        }
        return kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
