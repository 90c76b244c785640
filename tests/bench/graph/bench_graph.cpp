// bench_graph: the shipped graphs end to end.
//
//   1. graphs/top_grasp.json on one simulated 640x480 frame (a lying cylinder seen from 0.7 m), embedded,
//      single-threaded: per-frame latency p50 / p99 over 500 runs after 30 warm-up runs (target p50 <= 3 ms),
//      and the profiler's per-node table of the timed runs.
//   2. graphs/detect.json streamed over 300 simulated frames from an in-memory source (60 distinct frames of
//      a scan, cycled; rendering is not part of the measurement), with 1 and then 2 threads: the ratio of
//      the wall times (best of 5 each) is `pipelined_speedup_2threads`. The load average is recorded with
//      it: on a machine whose cores are busy with other work the ratio says little.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <thread>

#include <tbb/global_control.h>

#include "../../integration/scenes.hpp"
#include "bench_figures.hpp"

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

// detect.json with its inputs wired to the in-memory source.
gf::Graph streaming_detect() {
  std::vector<gf::Diagnostic> diags;
  gf::GraphSpec spec = gf::read_graph_file(GF_SOURCE_DIR "/graphs/detect.json", diags);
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

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p / 100 * double(v.size() - 1) + 0.5))];
}

}  // namespace

int main() {
  nlohmann::json figures;

  // 1. top_grasp.json, one frame, single-threaded.
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    gf::sim::World w;
    w.camera.depth_noise = gf::sim::DepthNoise::Kinect;
    w.objects.push_back(gf::testing::lying_cylinder(1.0, 1.0, 35));
    gf::sim::Simulator sim(w, 1);
    const auto f = sim.render(gf::testing::look_down({1.02, 0.98, 0.7}, 10), 1'000'000'000);
    const auto in = gf::testing::graph_inputs(f, sim.camera());
    {
      gf::Graph warm = gf::testing::load_graph("graphs/top_grasp.json");
      for (int i = 0; i < 30; ++i) warm.run(in, f.rgb_ts_ns);
    }
    gf::Graph g = gf::testing::load_graph("graphs/top_grasp.json");
    std::vector<double> ms;
    gf::Grasp last;
    for (int i = 0; i < 500; ++i) {
      const auto t0 = Clock::now();
      const gf::Frame out = g.run(in, f.rgb_ts_ns);
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      if (i == 0) last = out.output("grasp").get<gf::Grasp>();
    }
    figures["top_grasp_frame_ms_p50"] = percentile(ms, 50);
    figures["top_grasp_frame_ms_p99"] = percentile(ms, 99);
    figures["top_grasp_frame_target_p50_ms"] = 3.0;
    figures["top_grasp_mode"] = gf::to_string(last.mode);
    figures["top_grasp_nodes"] = g.profiler().to_json();
    std::cerr << g.profiler().table();
  }

  // 2. detect.json streamed, 1 vs 2 threads.
  {
    gf::testing::test_registry().add<ScanSource>();
    scan_frames();  // render before timing
    // Best of 5 per configuration, alternating, so a burst of load elsewhere on the machine hits both alike.
    double wall[3] = {1e9, 1e9, 1e9};
    uint64_t delivered[3] = {0, 0, 0};
    for (int rep = 0; rep < 5; ++rep)
      for (int threads : {1, 2}) {
        gf::Graph g = streaming_detect();
        gf::StreamOptions so;
        so.threads = threads;
        uint64_t n = 0;
        const auto t0 = Clock::now();
        g.stream(so, [&](const gf::Frame&) { ++n; });
        wall[threads] = std::min(wall[threads], std::chrono::duration<double>(Clock::now() - t0).count());
        delivered[threads] = n;
      }
    figures["detect_stream_frames"] = delivered[1];
    figures["detect_stream_1thread_fps"] = double(delivered[1]) / wall[1];
    figures["detect_stream_2threads_fps"] = double(delivered[2]) / wall[2];
    figures["pipelined_speedup_2threads"] = wall[1] / wall[2];
  }
  // The machine's load while this ran: the 2-thread figure means little when the cores were busy elsewhere.
  std::ifstream loadavg("/proc/loadavg");
  double load1 = 0;
  if (loadavg >> load1) figures["graph_bench_loadavg_1min"] = load1;
  figures["graph_bench_hardware_threads"] = std::thread::hardware_concurrency();
  gf::bench::write_figures("bench_graph", figures);
  return 0;
}
