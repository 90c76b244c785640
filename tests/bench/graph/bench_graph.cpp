// bench_graph: the shipped graphs end to end.
//
//   1. graphs/top_grasp.json on one simulated 640x480 frame (a lying cylinder seen from 0.7 m), embedded,
//      single-threaded: per-frame latency after 30 warm-up runs (target p50 <= 1 ms, issue 9), and the
//      profiler's per-node table of the timed runs.
//   1b. graphs/find_cylinders.json the same way on a 640x480 frame of red clutter with four red candidates
//      (two cylinders, a box, a ball; Kinect noise), one thread: `find_cylinders_frame_ms_p50` (target <= 2
//      ms), with the number of blobs and of accepted cylinders of that frame.
//      Both in 5 rounds that alternate between the two graphs (100 and 60 runs a round): `_p50` is the p50
//      of the quietest round, `_p50_rounds` every round's, `_p50_all_runs` and `_p99` over all runs.
//   2. graphs/detect.json streamed over 300 simulated frames from an in-memory source (60 distinct frames of
//      a scan, cycled; rendering is not part of the measurement), with 1 and then 2 threads: the ratio of
//      the wall times (best of 5 each) is `pipelined_speedup_2threads`. The load average is recorded with
//      it: on a machine whose cores are busy with other work the ratio says little. top_grasp.json is
//      streamed the same way (`top_grasp_pipelined_speedup_2threads`), a heavier graph per frame.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <thread>

#include <tbb/global_control.h>

#include "../../integration/clutter.hpp"
#include "../../integration/scenes.hpp"
#include "bench_figures.hpp"
#include "graspflow/core/list.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct ScanFrames {
  std::vector<gf::sim::Frame> frames;
  gf::Camera camera;
};

ScanFrames& scan_frames() {
  static ScanFrames s = [] {
    ScanFrames out;
    gf::sim::Simulator sim(gf::sim::builtin_world("two_cylinders"), 1);
    out.camera = sim.camera();
    for (int i = 0; i < 60; ++i) {
      const double t = i / 59.0;
      out.frames.push_back(
          sim.render(gf::testing::look_down({0.4 + 1.2 * t, 0.9, 1.5}, 0), int64_t(i) * 33'000'000));
    }
    return out;
  }();
  return s;
}

// Source of pre-rendered frames: outputs the detect graph's inputs.
class ScanSource final : public gf::SourceStage {
 public:
  enum Out { kRgb, kDepth, kCamera, kPose };
  static gf::Contract contract() {
    gf::Contract c{"bench_scan_source", "pre-rendered scan frames, cycled"};
    c.output("rgb", "rgb_image", "colour");
    c.output("depth", "depth_image", "depth");
    c.output("camera", "camera", "intrinsics");
    c.output("pose", "pose", "T_world_camera");
    c.param_int("frames", 300, 1, 1'000'000, "", "frames to produce");
    c.mark_source();
    return c;
  }
  explicit ScanSource(const gf::Params& p) : n_(p.get_int("frames")) {}
  bool produce(gf::Context& ctx) override {
    if (i_ >= n_) return false;
    const auto& s = scan_frames();
    const auto& f = s.frames[std::size_t(i_) % s.frames.size()];
    ctx.set_timestamp_ns(i_ * 33'000'000);
    ctx.output(kRgb, gf::RgbImage{f.rgb});
    ctx.output(kDepth, gf::DepthImage{f.depth});
    ctx.output(kCamera, s.camera);
    ctx.output(kPose, gf::Pose{f.T_world_camera});
    ++i_;
    return true;
  }
  int64_t frame_count() const override { return n_; }

 private:
  int64_t n_, i_ = 0;
};

