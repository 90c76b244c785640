// graspflow run GRAPH --stream PATH: run a graph over a recorded or simulated stream, outputs as JSON Lines.
#include <unistd.h>

#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "graspflow/cli.hpp"
#include "graspflow/graph_run.hpp"
#include "graspflow/output_paths.hpp"

namespace gf::cli {
namespace {

// SIGINT and SIGTERM stop the source; the frames in flight finish and are delivered; the exit code is
// 128 + the signal (130, 143). A source stalled inside produce() cannot see the flag: when no frame has
// come for kGrace after the signal, the outputs delivered so far are written as on a normal end and the
// process exits without waiting for the source.
std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_interrupted = true;
}
constexpr auto kGrace = std::chrono::seconds(3);
constexpr auto kStallReport = std::chrono::seconds(2);  // "no frame for N s" on stderr, then every 10 s

Registrar reg(
    "run",
    "Run a graph over a stream (TUM RGB-D folder, PCD file or folder, world file) and print its outputs",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string graph, stream, source, out, trace;
        std::vector<std::string> sets;
        int threads = 1;
        bool profile = false, quiet = false, write_anywhere = false;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("graph", o->graph, "Graph file")->required();
      app.add_option(
          "--stream", o->stream,
          "What to read: a TUM RGB-D folder (rgb.txt, depth.txt), an organized .pcd file or a folder "
          "of them, or a world .json (simulated). Omit when the graph has a source node of its own");
      app.add_option("--source", o->source,
                     "Source stage to read --stream with (default: chosen from what PATH holds)");
      app.add_option("--out", o->out,
                     "Folder for outputs.jsonl, summary.json and sink files (default: JSON Lines on stdout). "
                     "Every path a graph writes (a sink's out_dir) is relative to this folder, or to `" +
                         std::string(kDefaultOutDir) +
                         "` in the working directory without --out, and must stay inside it");
      app.add_flag("--allow-write-anywhere", o->write_anywhere,
                   "Let the graph's output paths be absolute or leave the output folder (through `..` or a "
                   "symbolic link)");
      add_repeatable(app, "--set", o->sets,
                     "Override a param: node.param=VALUE (VALUE is JSON; the source node is `source`)");
      app.add_option("--threads", o->threads, "Worker threads for the streaming pipeline")
          ->check(CLI::Range(1, 256));
      app.add_flag("--profile", o->profile, "Print the per-node latency table after the run");
      app.add_option("--trace", o->trace,
                     "Write a Chrome trace-event JSON file (open it in ui.perfetto.dev)");
      app.add_flag("-q,--quiet", o->quiet, "No run summary on stderr");
      o->plugins.add_to(app);
      app.footer(
          "Examples:\n"
          "  graspflow run graphs/detect.json --stream out/sim_stream --profile\n"
          "  graspflow run graphs/top_grasp.json --stream rec/ --set red.hue=[170,10] --threads 2 --out "
          "out/run1");
      return [o] {
        Runtime rt(o->plugins);
        const GraphRunOptions ro{o->graph, o->stream, o->source, o->out, o->sets, o->write_anywhere};
        const GraphSpec spec = prepare_graph(ro, rt);
        if (!o->out.empty()) std::filesystem::create_directories(o->out);
        Graph g = Graph::compile(spec, rt.registry);
        if (!g.has_source()) {
          std::cerr << "error: graph `" << o->graph
                    << "` has no source node; give it a stream with --stream PATH\n";
          return kUsage;
        }
        g.profiler().enable_trace(!o->trace.empty());

        std::ostringstream buffered;  // with --out: written atomically at the end
        std::ostream& out = o->out.empty() ? std::cout : static_cast<std::ostream&>(buffered);
        Progress bar("run");
        StreamOptions so;
        so.threads = o->threads;
        so.cancel = &g_interrupted;
        so.progress = [&bar](uint64_t d, int64_t t) { bar.update(d, t); };
        std::signal(SIGINT, on_signal);
        std::signal(SIGTERM, on_signal);

        // The stream runs on its own thread; this one watches it: a source that stalls is reported, and an
        // interrupt that the stalled source cannot see still ends the run.
        std::mutex mu;  // guards out, delivered, last_frame, finished, error
        std::condition_variable cv;
        uint64_t delivered = 0;
        auto last_frame = std::chrono::steady_clock::now();
        bool finished = false;
        std::exception_ptr error;
        RunSummary sum;
        std::thread runner([&] {
          try {
            sum = g.stream(so, [&](const Frame& f) {
              const Json line = frame_json(f);
              std::lock_guard<std::mutex> lock(mu);
              out << line.dump() << "\n";
              if (o->out.empty()) out.flush();
              ++delivered;
              last_frame = std::chrono::steady_clock::now();
            });
          } catch (...) {
            std::lock_guard<std::mutex> lock(mu);
            error = std::current_exception();
          }
          std::lock_guard<std::mutex> lock(mu);
          finished = true;
          cv.notify_all();
        });
        {
          std::unique_lock<std::mutex> lock(mu);
          auto next_report = kStallReport;
          std::optional<std::chrono::steady_clock::time_point> interrupted_at;
          while (!cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return finished; })) {
            const auto now = std::chrono::steady_clock::now();
            if (!o->quiet && now - last_frame >= next_report) {
              std::cerr << "run: " << delivered << " frames delivered so far; no new frame for "
                        << std::chrono::duration_cast<std::chrono::seconds>(now - last_frame).count()
                        << " s (the source is waiting)\n";
              next_report += std::chrono::seconds(10);
            } else if (now - last_frame < kStallReport) {
              next_report = kStallReport;
            }
            if (g_interrupted && !interrupted_at) interrupted_at = now;
            if (interrupted_at && now - *interrupted_at >= kGrace && now - last_frame >= kGrace) {
              // The source is stuck in produce(): write what was delivered and leave without it.
              std::cerr << "run: interrupted while the source was stalled; " << delivered
                        << " frames delivered\n";
              if (!o->out.empty()) {
                Json summary{{"graph", o->graph},   {"stream", o->stream},    {"delivered", delivered},
                             {"interrupted", true}, {"source_stalled", true}, {"threads", o->threads}};
                try {
                  write_file_atomic(o->out + "/outputs.jsonl", buffered.str());
                  write_file_atomic(o->out + "/summary.json", summary.dump(2) + "\n");
                } catch (const std::exception& e) {
                  std::cerr << "error: " << e.what() << "\n";
                  std::_Exit(kInvalidInput);
                }
              }
              std::cout.flush();
              std::_Exit(128 + g_signal.load());
            }
          }
        }
        runner.join();
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        bar.done();
        if (error) std::rethrow_exception(error);

        const Json summary = run_summary_json(ro, sum, g, o->threads);
        if (!o->out.empty()) {
          write_file_atomic(o->out + "/outputs.jsonl", buffered.str());
          write_file_atomic(o->out + "/summary.json", summary.dump(2) + "\n");
        }
        if (!o->trace.empty()) g.profiler().write_trace(o->trace);
        if (!o->quiet) {
          std::cerr << "run: " << sum.frames << " frames in, " << sum.delivered << " with outputs, "
                    << g.profiler().dropped_total() << " dropped";
          std::cerr << dropped_reasons(g);
          std::cerr << "; " << sum.wall_s << " s";
          if (sum.wall_s > 0) std::cerr << ", " << double(sum.frames) / sum.wall_s << " frames/s";
          if (sum.cancelled) std::cerr << "; interrupted";
          std::cerr << "\n";
          if (!o->out.empty()) std::cerr << "run: wrote " << o->out << "/outputs.jsonl and summary.json\n";
          if (!o->trace.empty())
            std::cerr << "run: trace in " << o->trace << " (open it in ui.perfetto.dev)\n";
        }
        if (o->profile) std::cerr << g.profiler().table();
        return sum.cancelled ? 128 + (g_signal.load() ? g_signal.load() : SIGINT) : kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
