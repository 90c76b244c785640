// The `graspflow` command: exit codes (0 ok, 1 invalid input, 2 usage), validate, run, inspect, dot.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "shell.hpp"

namespace fs = std::filesystem;

namespace {
struct Result {
  int code;
  std::string out;
};
Result sh(const std::string& args, bool merge_stderr = true) {
  std::string cmd = std::string(GF_CLI) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null");
  const auto r = gf::test::run_shell(cmd);
  return {r.code, r.out};
}
const std::string kPlug = std::string("--plugin-path ") + GF_TEST_PLUGIN_DIR;
const std::string kGraphs = GF_SOURCE_DIR "/tests/core/graphs/";
bool has(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}
std::size_t count_lines(const std::string& s) {
  return std::size_t(std::count(s.begin(), s.end(), '\n'));
}
}  // namespace

TEST(Cli, ExitCodes) {
  EXPECT_EQ(sh("--help").code, 0);
  EXPECT_EQ(sh("").code, 2);
  EXPECT_EQ(sh("nosuchcommand").code, 2);
  EXPECT_EQ(sh("run").code, 2);  // GRAPH missing
  EXPECT_EQ(sh("run " + kGraphs + "count.json --threads 0").code, 2);
  for (const char* c : {"inspect", "validate", "run", "dot"})
    EXPECT_EQ(sh(std::string(c) + " --help").code, 0) << c;
}

TEST(Cli, ValidateOkAndErrors) {
  auto ok = sh("validate " + kPlug + " " + kGraphs + "chain.json " + kGraphs + "count.json");
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_TRUE(has(ok.out, "chain.json: ok")) << ok.out;
  auto bad = sh("validate " + kPlug + " " + kGraphs + "chain.json " +
                GF_SOURCE_DIR "/tests/core/graphs_bad/07_unknown_stage.json");
  EXPECT_EQ(bad.code, 1);
  EXPECT_TRUE(has(bad.out, "/nodes/0/stage: [node a] unknown stage `ad`; did you mean `add`?")) << bad.out;
  auto j =
      sh("validate --json " + kPlug + " " + GF_SOURCE_DIR "/tests/core/graphs_bad/16_cycle_two_nodes.json",
         false);
  EXPECT_EQ(j.code, 1);
  auto doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc.begin().value()[0]["node"], "a");
  auto set = sh("validate " + kPlug + " " + kGraphs + "chain.json --set a.k=abc");
  EXPECT_EQ(set.code, 1);
  EXPECT_TRUE(has(set.out, "--set a.k=abc: [node a] param `k`: expected an integer, got \"abc\"")) << set.out;
}

TEST(Cli, RunPrintsJsonLinesSameForAnyThreadCount) {
  auto one = sh("run -q " + kPlug + " " + kGraphs + "count.json", false);
  ASSERT_EQ(one.code, 0) << one.out;
  EXPECT_EQ(count_lines(one.out), 200u);
  auto first = nlohmann::json::parse(one.out.substr(0, one.out.find('\n')));
  EXPECT_EQ(first["frame"], 0);
  EXPECT_EQ(first["outputs"]["plus"], 5);
  EXPECT_DOUBLE_EQ(first["t"].get<double>(), 1.0);
  auto two = sh("run -q --threads 2 " + kPlug + " " + kGraphs + "count.json", false);
  EXPECT_EQ(two.out, one.out);
  auto set = sh("run -q " + kPlug + " " + kGraphs + "count.json --set plus.k=0 --set src.count=3", false);
  EXPECT_EQ(count_lines(set.out), 3u);
  EXPECT_TRUE(has(set.out, "\"plus\":0")) << set.out;
}