// A shipped graph with its inputs wired to the in-memory source.
gf::Graph streaming(const std::string& graph) {
  std::vector<gf::Diagnostic> diags;
  gf::GraphSpec spec = gf::read_graph_file(std::string(GF_SOURCE_DIR "/graphs/") + graph, diags);
  gf::load_plugins(spec, gf::testing::test_loader(), diags);
  gf::NodeSpec src;
  src.id = "source";
  src.stage = "bench_scan_source";
  for (auto& n : spec.nodes)
    for (auto& [port, ref] : n.in)
      if (gf::split_ref(ref).second.empty()) ref = "source." + ref;
  spec.inputs.clear();
  spec.nodes.insert(spec.nodes.begin(), src);
  gf::validate(spec, gf::testing::test_registry(), diags);
  if (!diags.empty()) throw gf::ValidationError(diags);
  return gf::Graph::compile(spec, gf::testing::test_registry());
}

// CPU time over wall time of two threads that only spin for `seconds`: about 2 when the machine gives this
// process two free cores, about 1 when other work holds one of them (then no 2-thread speed-up is possible).
double available_parallelism(double seconds) {
  const auto w0 = Clock::now();
  const std::clock_t c0 = std::clock();
  auto spin = [&] {
    volatile double x = 0;
    while (std::chrono::duration<double>(Clock::now() - w0).count() < seconds) x = x + 1;
  };
  std::thread a(spin), b(spin);
  a.join();
  b.join();
  return double(std::clock() - c0) / CLOCKS_PER_SEC /
         std::chrono::duration<double>(Clock::now() - w0).count();
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p / 100 * double(v.size() - 1) + 0.5))];
}

}  // namespace

