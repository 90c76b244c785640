// graspflow sim WORLD --out DIR: render a world into a recorded stream in the TUM RGB-D layout.
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>

#include "graspflow/cli.hpp"
#ifdef GRASPFLOW_WITH_ROS
#include "graspflow/ros/bag.hpp"
#endif
#include "graspflow/stages/io/tum_writer.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace gf::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_sim_sigint(int) {
  g_stop = true;
}

template <typename O>
int write_bag([[maybe_unused]] const O& o, [[maybe_unused]] sim::Simulator& simulator,
              [[maybe_unused]] const sim::CameraPath& path, [[maybe_unused]] double rate) {
#ifdef GRASPFLOW_WITH_ROS
  ros1::BagWriter bag(o.bag, ros1::Topics{});
  auto us = [](int64_t ns) { return (ns >= 0 ? (ns + 500) / 1000 : (ns - 500) / 1000) * 1000; };
  Progress bar("sim");
  std::signal(SIGINT, on_sim_sigint);
  int64_t k = 0;
  for (; k < o.frames && !g_stop; ++k) {
    const int64_t t_ns = std::llround(double(k) * 1e9 / rate);
    const Eigen::Isometry3d T = path.at(double(t_ns) * 1e-9);
    sim::Frame f = o.exact ? simulator.render_exact(T, t_ns) : simulator.render(T, t_ns);
    bag.write_pose(us(f.rgb_ts_ns), T);
    bag.write_camera_info(us(f.rgb_ts_ns), simulator.camera());
    bag.write_rgb(us(f.rgb_ts_ns), f.rgb);
    bag.write_depth(us(f.depth_ts_ns), f.depth);
    bar.update(uint64_t(k + 1), o.frames);
  }
  std::signal(SIGINT, SIG_DFL);
  bag.close();
  bar.done();
  std::cerr << (g_stop ? "interrupted: " : "") << "wrote " << k << " frames to " << o.bag << "\n";
  return g_stop ? kInvalidInput : kOk;
#else
  return kUsage;
#endif
}

Registrar reg(
    "sim", "Render a simulated world into a TUM RGB-D stream with exact ground truth (objects.json)",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string world, out, path, bag;
        int64_t frames = 300;
        uint64_t seed = 0;
        double rate_hz = 0;
        bool exact = false;
      };
      auto o = std::make_shared<Opts>();
      app.add_option(
             "world", o->world,
             "World file (.json), or builtin:NAME (" +
                 [] {
                   std::string s;
                   for (const auto& n : sim::builtin_world_names()) s += (s.empty() ? "" : ", ") + n;
                   return s;
                 }() +
                 ")")
          ->required();
      auto* out_opt = app.add_option(
          "--out", o->out, "Folder to write (created; rgb/, depth/, *.txt, camera.json, objects.json)");
#ifdef GRASPFLOW_WITH_ROS
      auto* bag_opt = app.add_option("--bag", o->bag,
                                     "ROS 1 bag to write instead (the topics of `graspflow convert`; stamps "
                                     "rounded to the microsecond as in a TUM folder)");
      out_opt->excludes(bag_opt);
      app.callback([out_opt, bag_opt] {
        if (out_opt->count() + bag_opt->count() == 0) throw CLI::RequiredError("--out or --bag");
      });
#else
      out_opt->required();
#endif
      app.add_option("--frames", o->frames, "Frames to render")
          ->check(CLI::Range(int64_t(1), int64_t(100'000'000)));
      app.add_option("--seed", o->seed, "Noise seed: the same seed gives the same stream");
      app.add_option(
          "--path", o->path,
          "Camera path: JSON list of {\"t\": s, \"position\": [x,y,z], \"rpy_deg\": [r,p,y]} (body "
          "roll/pitch/yaw, camera looking down out of the body), interpolated. Default: hover above the "
          "scan area's centre at scan_altitude_m looking straight down");
      app.add_option("--rate-hz", o->rate_hz, "Frame rate (default: the world's camera.rate_hz)")
          ->check(CLI::Range(0.001, 1000.0));
      app.add_flag("--exact", o->exact,
                   "No noise at all (depth exact, no clock jitter), whatever the world says");
      app.footer(
          "Stamps start at 0 s and follow the path's clock; depth has its own clock (depth_delay_ms, "
          "jitter).\n"
          "Examples:\n"
          "  graspflow sim examples/worlds/mission.json --out out/sim_stream --frames 90 --seed 1\n"
          "  graspflow sim builtin:shelf --out out/shelf --path examples/worlds/flyover_path.json\n"
          "  graspflow run graphs/detect.json --stream out/sim_stream");
      return [o]() -> int {
        std::optional<sim::Simulator> simulator;
        std::optional<sim::CameraPath> path;
        try {
          sim::World w = o->world.rfind("builtin:", 0) == 0 ? sim::builtin_world(o->world.substr(8))
                                                            : sim::load_world(o->world);
          simulator.emplace(std::move(w), o->seed);
          path.emplace(o->path.empty() ? sim::CameraPath::hover(simulator->world())
                                       : sim::CameraPath::load(o->path));
        } catch (const sim::WorldError& e) {
          for (const auto& p : e.problems()) std::cerr << "error: " << p << "\n";
          return kInvalidInput;
        }
        const double rate = o->rate_hz > 0 ? o->rate_hz : simulator->world().camera.rate_hz;
        if (!o->bag.empty()) return write_bag(*o, *simulator, *path, rate);
        io::TumWriter writer(o->out, simulator->camera());
        writer.write_objects(sim::objects_json(simulator->world()));
        Progress bar("sim");
        std::signal(SIGINT, on_sim_sigint);
        int64_t k = 0;
        for (; k < o->frames && !g_stop; ++k) {
          const int64_t t_ns = std::llround(double(k) * 1e9 / rate);
          const Eigen::Isometry3d T = path->at(double(t_ns) * 1e-9);
          sim::Frame f = o->exact ? simulator->render_exact(T, t_ns) : simulator->render(T, t_ns);
          writer.write_rgb(f.rgb_ts_ns, f.rgb);
          writer.write_depth(f.depth_ts_ns, f.depth);
          writer.write_pose(f.rgb_ts_ns, T);
          bar.update(uint64_t(k + 1), o->frames);
        }
        std::signal(SIGINT, SIG_DFL);
        writer.close();  // index files, camera.json, objects.json: written whole (tmp + rename)
        bar.done();
        std::cerr << (g_stop ? "interrupted: " : "") << "wrote " << k << " frames to " << o->out << " ("
                  << simulator->world().objects.size() << " objects in objects.json)\n";
        return g_stop ? kInvalidInput : kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