TEST(Cli, RunProfileTraceAndOutFolder) {
  fs::path dir = fs::temp_directory_path() / "gf_cli_run";
  fs::remove_all(dir);
  auto r = sh("run " + kPlug + " " + kGraphs + "count.json --profile --out " + dir.string() + " --trace " +
              (dir / "t.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(has(r.out, "run: 200 frames in, 200 with outputs, 0 dropped")) << r.out;
  EXPECT_TRUE(has(r.out, "p99_us")) << r.out;
  EXPECT_TRUE(has(r.out, "plus (add)")) << r.out;
  std::ifstream f(dir / "outputs.jsonl");
  std::string all((std::istreambuf_iterator<char>(f)), {});
  EXPECT_EQ(count_lines(all), 200u);
  std::ifstream s(dir / "summary.json");
  auto summary = nlohmann::json::parse(s);
  EXPECT_EQ(summary["frames"], 200);
  std::ifstream t(dir / "t.json");
  auto trace = nlohmann::json::parse(t);
  EXPECT_GE(trace["traceEvents"].size(), 600u);  // 3 nodes x 200 frames, + metadata
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(Cli, RunBindsAStreamToGraphInputs) {
  auto r = sh("run -q " + kPlug + " " + kGraphs +
                  "needs_value.json --stream /dev/null --source counter_source --set source.count=4",
              false);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(count_lines(r.out), 4u);
  EXPECT_TRUE(has(r.out, "\"plus\":4")) << r.out;
  auto no_src = sh("run " + kPlug + " " + kGraphs + "chain.json");
  EXPECT_EQ(no_src.code, 2) << no_src.out;
  EXPECT_TRUE(has(no_src.out, "has no source node")) << no_src.out;
  auto bad = sh("run " + kPlug + " " + kGraphs + "chain.json --stream /dev/null --source counter_source");
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_TRUE(has(bad.out, "graph input `x` (int) is not provided by source `counter_source`")) << bad.out;
}

TEST(Cli, InspectAndDot) {
  auto all = sh("inspect " + kPlug);
  EXPECT_EQ(all.code, 0) << all.out;
  EXPECT_TRUE(has(all.out, "counter_source")) << all.out;
  auto broken = sh("inspect " + kPlug + " --plugin-path " + GF_TEST_PLUGIN_DIR "/broken");
  EXPECT_TRUE(has(broken.out, "warning: plugin `" GF_TEST_PLUGIN_DIR
                              "/broken/libgraspflow_badabi.so` was built for plugin ABI version 99"))
      << "broken plugins are reported loudly: " << broken.out;
  auto one = sh("inspect add " + kPlug, false);
  EXPECT_TRUE(has(one.out, "delay_us : int = 0 us  [0, 1000000]")) << one.out;
  auto j = sh("inspect add --json " + kPlug, false);
  auto doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc["name"], "add");
  EXPECT_EQ(doc["plugin"], "testing");
  auto unknown = sh("inspect ad " + kPlug);
  EXPECT_EQ(unknown.code, 1);
  EXPECT_TRUE(has(unknown.out, "did you mean `add`?")) << unknown.out;
  auto dot = sh("dot " + kPlug + " " + kGraphs + "chain.json", false);
  EXPECT_EQ(dot.code, 0);
  EXPECT_TRUE(has(dot.out, "digraph \"chain\"")) << dot.out;
  EXPECT_TRUE(has(dot.out, "\"a\" -> \"b\" [label=\"sum -> a\\nint\"]")) << dot.out;
}

TEST(Cli, InspectGraphListsExposedParamsAndDotDrawsClusters) {
  auto r = sh("inspect " + kGraphs + "compose/lib/add_twice.json " + kPlug);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(has(r.out, "k -> second.k : int = 1  [-1000000, 1000000]")) << r.out;
  EXPECT_TRUE(has(r.out, "k0 -> first.k : int = 5")) << r.out;
  EXPECT_TRUE(has(r.out, "    x : int\n")) << r.out;
  auto j =
      nlohmann::json::parse(sh("inspect " + kGraphs + "compose/lib/nested.json --json " + kPlug, false).out);
  EXPECT_EQ(j["params"][0]["target"], "inner.k");
  EXPECT_EQ(j["nodes_flattened"], 2);
  EXPECT_EQ(sh("inspect " + kGraphs + "../graphs_bad/71_subgraph_unexposed_param.json " + kPlug).code, 1);
  r = sh("dot " + kGraphs + "compose/two_levels.json " + kPlug);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(has(r.out, "subgraph \"cluster_n\" {")) << r.out;
  EXPECT_TRUE(has(r.out, "subgraph \"cluster_n/inner\" {")) << r.out;
  EXPECT_TRUE(has(r.out, "compose/lib/add_twice.json)\"")) << r.out;
  EXPECT_TRUE(has(r.out, "\"n/inner/first\" -> \"n/inner/second\"")) << r.out;
  r = sh("dot " + kGraphs + "compose/map_graph.json " + kPlug);
  EXPECT_TRUE(has(r.out, "\"list\" -> \"each\" [label=\"each element of values -> element\", style=bold]"))
      << r.out;
}

TEST(Cli, RunWritesListsAsJsonArrays) {
  auto r = sh("run " + kGraphs + "compose/stream_map.json " + kPlug, false);
  ASSERT_EQ(r.code, 0) << r.out;
  std::istringstream lines(r.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    auto j = nlohmann::json::parse(line);
    const auto& each = j["outputs"]["each"];
    ASSERT_TRUE(each.is_array()) << line;
    ASSERT_EQ(each.size(), std::size_t(n)) << line;  // frame n maps over 0..n-1
    for (int e = 0; e < n; ++e)
      if (e % 2 == 0)
        EXPECT_EQ(each[std::size_t(e)]["error"], "element " + std::to_string(e) + ": fail_on failed: value " +
                                                     std::to_string(e) + " is divisible by 2");
      else
        EXPECT_EQ(each[std::size_t(e)], e);
    ++n;
  }
  EXPECT_EQ(n, 5);
}