int main() {
  nlohmann::json figures;

  // 1 and 1b. top_grasp.json and find_cylinders.json, one frame each, single-threaded, in kRounds rounds
  // that alternate between the two graphs. Other work on this shared machine comes in spells of seconds
  // (the same binary measured 1.6 and 2.5 ms for find_cylinders minutes apart): the figure is the p50 of
  // the quietest round, the graph's own cost; every round's p50 and the p99 over all runs are kept beside
  // it.
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    // A graph on one rendered frame, warmed up by 30 runs of another instance; its timings and first output.
    struct Timed {
      std::string name;
      int runs_per_round;
      gf::sim::Frame f;
      std::map<std::string, gf::Packet> in;
      gf::Graph g;
      std::vector<double> all, round_p50;
      std::optional<gf::Frame> first;
    };
    auto timed = [](const std::string& name, const gf::sim::World& w, const Eigen::Isometry3d& T_world_camera,
                    int runs_per_round) {
      gf::sim::Simulator sim(w, 1);
      gf::sim::Frame f = sim.render(T_world_camera, 1'000'000'000);
      auto in = gf::testing::graph_inputs(f, sim.camera());
      const std::string file = "graphs/" + name + ".json";
      gf::Graph warm = gf::testing::load_graph(file);
      for (int i = 0; i < 30; ++i) warm.run(in, f.rgb_ts_ns);
      return Timed{name, runs_per_round, std::move(f), std::move(in), gf::testing::load_graph(file), {}, {},
                   {}};
    };
    gf::sim::World top_world;
    top_world.camera.depth_noise = gf::sim::DepthNoise::Kinect;
    top_world.objects.push_back(gf::testing::lying_cylinder(1.0, 1.0, 35));
    std::mt19937 rng(3);
    Timed top = timed("top_grasp", top_world, gf::testing::look_down({1.02, 0.98, 0.7}, 10), 100);
    Timed cyl = timed("find_cylinders", gf::testing::red_clutter(rng, 2, 1, 1),
                      gf::sim::look_at({0.3, -0.8, 1.1}, {0, 0, 0.05}), 60);
    constexpr int kRounds = 5;
    for (int r = 0; r < kRounds; ++r)
      for (Timed* t : {&top, &cyl}) {
        std::vector<double> ms;
        for (int i = 0; i < t->runs_per_round; ++i) {
          const auto t0 = Clock::now();
          gf::Frame out = t->g.run(t->in, t->f.rgb_ts_ns);
          ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          if (!t->first) t->first = std::move(out);
        }
        t->round_p50.push_back(percentile(ms, 50));
        t->all.insert(t->all.end(), ms.begin(), ms.end());
      }
    for (Timed* t : {&top, &cyl}) {
      const std::string n = t->name;
      figures[n + "_frame_ms_p50"] = *std::min_element(t->round_p50.begin(), t->round_p50.end());
      figures[n + "_frame_ms_p50_rounds"] = t->round_p50;
      figures[n + "_frame_ms_p50_all_runs"] = percentile(t->all, 50);
      figures[n + "_frame_ms_p99"] = percentile(t->all, 99);
    }
    figures["top_grasp_frame_target_p50_ms"] = 1.0;  // issue 9
    figures["top_grasp_mode"] = gf::to_string(top.first->output("grasp").get<gf::Grasp>().mode);
    figures["find_cylinders_frame_target_p50_ms"] = 2.0;
    figures["find_cylinders_candidates"] = cyl.first->output("blobs").get<gf::Blobs>().items.size();
    figures["find_cylinders_accepted"] = cyl.first->output("cylinders").get<gf::PacketList>().size();
    for (Timed* t : {&top, &cyl}) {
      figures[t->name + "_nodes"] = t->g.profiler().to_json();
      std::cerr << t->g.profiler().table();
    }
  }

  // 2. detect.json streamed, 1 vs 2 threads.
  {
    gf::testing::test_registry().add<ScanSource>();
    scan_frames();  // render before timing
    // Best of 5 per configuration, alternating, so a burst of load elsewhere on the machine hits both alike.
    // top_grasp.json streamed the same way shows what pipelining gives for a heavier graph.
    for (const char* graph : {"detect.json", "top_grasp.json"}) {
      double wall[3] = {1e9, 1e9, 1e9}, cpu[3] = {0, 0, 0};
      uint64_t delivered[3] = {0, 0, 0};
      for (int rep = 0; rep < 5; ++rep)
        for (int threads : {1, 2}) {
          gf::Graph g = streaming(graph);
          gf::StreamOptions so;
          so.threads = threads;
          uint64_t n = 0;
          const auto t0 = Clock::now();
          const std::clock_t c0 = std::clock();
          g.stream(so, [&](const gf::Frame&) { ++n; });
          const double w = std::chrono::duration<double>(Clock::now() - t0).count();
          if (w < wall[threads]) {
            wall[threads] = w;
            cpu[threads] = double(std::clock() - c0) / CLOCKS_PER_SEC;
          }
          delivered[threads] = n;
        }
      const std::string key = std::string(graph) == "detect.json" ? "detect_stream" : "top_grasp_stream";
      figures[key + "_frames"] = delivered[1];
      figures[key + "_1thread_fps"] = double(delivered[1]) / wall[1];
      figures[key + "_2threads_fps"] = double(delivered[2]) / wall[2];
      // Process CPU time over wall time of the 2-thread run: near 2 when both threads found a free core.
      figures[key + "_2threads_cpu_per_wall"] = cpu[2] / wall[2];
      if (key == "detect_stream")
        figures["pipelined_speedup_2threads"] = wall[1] / wall[2];
      else
        figures["top_grasp_pipelined_speedup_2threads"] = wall[1] / wall[2];
    }
  }

  // The machine's load while this ran: the 2-thread figure means little when the cores were busy elsewhere.
  std::ifstream loadavg("/proc/loadavg");
  double load1 = 0;
  if (loadavg >> load1) figures["graph_bench_loadavg_1min"] = load1;
  figures["graph_bench_hardware_threads"] = std::thread::hardware_concurrency();
  figures["graph_bench_available_parallelism"] = available_parallelism(0.5);
  gf::bench::write_figures("bench_graph", figures);
  return 0;
}
