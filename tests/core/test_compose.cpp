// Subgraphs and map nodes (issue 9 "Runtime"): a subgraph runs exactly like its hand-flattened copy, its
// exposed params reach the inner nodes (from the file, the outer node and --set), a map applies its body to
// every element in order with per-element failures, serially and in parallel, and the path rules of
// subgraph files hold on the file system (symbolic links made by the test).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "graspflow/core/graspflow.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kDir = GF_SOURCE_DIR "/tests/core/graphs/compose/";

struct Compose : ::testing::Test {
  gf::Registry registry;
  gf::PluginLoader loader{registry};
  void SetUp() override { loader.add_search_path(GF_TEST_PLUGIN_DIR); }

  std::vector<gf::Diagnostic> check(const std::string& path, const std::vector<std::string>& sets = {}) {
    std::vector<gf::Diagnostic> diags;
    gf::GraphSpec spec = gf::read_graph_file(path, diags);
    for (const auto& s : sets) gf::apply_override(spec, s, diags);
    gf::load_plugins(spec, loader, diags);
    gf::validate(spec, registry, diags);
    return diags;
  }
  std::shared_ptr<const gf::Contract> contract_of(const std::string& name) {
    std::vector<gf::Diagnostic> diags;
    gf::GraphSpec spec = gf::read_graph_file(kDir + name, diags);
    gf::load_plugins(spec, loader, diags);
    EXPECT_TRUE(diags.empty()) << gf::format(diags);
    return gf::graph_contract(spec, registry);
  }
  gf::Graph load(const std::string& name, const std::vector<std::string>& sets = {}) {
    return gf::Graph::load(kDir + name, loader, sets);
  }
};

gf::Packet int_packet(int64_t v) {
  return gf::Packet::make<int64_t>(v, 0);
}

}  // namespace

TEST_F(Compose, SubgraphRunsLikeItsHandFlattenedCopy) {
  gf::Graph sub = load("outer.json");
  gf::Graph flat = load("outer_flat.json");
  std::mt19937 rng(9);
  std::uniform_int_distribution<int64_t> d(-100000, 100000);
  for (int i = 0; i < 200; ++i) {
    const int64_t x = d(rng);
    gf::Frame a = sub.run({{"x", int_packet(x)}}, i);
    gf::Frame b = flat.run({{"x", int_packet(x)}}, i);
    // outer.json: pre +1, twice (+5 from the file, +3 from the outer node), more (-2 from the outer node,
    // +1 the stage default), then x 0.5.
    ASSERT_DOUBLE_EQ(a.output("y").get<double>(), double(x + 8) * 0.5);
    ASSERT_DOUBLE_EQ(a.output("y").get<double>(), b.output("y").get<double>());
    ASSERT_EQ(a.output("mid").get<int64_t>(), x + 6);
    ASSERT_EQ(a.output("same").get<int64_t>(), b.output("same").get<int64_t>());  // a passed-through input
  }
}

TEST_F(Compose, FlatteningNamesInnerNodesByTheirPathAndKeepsNoSubgraphNode) {
  gf::Graph g = load("outer.json");
  std::vector<std::string> ids;
  for (const auto& n : g.spec().nodes) {
    ids.push_back(n.id);
    EXPECT_TRUE(n.graph.empty()) << n.id;
  }
  EXPECT_EQ(ids, (std::vector<std::string>{"pre", "twice/first", "twice/second", "more/first", "more/second",
                                           "out"}));
  EXPECT_EQ(g.spec().node("twice/second")->params["k"], 3);
  EXPECT_EQ(g.spec().node("twice/first")->params["k"], 5);
  EXPECT_EQ(g.spec().node("more/first")->params["k"], -2);
  EXPECT_EQ(g.spec().node("twice/first")->file, kDir + "lib/add_twice.json");
  std::vector<std::string> profiled;
  for (const auto& s : g.profiler().stats()) profiled.push_back(s.node);
  EXPECT_EQ(profiled.size(), 6u);
}

// An inner node that feeds only subgraph outputs the including graph leaves unused does not run (nor is it
// profiled), at any depth; the including graph's own nodes run whatever reads them, and so does an inner
// node that feeds nothing in its own file (a sink writes something).
TEST_F(Compose, InnerNodesFeedingOnlyUnusedOutputsDoNotRun) {
  gf::Graph g = load("uses_mid.json");
  std::vector<std::string> ids;
  for (const auto& n : g.spec().nodes) ids.push_back(n.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"s/first", "s/spare", "t/inner/first", "t/inner/spare", "own"}));
  EXPECT_EQ(g.profiler().stats().size(), 5u);
  for (int64_t x : {-3, 0, 41}) {
    const gf::Frame f = g.run({{"x", int_packet(x)}}, 0);
    EXPECT_EQ(f.output("m").get<int64_t>(), x + 5);
    EXPECT_EQ(f.output("n").get<int64_t>(), x + 10);
  }
}

