// Framework overhead: what the runtime costs per stage invocation, measured against the same work done by
// direct calls in the same process. A chain of 10 trivial `add` stages (the stage itself is one integer
// addition and one packet allocation), embedded and streamed.
//
// Figures (out/bench/bench.json):
//   framework_per_stage_us            embedded Graph::run, per stage, minus the direct-call baseline
//   framework_per_stage_stream_us     Graph::stream with 1 thread, per stage and frame, minus the baseline
//   framework_direct_per_stage_us     the baseline: the same Stage objects called directly
#include <benchmark/benchmark.h>

#include <chrono>
#include <sstream>

#include "bench_figures.hpp"
#include "graspflow/core/graspflow.hpp"

namespace {

gf::Registry g_registry;
gf::PluginLoader g_loader{g_registry};

std::string chain_json(bool with_source, int frames) {
  std::ostringstream j;
  j << R"({"name": "chain10", "plugins": ["testing"], )";
  if (!with_source) j << R"("inputs": {"x": "int"}, )";
  j << R"("nodes": [)";
  std::string prev = "x";
  if (with_source) {
    j << R"({"id": "src", "stage": "counter_source", "params": {"count": )" << frames << "}},";
    prev = "src.value";
  }
  for (int i = 0; i < 10; ++i) {
    j << R"({"id": "n)" << i << R"(", "stage": "add", "in": {"a": ")" << prev << R"("}})"
      << (i < 9 ? "," : "");
    prev = std::string("n").append(std::to_string(i)).append(".sum");
  }
  j << R"(], "outputs": {"y": ")" << prev << R"("}})";
  return j.str();
}

gf::Graph compile(const std::string& json) {
  std::vector<gf::Diagnostic> d;
  auto spec = gf::parse_graph(json, "chain10", d);
  gf::load_plugins(spec, g_loader, d);
  if (!d.empty()) throw gf::ValidationError(d);
  return gf::Graph::compile(spec, g_registry);
}

// Baseline: the same ten stage objects, called directly with hand-made contexts (no graph, no profiler).
void BM_Direct10(benchmark::State& state) {
  const auto* e = g_registry.find("add");
  gf::Params p(e->contract, gf::Json::object());
  std::vector<std::unique_ptr<gf::Stage>> stages;
  for (int i = 0; i < 10; ++i) stages.push_back(e->factory(p));
  int64_t ts = 0;
  for (auto _ : state) {
    gf::Packet cur = gf::Packet::make<int64_t>(0, ts);
    for (auto& s : stages) {
      const gf::Packet* in[1] = {&cur};
      gf::Packet out;
      gf::Context ctx(in, &out, 1, 1, ts);
      s->process(ctx);
      cur = std::move(out);
    }
    benchmark::DoNotOptimize(cur.get<int64_t>());
    ++ts;
  }
}

void BM_Embedded10(benchmark::State& state) {
  gf::Graph g = compile(chain_json(false, 0));
  std::vector<gf::Packet> in{gf::Packet::make<int64_t>(0, 0)};
  int64_t ts = 0;
  for (auto _ : state) {
    gf::Frame f = g.run(in, ts++);
    benchmark::DoNotOptimize(f.outputs[0].get<int64_t>());
  }
}

void BM_Stream10(benchmark::State& state) {
  const int frames = 20000;
  gf::Graph g = compile(chain_json(true, frames));
  for (auto _ : state) {
    state.PauseTiming();
    g = compile(chain_json(true, frames));
    state.ResumeTiming();
    int64_t last = 0;
    g.stream({}, [&](const gf::Frame& f) { last = f.outputs[0].get<int64_t>(); });
    benchmark::DoNotOptimize(last);
  }
  state.SetItemsProcessed(state.iterations() * frames);
}

// Collects mean real time per iteration of each benchmark.
class Collect : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ns;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Iteration)
        ns[r.benchmark_name()] = r.GetAdjustedRealTime();  // in ns (default unit)
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  g_loader.add_search_path(GF_TEST_PLUGIN_DIR);
  g_loader.load("testing");
  benchmark::RegisterBenchmark("direct10", BM_Direct10)->MinTime(0.5);
  benchmark::RegisterBenchmark("embedded10", BM_Embedded10)->MinTime(0.5);
  benchmark::RegisterBenchmark("stream10_20000frames", BM_Stream10)
      ->Iterations(5)
      ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  Collect rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  auto per_call_ns = [&](const std::string& prefix) {
    for (const auto& [k, v] : rep.ns)
      if (k.rfind(prefix, 0) == 0) return v;
    return 0.0;
  };
  double direct = per_call_ns("direct10") / 10.0 / 1e3;
  double embedded = per_call_ns("embedded10") / 10.0 / 1e3;
  double stream = per_call_ns("stream10") * 1e6 / 20000.0 / 10.0 / 1e3;  // reported in ms per iteration
  gf::bench::write_figures("bench_core", {{"framework_direct_per_stage_us", direct},
                                          {"framework_per_stage_us", embedded - direct},
                                          {"framework_per_stage_stream_us", stream - direct},
                                          {"framework_embedded_vs_direct_ratio", embedded / direct}});
  return 0;
}
