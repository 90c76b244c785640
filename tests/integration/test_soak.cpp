// Soak: a long simulated stream (sim_source, in memory, Kinect noise) through graphs/top_grasp.json, bound as
// `graspflow run --stream` binds it (source + sync in front). The 2-thread run must deliver every frame the
// 1-thread run delivers, with byte-identical outputs, lose none (frames in = delivered + counted drops), and
// keep its resident memory flat after warm-up: the largest RSS seen after warm-up is within 5 MB of the RSS
// at the end of warm-up (sampled every 50 frames from /proc/self/statm, in the delivery callback), with
// glibc's mmap threshold fixed at 128 KB (below) so that RSS follows the memory in use.
//
// GF_SOAK_FRAMES sets the stream length: the suite runs 600 frames, `make soak` 20000. Under ASan/TSan the
// RSS bound is not asserted (their shadow memory and quarantine grow by design; LSan checks leaks there);
// every other property is.
#include <gtest/gtest.h>
#include <malloc.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "graspflow/stream_binding.hpp"
#include "scenes.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GF_SANITIZED 1
#else
#define GF_SANITIZED 0
#endif

namespace {

long soak_frames() {
  const char* e = std::getenv("GF_SOAK_FRAMES");
  return e ? std::atol(e) : 600;
}

double rss_mb() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

std::string encode(const gf::Frame& f) {
  nlohmann::json outs = nlohmann::json::object();
  for (std::size_t i = 0; i < f.outputs.size(); ++i) {
    const gf::Packet& p = f.outputs[i];
    const auto* info = p.empty() ? nullptr : gf::TypeRegistry::instance().find(p.type());
    outs[(*f.names)[i]] = !info || !info->encode ? nlohmann::json(nullptr) : info->encode(p.raw());
  }
  return std::to_string(f.timestamp_ns) + " " + outs.dump();
}

gf::Graph top_grasp_on_sim(long frames) {
  std::vector<gf::Diagnostic> diags;
  gf::GraphSpec spec = gf::read_graph_file(GF_SOURCE_DIR "/graphs/top_grasp.json", diags);
  gf::load_plugins(spec, gf::testing::test_loader(), diags);
  gf::cli::bind_stream(spec, "", "sim_source", gf::testing::test_loader(), diags);  // "": built-in world
  for (const std::string& s :
       {"source.frames=" + std::to_string(frames), std::string("source.seed=7"),
        std::string("source.path_file=\"" GF_SOURCE_DIR "/tests/integration/soak_path.json\"")})
    gf::apply_override(spec, s, diags);
  gf::validate(spec, gf::testing::test_registry(), diags);
  if (!diags.empty()) throw gf::ValidationError(diags);
  return gf::Graph::compile(spec, gf::testing::test_registry());
}

struct SoakRun {
  gf::RunSummary sum;
  uint64_t dropped = 0, top_grasps = 0;
  std::vector<std::size_t> hashes;
  std::vector<double> rss;  // every 50 delivered frames
};

SoakRun soak_run(long frames, int threads, const std::vector<std::size_t>* expect, uint64_t* mismatches) {
  gf::Graph g = top_grasp_on_sim(frames);
  SoakRun r;
  if (!expect) r.hashes.reserve(std::size_t(frames));
  r.rss.reserve(std::size_t(frames / 50 + 2));
  gf::StreamOptions so;
  so.threads = threads;
  const std::size_t grasp = [&] {
    for (std::size_t i = 0; i < g.output_names().size(); ++i)
      if (g.output_names()[i] == "grasp") return i;
    return std::size_t(-1);
  }();
  uint64_t n = 0;
  r.sum = g.stream(so, [&](const gf::Frame& f) {
    const std::size_t h = std::hash<std::string>{}(encode(f));
    if (expect) {
      if (n >= expect->size() || (*expect)[n] != h) ++*mismatches;
    } else {
      r.hashes.push_back(h);
    }
    if (grasp < f.outputs.size() && !f.outputs[grasp].empty() &&
        f.outputs[grasp].get<gf::Grasp>().mode == gf::Grasp::Top)
      ++r.top_grasps;
    if (++n % 50 == 0) r.rss.push_back(rss_mb());
  });
  r.dropped = g.profiler().dropped_total();
  return r;
}

TEST(Soak, TwoThreadsEqualOneThreadWithFlatMemoryAndNoFrameLost) {
#if !GF_SANITIZED
  // glibc raises its mmap threshold to the size of each mmapped block freed, so frame buffers (0.3-1.2 MB)
  // move onto the heap, which keeps what they freed: each time one more frame is in flight than ever before
  // (the 2-thread run under a loaded machine), RSS steps up by a frame's buffers, 3-4 MB, and stays. A fixed
  // threshold keeps them mmapped and returned when freed, so RSS follows the memory in use. Measured under
  // two busy loops, 6 runs each: growth 0-7.2 MB with the moving threshold (a CI run failed at 7.4), 0-0.6 MB
  // with this.
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
  const long frames = soak_frames();
  ASSERT_GE(frames, 300) << "GF_SOAK_FRAMES: at least 300 (warm-up is 200 frames)";
  const SoakRun one = soak_run(frames, 1, nullptr, nullptr);
  uint64_t mismatches = 0;
  const SoakRun two = soak_run(frames, 2, &one.hashes, &mismatches);

  // The source emits frames rgb+depth events; sync pairs them. Nothing vanishes: every source frame is
  // delivered or counted as dropped with a reason, in both runs, and the runs agree frame for frame.
  EXPECT_EQ(one.sum.frames, uint64_t(frames));
  EXPECT_EQ(two.sum.frames, uint64_t(frames));
  EXPECT_EQ(one.sum.delivered + one.dropped, uint64_t(frames));
  EXPECT_EQ(two.sum.delivered, one.sum.delivered);
  EXPECT_EQ(two.dropped, one.dropped);
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GE(one.sum.delivered, uint64_t(frames) * 9 / 10);
  EXPECT_GE(one.top_grasps, one.sum.delivered / 2) << "the path keeps a lying cylinder in view";

  // Memory: warm-up is the first 200 delivered frames (pools, profiler reservoirs, allocator arenas).
  ASSERT_GE(two.rss.size(), 5u);
  const std::size_t warm = 200 / 50 - 1;
  double peak = 0;
  for (std::size_t i = warm; i < two.rss.size(); ++i) peak = std::max(peak, two.rss[i]);
  const double growth = peak - two.rss[warm];
  std::printf(
      "[soak] %ld frames, %llu delivered, %llu dropped, %llu top grasps; 2-thread RSS %.1f MB after "
      "warm-up, peak %.1f MB, end %.1f MB (growth %.2f MB)\n",
      frames, (unsigned long long)two.sum.delivered, (unsigned long long)two.dropped,
      (unsigned long long)two.top_grasps, two.rss[warm], peak, two.rss.back(), growth);
  gf::testing::write_results("soak", {{"frames", frames},
                                      {"delivered", two.sum.delivered},
                                      {"dropped", two.dropped},
                                      {"mismatches", mismatches},
                                      {"rss_after_warmup_mb", two.rss[warm]},
                                      {"rss_peak_mb", peak},
                                      {"rss_end_mb", two.rss.back()},
                                      {"rss_growth_mb", growth},
                                      {"rss_every_50_frames_mb", two.rss},
                                      {"sanitized", bool(GF_SANITIZED)}});
  if (!GF_SANITIZED) {
    EXPECT_LE(growth, 5.0) << "resident memory grows with the stream";
  }
}

}  // namespace
