// Execution: embedded runs, streaming over oneTBB (parallel equals serial, bounded in-flight frames,
// stateful nodes in order), fault policies, drop accounting and end-of-stream flushing.
#include <gtest/gtest.h>

#include "graspflow/core/graspflow.hpp"

namespace {

struct Exec : ::testing::Test {
  gf::Registry registry;
  gf::PluginLoader loader{registry};
  void SetUp() override { loader.add_search_path(GF_TEST_PLUGIN_DIR); }

  gf::Graph make(const std::string& json) {
    std::vector<gf::Diagnostic> diags;
    gf::GraphSpec spec = gf::parse_graph(json, "inline.json", diags);
    gf::load_plugins(spec, loader, diags);
    if (!diags.empty()) throw gf::ValidationError(diags);
    return gf::Graph::compile(spec, registry);
  }

  struct Out {
    int64_t ts;
    std::map<std::string, int64_t> values;  // -1 for an empty output
    bool operator==(const Out&) const = default;
  };
  std::vector<Out> stream(gf::Graph& g, int threads, gf::RunSummary* sum = nullptr, int max_in_flight = 0) {
    std::vector<Out> out;
    gf::StreamOptions o;
    o.threads = threads;
    o.max_in_flight = max_in_flight;
    auto s = g.stream(o, [&](const gf::Frame& f) {
      Out x{f.timestamp_ns, {}};
      for (std::size_t i = 0; i < f.outputs.size(); ++i)
        x.values[(*f.names)[i]] = f.outputs[i].empty() ? -1 : f.outputs[i].get<int64_t>();
      out.push_back(x);
    });
    if (sum) *sum = s;
    return out;
  }
};

const char* kBranches = R"({
  "name": "branches", "plugins": ["testing"], "on_error": "stop",
  "nodes": [
    {"id": "src", "stage": "counter_source", "params": {"count": 1000}},
    {"id": "left", "stage": "add", "params": {"k": 10, "delay_us": 20}, "in": {"a": "src.value"}},
    {"id": "right", "stage": "add", "params": {"k": 1000, "delay_us": 20}, "in": {"a": "src.value"}},
    {"id": "join", "stage": "add2", "in": {"a": "left.sum", "b": "right.sum"}},
    {"id": "total", "stage": "running_sum", "in": {"a": "join.sum"}},
    {"id": "after", "stage": "add", "params": {"k": -1}, "in": {"a": "total.total"}}
  ],
  "outputs": {"join": "join.sum", "total": "total.total", "after": "after.sum"}
})";

}  // namespace

TEST_F(Exec, EmbeddedRunReturnsOutputsAtTheInputTimestamp) {
  gf::Graph g = gf::Graph::load(GF_SOURCE_DIR "/tests/core/graphs/chain.json", loader);
  EXPECT_EQ(g.input_names(), std::vector<std::string>{"x"});
  gf::Frame f = g.run({{"x", gf::Packet::make<int64_t>(5, 0)}}, 777);
  ASSERT_TRUE(f.has("y"));
  EXPECT_DOUBLE_EQ(f.output("y").get<double>(), 7.0);
  EXPECT_EQ(f.output("y").timestamp_ns(), 777);
  EXPECT_THROW(f.output("nope"), std::out_of_range);
  EXPECT_THROW(g.run({{"wrong", gf::Packet::make<int64_t>(1, 0)}}, 1), std::invalid_argument);
  auto st = g.profiler().stats();
  ASSERT_EQ(st.size(), 2u);
  EXPECT_EQ(st[0].calls, 1u);
}

