// Profiling: every node invocation is timed, always (two clock reads and a few stores).
//
// Per node: calls, mean, p50, p90, p99, max and share of the total stage time, plus dropped frames by
// reason. With tracing enabled, every invocation also becomes a Chrome trace event ("X" phase) that
// Perfetto and chrome://tracing open. Recording is thread-safe (one mutex per node, uncontended for
// stateful nodes).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace gf {

using Json = nlohmann::json;

struct NodeStats {
  std::string node, stage;
  uint64_t calls = 0;
  double mean_us = 0, p50_us = 0, p90_us = 0, p99_us = 0, max_us = 0, total_us = 0, share = 0;
  std::map<std::string, uint64_t> dropped;  // reason -> frames
  uint64_t elements = 0;                    // map nodes: elements processed over all calls
  double per_element_us = 0;                // map nodes: total_us / elements
  std::size_t samples = 0;                  // latencies the percentiles come from (<= kMaxSamples)
};

class Profiler {
 public:
  using Clock = std::chrono::steady_clock;
  // Latency samples kept per node: every one up to this many, then a uniform reservoir of this size. It
  // bounds a node's memory (32 KB), so a long stream's resident memory stays flat, and keeps p99's rank
  // within about 0.1 percentage points (binomial standard error at 8192 samples).
  static constexpr std::size_t kMaxSamples = 8192;

  void reset(const std::vector<std::pair<std::string, std::string>>& nodes);  // (id, stage) per node
  void enable_trace(bool on) { trace_ = on; }
  bool tracing() const { return trace_; }

  void record(std::size_t node, Clock::time_point start, Clock::time_point end, int64_t frame_ts);
  void count_drop(std::size_t node, const std::string& reason, uint64_t frames = 1);
  void count_elements(std::size_t node, uint64_t elements);  // map nodes, once per call

  std::vector<NodeStats> stats() const;
  uint64_t dropped_total() const;
  std::string table() const;  // the `--profile` table
  Json to_json() const;
  // Chrome trace-event JSON (written to a temporary file, then renamed). Throws on I/O failure.
  void write_trace(const std::string& path) const;

 private:
  struct Slot {
    std::string node, stage;
    mutable std::mutex mu;
    std::vector<float> samples_us;  // every sample up to a cap, then a uniform reservoir
    uint64_t calls = 0;
    double total_us = 0, max_us = 0;
    uint64_t rng = 0x9e3779b97f4a7c15ull;
    std::map<std::string, uint64_t> dropped;
    uint64_t elements = 0;
  };
  struct TraceEvent {
    uint32_t node;
    uint32_t tid;
    int64_t start_ns, dur_ns, frame_ts;
  };
  std::vector<std::unique_ptr<Slot>> slots_;
  bool trace_ = false;
  mutable std::mutex trace_mu_;
  std::vector<TraceEvent> events_;
  Clock::time_point origin_ = Clock::now();
};

// Percentile of a sample set (nearest rank on a sorted copy); 0 for an empty set.
double percentile(std::vector<float> v, double p);

}  // namespace gf