TEST_F(Compose, SetReachesAnExposedParamThroughTwoLevels) {
  gf::Graph g = load("two_levels.json");
  gf::Graph h = load("two_levels.json", {"n.k=-40"});
  for (int64_t x : {-7, 0, 12, 999}) {
    EXPECT_EQ(g.run({{"x", int_packet(x)}}, 0).output("y").get<int64_t>(), x + 7);
    EXPECT_EQ(h.run({{"x", int_packet(x)}}, 0).output("y").get<int64_t>(), x - 40);
  }
  auto diags = check(kDir + "two_levels.json", {"n.k=2000000"});
  ASSERT_EQ(diags.size(), 1u) << gf::format(diags);
  EXPECT_EQ(diags[0].pointer, "--set n.k=2000000");
  EXPECT_NE(diags[0].message.find("param `k`: 2000000 is above the maximum 1000000"), std::string::npos)
      << diags[0].str();
  diags = check(kDir + "two_levels.json", {"n.k0=1"});
  ASSERT_EQ(diags.size(), 1u) << gf::format(diags);
  EXPECT_NE(diags[0].message.find("param `k0` is not exposed by subgraph `lib/nested.json`"),
            std::string::npos)
      << diags[0].str();
}

TEST_F(Compose, GraphContractListsPortsAndExposedParamsWithDefaults) {
  auto c = contract_of("lib/add_twice.json");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->input_names(), (std::vector<std::string>{"x"}));
  EXPECT_EQ(c->output_names(), (std::vector<std::string>{"mid", "same", "y"}));  // JSON object order
  ASSERT_EQ(c->params.size(), 2u);
  EXPECT_EQ(c->param("k0")->default_value, 5);  // the file's value
  EXPECT_EQ(c->param("k")->default_value, 1);   // the stage's default
  EXPECT_NE(c->param("k")->doc.find("(second.k)"), std::string::npos);
}

TEST_F(Compose, MapAppliesAStageToEveryElementInOrderWithFailuresAsElements) {
  gf::Graph g = load("map_stage.json");
  std::mt19937 rng(3);
  uint64_t elements = 0;
  for (int i = 0; i < 60; ++i) {
    const int64_t n = std::uniform_int_distribution<int64_t>(0, 40)(rng);
    elements += uint64_t(n);
    gf::Frame f = g.run({{"n", int_packet(n)}}, i);
    const auto& l = f.output("each").get<gf::PacketList>();
    ASSERT_EQ(l.size(), std::size_t(n));
    EXPECT_EQ(l.element_type, "int");
    int64_t sum = 0, failed = 0;
    for (int64_t e = 0; e < n; ++e) {
      const int64_t v = e + 1;  // iota start 1
      if (v % 3 == 0) {
        ++failed;
        ASSERT_FALSE(l.ok(std::size_t(e)));
        EXPECT_EQ(l.errors[std::size_t(e)], "element " + std::to_string(e) + ": fail_on failed: value " +
                                                std::to_string(v) + " is divisible by 3");
      } else {
        sum += v;
        ASSERT_TRUE(l.ok(std::size_t(e)));
        EXPECT_EQ(l.get<int64_t>(std::size_t(e)), v);
      }
    }
    EXPECT_EQ(f.output("sum").get<int64_t>(), sum);
    EXPECT_EQ(f.output("failed").get<int64_t>(), failed);
  }
  for (const auto& s : g.profiler().stats())
    if (s.node == "each") {
      EXPECT_EQ(s.elements, elements);
      EXPECT_NEAR(s.per_element_us * double(s.elements), s.total_us, 1e-6 * s.total_us + 1e-9);
    }
  EXPECT_NE(g.profiler().table().find("elements"), std::string::npos);
}