TEST_F(Exec, EmbeddedFaultUnderStopNamesNodeStageAndTimestamp) {
  auto g = make(R"({"plugins": ["testing"], "inputs": {"x": "int"},
    "nodes": [{"id": "checker", "stage": "fail_on", "params": {"every": 3}, "in": {"a": "x"}}],
    "outputs": {"y": "checker.a"}})");
  EXPECT_EQ(g.run({{"x", gf::Packet::make<int64_t>(4, 0)}}, 1).output("y").get<int64_t>(), 4);
  try {
    g.run({{"x", gf::Packet::make<int64_t>(6, 0)}}, 2'500'000'000);
    FAIL() << "no exception";
  } catch (const gf::StageError& e) {
    EXPECT_EQ(e.node(), "checker");
    EXPECT_EQ(e.stage(), "fail_on");
    EXPECT_EQ(e.timestamp_ns(), 2'500'000'000);
    EXPECT_STREQ(e.what(),
                 "node `checker` (stage fail_on) failed on frame t=2.500000 s: value 6 is divisible by 3");
  }
}

TEST_F(Exec, EmbeddedFaultUnderSkipFrameDropsAndCounts) {
  auto g = make(R"({"plugins": ["testing"], "inputs": {"x": "int"}, "on_error": "skip_frame",
    "nodes": [{"id": "checker", "stage": "fail_on", "params": {"every": 3}, "in": {"a": "x"}},
              {"id": "after", "stage": "add", "in": {"a": "checker.a"}}],
    "outputs": {"y": "after.sum"}})");
  gf::Frame f = g.run({{"x", gf::Packet::make<int64_t>(9, 0)}}, 5);
  EXPECT_FALSE(f.has("y"));
  EXPECT_EQ(f.dropped_by, "checker");
  EXPECT_NE(f.drop_reason.find("value 9 is divisible by 3"), std::string::npos);
  EXPECT_EQ(g.profiler().stats()[0].dropped.at("error"), 1u);
  EXPECT_EQ(g.profiler().stats()[1].calls, 0u);  // nothing downstream ran
}

TEST_F(Exec, ParallelStreamEqualsSerialOnAThousandFrames) {
  auto serial_g = make(kBranches);
  auto serial = stream(serial_g, 1);
  ASSERT_EQ(serial.size(), 1000u);
  // Spot-check the arithmetic: join = (i + 10) + (i + 1000); total = sum of joins.
  EXPECT_EQ(serial[3].values["join"], 3 + 10 + 3 + 1000);
  int64_t total = 0;
  for (int64_t i = 0; i < 1000; ++i) total += 2 * i + 1010;
  EXPECT_EQ(serial.back().values["total"], total);
  for (int threads : {2, 4}) {
    auto g = make(kBranches);
    gf::RunSummary sum;
    auto parallel = stream(g, threads, &sum);
    EXPECT_EQ(parallel, serial) << threads << " threads";
    EXPECT_EQ(sum.frames, 1000u);
    EXPECT_EQ(sum.delivered, 1000u);
  }
}

TEST_F(Exec, NeverMoreFramesInFlightThanTheBound) {
  // With a bound above one, the first frame waits (up to 10 s) for a second to enter, so that the
  // pipelining shows however busy the machine is; with a bound of one it must never have company.
  for (int bound : {1, 3}) {
    auto g = make(std::string(R"({"plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": 400}},
              {"id": "enter", "stage": "probe_enter", "in": {"a": "src.value"},
               "params": {"delay_us": 300, "company_wait_ms": )") +
                  (bound > 1 ? "10000" : "0") + R"(}},
              {"id": "leave", "stage": "probe_leave", "in": {"a": "enter.a"}}],
    "outputs": {"max": "leave.max_between"}})");
    gf::RunSummary sum;
    auto out = stream(g, 4, &sum, bound);
    ASSERT_EQ(out.size(), 400u);
    int64_t max_between = out.back().values["max"];
    EXPECT_LE(max_between, bound);
    EXPECT_LE(sum.max_in_flight_seen, uint64_t(bound));
    if (bound > 1) {
      EXPECT_GE(max_between, 2) << "frames were not pipelined";
    }
  }
}

TEST_F(Exec, StreamFaultPolicies) {
  const std::string body = R"("plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": 1000}},
              {"id": "checker", "stage": "fail_on", "params": {"every": 10}, "in": {"a": "src.value"}},
              {"id": "total", "stage": "running_sum", "in": {"a": "checker.a"}}],
    "outputs": {"total": "total.total"}})";
  for (int threads : {1, 3}) {
    auto stop = make(R"({"on_error": "stop", )" + body);
    EXPECT_THROW(stream(stop, threads), gf::StageError);
    auto skip = make(R"({"on_error": "skip_frame", )" + body);
    gf::RunSummary sum;
    auto out = stream(skip, threads, &sum);
    EXPECT_EQ(out.size(), 900u);
    EXPECT_EQ(skip.profiler().stats()[1].dropped.at("error"), 100u);
    EXPECT_EQ(skip.profiler().dropped_total(), 100u);
    int64_t total = 0;
    for (int64_t i = 0; i < 1000; ++i)
      if (i % 10) total += i;
    EXPECT_EQ(out.back().values["total"], total);
  }
}

