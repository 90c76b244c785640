// The plugin loader's errors, exactly: not found (folders searched), not a plugin (no entry point),
// ABI mismatch (both versions), dlopen failure (dlerror text), a stage name registered twice.
#include <gtest/gtest.h>

#include <cstdlib>

#include "graspflow/core/graspflow.hpp"

namespace {
const std::string kGood = GF_TEST_PLUGIN_DIR;
const std::string kDir = GF_TEST_PLUGIN_DIR "/broken";

std::string error_of(gf::PluginLoader& l, const std::string& what) {
  try {
    l.load(what);
  } catch (const gf::PluginError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(PluginLoader, LoadsByShortNameAndRecordsStages) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kGood);
  const auto& p = l.load("testing");
  EXPECT_EQ(p.name, "testing");
  EXPECT_EQ(p.version, "1.0.0");
  EXPECT_EQ(p.file, kGood + "/libgraspflow_testing.so");
  EXPECT_GE(p.stages.size(), 8u);
  ASSERT_NE(r.find("add"), nullptr);
  EXPECT_EQ(r.find("add")->plugin, "testing");
  EXPECT_EQ(r.find("add")->plugin_file, kGood + "/libgraspflow_testing.so");
  EXPECT_EQ(&l.load("testing"), &p);  // second load is a no-op
}

TEST(PluginLoader, NotFoundListsTheFoldersSearched) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path("/first/folder");
  setenv("GRASPFLOW_PLUGIN_PATH", "/env/one:/env/two", 1);
  std::string e = error_of(l, "nosuch");
  unsetenv("GRASPFLOW_PLUGIN_PATH");
  EXPECT_NE(e.find("plugin `nosuch` not found: no libgraspflow_nosuch.so in the plugin search path"),
            std::string::npos)
      << e;
  auto first = e.find("/first/folder"), env1 = e.find("/env/one"), env2 = e.find("/env/two");
  ASSERT_NE(first, std::string::npos) << e;
  ASSERT_NE(env1, std::string::npos) << e;
  ASSERT_NE(env2, std::string::npos) << e;
  EXPECT_LT(first, env1);  // --plugin-path before GRASPFLOW_PLUGIN_PATH
  EXPECT_LT(env1, env2);
}

TEST(PluginLoader, SearchOrderPrefersPluginPathOverEnvironment) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kGood);
  setenv("GRASPFLOW_PLUGIN_PATH", "/somewhere/else", 1);
  auto path = l.search_path();
  unsetenv("GRASPFLOW_PLUGIN_PATH");
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path[0], kGood);
  EXPECT_EQ(path[1], "/somewhere/else");
}

TEST(PluginLoader, NotAPluginNamesTheMissingEntryPoint) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kDir);
  std::string e = error_of(l, "noentry");
  EXPECT_NE(e.find("`" + kDir +
                   "/libgraspflow_noentry.so` is not a graspflow plugin: it does not export the entry point "
                   "`graspflow_plugin`"),
            std::string::npos)
      << e;
}

TEST(PluginLoader, AbiMismatchGivesBothVersions) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kDir);
  std::string e = error_of(l, "badabi");
  EXPECT_NE(e.find("was built for plugin ABI version 99, this graspflow runtime has ABI version 1"),
            std::string::npos)
      << e;
}

TEST(PluginLoader, DlopenFailureShowsDlerror) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kDir);
  std::string e = error_of(l, "unresolved");
  EXPECT_NE(e.find("plugin `unresolved`: cannot load " + kDir + "/libgraspflow_unresolved.so: "),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("undefined symbol: gf_symbol_that_does_not_exist"), std::string::npos) << e;
}

TEST(PluginLoader, DuplicateStageNamesBothPlugins) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kDir);
  l.load(kGood + "/libgraspflow_testing.so");
  std::string e = error_of(l, "dupe");
  EXPECT_NE(e.find("stage `add` is registered twice: by plugin `testing` (" + kGood +
                   "/libgraspflow_testing.so) and by plugin `dupe` (" + kDir + "/libgraspflow_dupe.so)"),
            std::string::npos)
      << e;
}

TEST(PluginLoader, LoadByPathAndMissingPath) {
  gf::Registry r;
  gf::PluginLoader l(r);
  EXPECT_EQ(l.load(kGood + "/libgraspflow_testing.so").name, "testing");
  EXPECT_EQ(error_of(l, "/no/such/libgraspflow_x.so"),
            "plugin file `/no/such/libgraspflow_x.so` does not exist");
}

TEST(PluginLoader, LoadAllReportsBrokenPluginsWithoutStopping) {
  gf::Registry r;
  gf::PluginLoader l(r);
  l.add_search_path(kDir);
  l.add_search_path(kGood);
  auto errors = l.load_all();  // folder order, then name order: badabi, dupe, noentry, unresolved, testing
  ASSERT_NE(r.find("add"), nullptr);
  EXPECT_EQ(r.find("add")->plugin, "dupe");      // dupe came first and took `add`
  EXPECT_EQ(r.find("counter_source"), nullptr);  // testing failed and was rolled back whole
  std::string all;
  for (const auto& e : errors) all += e + "\n";
  EXPECT_NE(all.find("ABI version 99"), std::string::npos) << all;
  EXPECT_NE(all.find("does not export the entry point"), std::string::npos) << all;
  EXPECT_NE(all.find("undefined symbol"), std::string::npos) << all;
  EXPECT_NE(all.find("registered twice"), std::string::npos) << all;
}