TEST_F(Compose, MapOverASubgraphWithALoopWideInputAndAChainedMap) {
  gf::Graph g = load("map_graph.json");
  std::mt19937 rng(5);
  for (int i = 0; i < 60; ++i) {
    const int64_t n = std::uniform_int_distribution<int64_t>(0, 30)(rng);
    const int64_t off = std::uniform_int_distribution<int64_t>(-50, 50)(rng);
    gf::Frame f = g.run({{"n", int_packet(n)}, {"offset", int_packet(off)}}, i);
    const auto& value = f.output("value").get<gf::PacketList>();
    const auto& plus = f.output("plus").get<gf::PacketList>();
    const auto& again = f.output("again").get<gf::PacketList>();
    ASSERT_EQ(value.size(), std::size_t(n));
    ASSERT_EQ(again.size(), std::size_t(n));
    int64_t sum = 0, failed = 0;
    for (int64_t e = 0; e < n; ++e) {
      const auto k = std::size_t(e);
      const int64_t v = e + off;
      ASSERT_TRUE(plus.ok(k));  // the other output of the same element survives
      EXPECT_EQ(plus.get<int64_t>(k), v);
      if (v % 4 == 0) {
        ++failed;
        EXPECT_FALSE(value.ok(k));
        EXPECT_NE(value.errors[k].find("node `each/check` (stage fail_on) failed"), std::string::npos)
            << value.errors[k];
        EXPECT_FALSE(again.ok(k));
        EXPECT_NE(again.errors[k].find("element " + std::to_string(e) + " failed upstream: element"),
                  std::string::npos)
            << again.errors[k];
      } else {
        EXPECT_EQ(value.get<int64_t>(k), v);
        EXPECT_EQ(again.get<int64_t>(k), v + 100);
        sum += v + 100;
      }
    }
    EXPECT_EQ(f.output("sum").get<int64_t>(), sum);
    EXPECT_EQ(f.output("failed").get<int64_t>(), failed);
  }
}

// A subgraph input that every inner reader takes as optional (add2's `b`) is optional on the subgraph too:
// a map over the subgraph runs when the outer graph has no value for it (as find_cylinders' per-candidate
// body runs without a pose), where before the map node silently emitted nothing. An input mapped over, or
// passed straight to an output, stays required.
TEST_F(Compose, ASubgraphInputOnlyReadAsOptionalIsOptional) {
  auto c = contract_of("lib/add_loopwide.json");
  ASSERT_TRUE(c);
  ASSERT_EQ(c->inputs.size(), 2u);
  EXPECT_FALSE(c->inputs[0].optional);  // element: read by add2's required `a`
  EXPECT_TRUE(c->inputs[1].optional);   // offset: read only by add2's optional `b`
  auto t = contract_of("lib/add_twice.json");
  ASSERT_TRUE(t);
  EXPECT_FALSE(t->inputs[0].optional);  // x: also an output

  gf::Graph g = load("map_graph.json");
  for (int64_t n : {0, 1, 7}) {
    gf::Frame f = g.run({{"n", int_packet(n)}}, n);  // no offset
    ASSERT_TRUE(f.has("value")) << "the map over the subgraph did not run without the optional input";
    const auto& value = f.output("value").get<gf::PacketList>();
    ASSERT_EQ(value.size(), std::size_t(n));
    for (int64_t e = 1; e < n; ++e) {
      if (e % 4 == 0) continue;                          // fail_on's multiples
      EXPECT_EQ(value.get<int64_t>(std::size_t(e)), e);  // element + 0
    }
  }
}

TEST_F(Compose, ParallelElementsGiveTheSerialResult) {
  gf::Graph serial = load("map_graph.json");
  gf::Graph parallel = load("map_graph.json");
  parallel.set_threads(2);
  for (int64_t n : {0, 1, 2, 17, 300}) {
    gf::Frame a = serial.run({{"n", int_packet(n)}, {"offset", int_packet(3)}}, 0);
    gf::Frame b = parallel.run({{"n", int_packet(n)}, {"offset", int_packet(3)}}, 0);
    const auto& la = a.output("again").get<gf::PacketList>();
    const auto& lb = b.output("again").get<gf::PacketList>();
    ASSERT_EQ(la.size(), lb.size());
    for (std::size_t e = 0; e < la.size(); ++e) {
      ASSERT_EQ(la.ok(e), lb.ok(e)) << e;
      if (la.ok(e)) {
        EXPECT_EQ(la.get<int64_t>(e), lb.get<int64_t>(e));
      }
      EXPECT_EQ(la.errors[e], lb.errors[e]);
    }
  }
}