TEST_F(Exec, DropsAreCountedWithTheirReason) {
  auto g = make(R"({"plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": 100}},
              {"id": "even", "stage": "drop_odd", "in": {"a": "src.value"}}],
    "outputs": {"even": "even.a"}})");
  gf::RunSummary sum;
  auto out = stream(g, 2, &sum);
  EXPECT_EQ(out.size(), 50u);
  EXPECT_EQ(sum.frames, 100u);
  EXPECT_EQ(g.profiler().stats()[1].dropped.at("unsynced"), 50u);
}

TEST_F(Exec, BufferingStagesAreFlushedAtTheEnd) {
  auto g = make(R"({"plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": 10}},
              {"id": "late", "stage": "delay_one", "in": {"a": "src.value"}},
              {"id": "plus", "stage": "add", "params": {"k": 100}, "in": {"a": "late.a"}}],
    "outputs": {"v": "plus.sum"}})");
  auto out = stream(g, 1);
  ASSERT_EQ(out.size(), 10u);  // 9 during the stream, the last one from finish()
  for (int64_t i = 0; i < 10; ++i) {
    EXPECT_EQ(out[std::size_t(i)].values["v"], 100 + i);
    EXPECT_EQ(out[std::size_t(i)].ts, 1'000'000'000 + i * 33'333'333) << "frames carry their outputs' stamp";
  }
  EXPECT_EQ(out.back().ts, 1'000'000'000 + 9 * 33'333'333);
}

TEST_F(Exec, OptionalInputsMayStayUnconnected) {
  auto g = make(R"({"plugins": ["testing"], "inputs": {"x": "int"},
    "nodes": [{"id": "s", "stage": "add2", "in": {"a": "x"}}], "outputs": {"s": "s.sum"}})");
  EXPECT_EQ(g.run({{"x", gf::Packet::make<int64_t>(3, 0)}}, 1).output("s").get<int64_t>(), 3);
}

TEST_F(Exec, CompileRefusesInvalidGraphsWithEveryError) {
  std::vector<gf::Diagnostic> diags;
  auto spec = gf::parse_graph(
      R"({"plugins": ["testing"], "nodes": [{"id": "a", "stage": "ad"}, {"id": "b", "stage": "add"}]})",
      "x.json", diags);
  gf::load_plugins(spec, loader, diags);
  try {
    gf::Graph::compile(spec, registry);
    FAIL();
  } catch (const gf::ValidationError& e) {
    EXPECT_EQ(e.diagnostics().size(), 2u) << e.what();
  }
}

TEST_F(Exec, StreamWithoutSourceIsRefused) {
  gf::Graph g = gf::Graph::load(GF_SOURCE_DIR "/tests/core/graphs/chain.json", loader);
  EXPECT_FALSE(g.has_source());
  EXPECT_THROW(g.stream({}, [](const gf::Frame&) {}), std::invalid_argument);
}

TEST_F(Exec, CancelStopsTheSource) {
  auto g = make(R"({"plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": 100000}},
              {"id": "a", "stage": "add", "in": {"a": "src.value"}}], "outputs": {"v": "a.sum"}})");
  std::atomic<bool> cancel{false};
  gf::StreamOptions o;
  o.threads = 2;
  o.cancel = &cancel;
  uint64_t n = 0;
  auto sum = g.stream(o, [&](const gf::Frame&) {
    if (++n == 50) cancel = true;
  });
  EXPECT_TRUE(sum.cancelled);
  EXPECT_LT(sum.frames, 1000u);
  EXPECT_EQ(sum.delivered, sum.frames);  // every frame produced was finished, none lost
}
