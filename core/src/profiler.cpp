#include "graspflow/core/profiler.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gf {

namespace {
uint32_t thread_number() {
  static std::atomic<uint32_t> next{1};
  thread_local uint32_t id = next++;
  return id;
}
}  // namespace

double percentile(std::vector<float> v, double p) {
  if (v.empty()) return 0;
  std::size_t k = static_cast<std::size_t>(std::ceil(p / 100.0 * double(v.size())));
  k = std::clamp<std::size_t>(k, 1, v.size()) - 1;
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

void Profiler::reset(const std::vector<std::pair<std::string, std::string>>& nodes) {
  slots_.clear();
  for (const auto& [id, stage] : nodes) {
    auto s = std::make_unique<Slot>();
    s->node = id;
    s->stage = stage;
    slots_.push_back(std::move(s));
  }
  std::lock_guard<std::mutex> lock(trace_mu_);
  events_.clear();
  origin_ = Clock::now();
}

void Profiler::record(std::size_t node, Clock::time_point start, Clock::time_point end, int64_t frame_ts) {
  Slot& s = *slots_[node];
  const double us = std::chrono::duration<double, std::micro>(end - start).count();
  {
    std::lock_guard<std::mutex> lock(s.mu);
    ++s.calls;
    s.total_us += us;
    s.max_us = std::max(s.max_us, us);
    if (s.samples_us.size() < kMaxSamples) {
      s.samples_us.push_back(float(us));
    } else {  // reservoir sampling keeps the percentiles unbiased on long runs
      s.rng ^= s.rng << 13, s.rng ^= s.rng >> 7, s.rng ^= s.rng << 17;
      uint64_t j = s.rng % s.calls;
      if (j < kMaxSamples) s.samples_us[j] = float(us);
    }
  }
  if (trace_) {
    TraceEvent e{uint32_t(node), thread_number(),
                 std::chrono::duration_cast<std::chrono::nanoseconds>(start - origin_).count(),
                 std::chrono::duration_cast<std::chrono::nanoseconds>(end - start).count(), frame_ts};
    std::lock_guard<std::mutex> lock(trace_mu_);
    events_.push_back(e);
  }
}

void Profiler::count_drop(std::size_t node, const std::string& reason, uint64_t frames) {
  Slot& s = *slots_[node];
  std::lock_guard<std::mutex> lock(s.mu);
  s.dropped[reason] += frames;
}

void Profiler::count_elements(std::size_t node, uint64_t elements) {
  Slot& s = *slots_[node];
  std::lock_guard<std::mutex> lock(s.mu);
  s.elements += elements;
}

std::vector<NodeStats> Profiler::stats() const {
  std::vector<NodeStats> out;
  double total = 0;
  for (const auto& s : slots_) {
    std::lock_guard<std::mutex> lock(s->mu);
    NodeStats n;
    n.node = s->node;
    n.stage = s->stage;
    n.calls = s->calls;
    n.total_us = s->total_us;
    n.max_us = s->max_us;
    n.mean_us = s->calls ? s->total_us / double(s->calls) : 0;
    n.p50_us = percentile(s->samples_us, 50);
    n.p90_us = percentile(s->samples_us, 90);
    n.p99_us = percentile(s->samples_us, 99);
    n.samples = s->samples_us.size();
    n.dropped = s->dropped;
    n.elements = s->elements;
    n.per_element_us = s->elements ? s->total_us / double(s->elements) : 0;
    total += n.total_us;
    out.push_back(std::move(n));
  }
  for (auto& n : out) n.share = total > 0 ? n.total_us / total : 0;
  return out;
}

uint64_t Profiler::dropped_total() const {
  uint64_t t = 0;
  for (const auto& s : slots_) {
    std::lock_guard<std::mutex> lock(s->mu);
    for (const auto& [r, c] : s->dropped) t += c;
  }
  return t;
}

std::string Profiler::table() const {
  auto st = stats();
  std::size_t w = 4;
  for (const auto& n : st) w = std::max(w, n.node.size() + n.stage.size() + 3);
  std::ostringstream o;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-*s %8s %10s %10s %10s %10s %10s %6s  %s\n", int(w), "node (stage)",
                "calls", "mean_us", "p50_us", "p90_us", "p99_us", "max_us", "share", "dropped");
  o << buf;
  for (const auto& n : st) {
    std::string drops;
    for (const auto& [r, c] : n.dropped) drops += (drops.empty() ? "" : ", ") + r + " " + std::to_string(c);
    if (n.elements) {  // a map node: its cost per element
      char e[96];
      std::snprintf(e, sizeof e, "%s%llu elements, %.1f us/element", drops.empty() ? "" : "; ",
                    (unsigned long long)n.elements, n.per_element_us);
      drops += e;
    }
    std::string label = n.node + " (" + n.stage + ")";
    std::snprintf(buf, sizeof buf, "%-*s %8llu %10.1f %10.1f %10.1f %10.1f %10.1f %5.1f%%  %s\n", int(w),
                  label.c_str(), (unsigned long long)n.calls, n.mean_us, n.p50_us, n.p90_us, n.p99_us,
                  n.max_us, 100.0 * n.share, drops.empty() ? "-" : drops.c_str());
    o << buf;
  }
  return o.str();
}

Json Profiler::to_json() const {
  Json a = Json::array();
  for (const auto& n : stats()) {
    a.push_back({{"node", n.node},
                 {"stage", n.stage},
                 {"calls", n.calls},
                 {"mean_us", n.mean_us},
                 {"p50_us", n.p50_us},
                 {"p90_us", n.p90_us},
                 {"p99_us", n.p99_us},
                 {"max_us", n.max_us},
                 {"share", n.share},
                 {"dropped", n.dropped},
                 {"elements", n.elements},
                 {"per_element_us", n.per_element_us}});
  }
  return a;
}

void Profiler::write_trace(const std::string& path) const {
  Json events = Json::array();
  events.push_back({{"name", "process_name"}, {"ph", "M"}, {"pid", 1}, {"args", {{"name", "graspflow"}}}});
  {
    std::lock_guard<std::mutex> lock(trace_mu_);
    for (const auto& e : events_) {
      const auto& s = *slots_[e.node];
      events.push_back({{"name", s.node},
                        {"cat", s.stage},
                        {"ph", "X"},
                        {"pid", 1},
                        {"tid", e.tid},
                        {"ts", double(e.start_ns) / 1000.0},
                        {"dur", double(e.dur_ns) / 1000.0},
                        {"args", {{"frame_ts_ns", e.frame_ts}, {"stage", s.stage}}}});
    }
  }
  Json doc{{"traceEvents", events}, {"displayTimeUnit", "ms"}};
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write trace file `" + tmp + "`");
    f << doc.dump();
    if (!f.good()) throw std::runtime_error("cannot write trace file `" + tmp + "`");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace gf
