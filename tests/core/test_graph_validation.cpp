// The malformed-graph corpus: every tests/core/graphs_bad/*.json must fail validation with (at least) the
// messages in its .expect file, one substring per line, each with its JSON pointer and node. A file that
// crashes the validator, passes validation, or gives a vaguer message fails this test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "graspflow/core/graspflow.hpp"

namespace fs = std::filesystem;

namespace {

struct Corpus : ::testing::Test {
  gf::Registry registry;
  gf::PluginLoader loader{registry};
  void SetUp() override { loader.add_search_path(GF_TEST_PLUGIN_DIR); }

  std::vector<gf::Diagnostic> check(const std::string& path) {
    std::vector<gf::Diagnostic> diags;
    gf::GraphSpec spec = gf::read_graph_file(path, diags);
    gf::load_plugins(spec, loader, diags);
    gf::validate(spec, registry, diags);
    return diags;
  }
};

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

}  // namespace

TEST_F(Corpus, ValidGraphPasses) {
  auto diags = check(GF_SOURCE_DIR "/tests/core/graphs/chain.json");
  EXPECT_TRUE(diags.empty()) << gf::format(diags);
}

TEST_F(Corpus, EveryMalformedGraphFailsWithItsExactMessages) {
  const fs::path dir = GF_SOURCE_DIR "/tests/core/graphs_bad";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 30u);
  for (const auto& f : files) {
    SCOPED_TRACE(f.filename().string());
    auto expect_file = fs::path(f).replace_extension(".expect");
    ASSERT_TRUE(fs::exists(expect_file)) << "every corpus file needs its .expect";
    auto diags = check(f.string());
    ASSERT_FALSE(diags.empty()) << "passed validation";
    const std::string text = gf::format(diags);
    for (const auto& d : diags) EXPECT_EQ(d.file, f.string()) << "every diagnostic names the file";
    for (const auto& want : lines(expect_file))
      EXPECT_NE(text.find(want), std::string::npos) << "missing: " << want << "\ngot:\n" << text;
  }
}

TEST_F(Corpus, MissingFileIsADiagnostic) {
  auto diags = check("/nonexistent/graph.json");
  ASSERT_EQ(diags.size(), 1u);
  EXPECT_EQ(diags[0].str(), "/nonexistent/graph.json: cannot read graph file: no such file");
}

TEST_F(Corpus, OverridesAreValidatedWithTheirOrigin) {
  std::vector<gf::Diagnostic> diags;
  gf::GraphSpec spec = gf::read_graph_file(GF_SOURCE_DIR "/tests/core/graphs/chain.json", diags);
  gf::apply_override(spec, "a.k=9", diags);
  gf::apply_override(spec, "a.kk=1", diags);
  gf::apply_override(spec, "b.mode=negat", diags);
  gf::apply_override(spec, "zz.k=1", diags);
  gf::apply_override(spec, "novalue", diags);
  gf::load_plugins(spec, loader, diags);
  gf::validate(spec, registry, diags);
  std::string text = gf::format(diags);
  EXPECT_NE(text.find("--set a.kk=1: [node a] unknown param `kk` of add; did you mean `k`?"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("--set b.mode=negat: [node b] param `mode`: `negat` is not a valid choice"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("--set zz.k=1: no node `zz`"), std::string::npos) << text;
  EXPECT_NE(text.find("--set novalue: expected node.param=VALUE"), std::string::npos) << text;
  EXPECT_EQ(diags.size(), 4u) << text;  // a.k=9 is fine
  EXPECT_EQ(spec.node("a")->params["k"], 9);
}

// Validation must never crash: mutate the valid graph byte by byte and validate every variant.
TEST_F(Corpus, NeverCrashesOnMutatedInput) {
  std::ifstream f(GF_SOURCE_DIR "/tests/core/graphs/chain.json");
  std::string text((std::istreambuf_iterator<char>(f)), {});
  const char subs[] = {'{', '}', '[', ']', '"', ',', ':', '.', 'x', '0', ' ', '\0'};
  int invalid = 0, total = 0;
  for (std::size_t i = 0; i < text.size(); i += 3) {
    for (char c : subs) {
      std::string t = text;
      t[i] = c;
      std::vector<gf::Diagnostic> diags;
      gf::GraphSpec spec = gf::parse_graph(t, "mutant.json", diags);
      gf::load_plugins(spec, loader, diags);
      gf::validate(spec, registry, diags);
      ++total;
      invalid += !diags.empty();
    }
  }
  EXPECT_GT(invalid, total / 2);  // most mutations break the graph, and each is reported, not crashed on
}