TEST_F(Compose, StreamedMapWithThreadsMatchesOneThread) {
  const std::string text = R"({"plugins": ["testing"], "nodes": [
      {"id": "src", "stage": "counter_source", "params": {"count": 300}},
      {"id": "list", "stage": "iota", "in": {"n": "src.value"}},
      {"id": "each", "stage": "fail_on", "map": {"a": "list.values"}, "params": {"every": 7}},
      {"id": "total", "stage": "sum_list", "in": {"values": "each.a"}}],
    "outputs": {"sum": "total.sum", "failed": "total.failed"}})";
  auto run = [&](int threads) {
    std::vector<gf::Diagnostic> d;
    auto spec = gf::parse_graph(text, "stream.json", d);
    gf::load_plugins(spec, loader, d);
    EXPECT_TRUE(d.empty()) << gf::format(d);
    gf::Graph g = gf::Graph::compile(spec, registry);
    std::vector<std::pair<int64_t, int64_t>> out;
    gf::StreamOptions opts;
    opts.threads = threads;
    g.stream(opts, [&](const gf::Frame& f) {
      out.emplace_back(f.output("sum").get<int64_t>(), f.output("failed").get<int64_t>());
    });
    return out;
  };
  auto one = run(1), two = run(2);
  ASSERT_EQ(one.size(), 300u);
  EXPECT_EQ(one, two);
  // frame n maps over 0..n-1: failed = multiples of 7 below n (0 included).
  EXPECT_EQ(one[50].second, 8);
  EXPECT_EQ(one[50].first, 49 * 50 / 2 - 7 * (7 * 8 / 2));
}

TEST_F(Compose, ListsAreWrittenAsJsonArraysWithErrorEntries) {
  gf::Graph g = load("map_stage.json");
  gf::Frame f = g.run({{"n", int_packet(4)}}, 0);
  const gf::Packet& p = f.output("each");
  const auto* info = gf::TypeRegistry::instance().find(p);  // what `run` and jsonl_sink use
  ASSERT_TRUE(info && info->encode);
  EXPECT_EQ(info->name, "list<int>");
  EXPECT_EQ(info->encode(p.raw()).dump(),
            R"([1,2,{"error":"element 2: fail_on failed: value 3 is divisible by 3"},4])");
  EXPECT_EQ(gf::TypeRegistry::instance().find("list<list<int>>")->element, "list<int>");
  EXPECT_EQ(gf::TypeRegistry::instance().find("list<nope>"), nullptr);
  EXPECT_EQ(gf::TypeRegistry::instance().find("int_vec")->element, "int");
}

// Path rules on the file system: symbolic links made now, before validation.
TEST_F(Compose, SubgraphPathRulesHoldOnTheFileSystem) {
  const fs::path root = fs::temp_directory_path() / ("gf_compose_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "top" / "lib");
  fs::create_directories(root / "outside");
  fs::copy_file(kDir + "lib/add_twice.json", root / "outside" / "add_twice.json");
  fs::copy_file(kDir + "lib/add_twice.json", root / "top" / "lib" / "add_twice.json");
  fs::create_symlink(root / "outside" / "add_twice.json", root / "top" / "lib" / "link_file.json");
  fs::create_directory_symlink(root / "outside", root / "top" / "linkdir");
  fs::create_symlink(root / "top" / "lib" / "add_twice.json", root / "top" / "lib" / "inside_link.json");
  auto graph_naming = [&](const std::string& path) {
    const fs::path f = root / "top" / "g.json";
    std::ofstream(f) << R"({"plugins": ["testing"], "inputs": {"x": "int"}, "nodes": [{"id": "s", "graph": ")"
                     << path << R"(", "in": {"x": "x"}}], "outputs": {"y": "s.y"}})";
    return check(f.string());
  };
  EXPECT_TRUE(graph_naming("lib/add_twice.json").empty());
  EXPECT_TRUE(graph_naming("lib/../lib/add_twice.json").empty());  // `..` that stays inside is fine
  EXPECT_TRUE(graph_naming("lib/inside_link.json").empty());       // a link that stays inside is fine
  for (const std::string bad : {"lib/link_file.json", "linkdir/add_twice.json"}) {
    auto d = graph_naming(bad);
    ASSERT_EQ(d.size(), 1u) << bad << "\n" << gf::format(d);
    EXPECT_NE(d[0].message.find("goes through a symbolic link to `" +
                                fs::weakly_canonical(root / "outside" / "add_twice.json").string() + "`"),
              std::string::npos)
        << d[0].str();
  }
  auto d = graph_naming("../outside/add_twice.json");
  ASSERT_EQ(d.size(), 1u) << gf::format(d);
  EXPECT_NE(d[0].message.find("leads out of `" + (root / "top").string() + "`"), std::string::npos)
      << d[0].str();
  d = graph_naming((root / "top" / "lib" / "add_twice.json").string());
  ASSERT_EQ(d.size(), 1u) << gf::format(d);
  EXPECT_NE(d[0].message.find("is absolute"), std::string::npos) << d[0].str();
  fs::remove_all(root);
}
