// Issue 12, graph files are data (README "Graph files are data"), through the `graspflow` program:
//   - a graph's `plugins` are short names on the plugin search path; a path, `..` or another character is
//     refused with its JSON pointer and the plugins found, and no code is loaded (the marker plugin's
//     constructor would create a file); --plugin-path and --plugin-file load them explicitly;
//   - every path a graph writes stays under the output folder: absolute, `..` and symbolic-link escapes
//     are refused at validation with the node, a link made during the run is refused when the file is
//     opened, and nothing is created outside the output folder (the temp tree is compared entry by entry);
//     --allow-write-anywhere allows them;
//   - paths a graph reads are relative to the graph file and reported with their pointer when missing.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "shell.hpp"

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kBin = GF_BINARY_DIR "/bin/graspflow";
const std::string kPluginDir = GF_BINARY_DIR "/plugins";
const std::string kMarker = GF_MARKER_PLUGIN;
const std::string kWorld = GF_SOURCE_DIR "/examples/worlds/two_cylinders.json";

struct Result {
  int code;
  std::string out;
};

// A fresh folder under /tmp (its real path), removed with everything in it (links are not followed).
struct TempTree {
  fs::path root;
  TempTree() {
    std::string t = (fs::temp_directory_path() / "gf_rules_XXXXXX").string();
    root = fs::canonical(mkdtemp(t.data()));
    fs::create_directories(root / "work");
    fs::create_directories(root / "outside");
  }
  ~TempTree() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
  fs::path operator/(const std::string& p) const { return root / p; }
  std::string str(const std::string& p) const { return (root / p).string(); }
};

// Every entry under `dir` with its kind (links not followed): two equal snapshots mean nothing was made.
std::set<std::string> snapshot(const fs::path& dir) {
  std::set<std::string> s;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const char kind = it->is_symlink() ? 'l' : it->is_directory() ? 'd' : 'f';
    s.insert(std::string(1, kind) + " " + fs::relative(it->path(), dir).string());
  }
  return s;
}

// Runs the CLI in `cwd` without GRASPFLOW_PLUGIN_PATH, stderr merged into the output.
Result cli(const fs::path& cwd, const std::string& args, const std::string& env = "") {
  const std::string cmd =
      "cd '" + cwd.string() + "' && env -u GRASPFLOW_PLUGIN_PATH " + env + " " + kBin + " " + args + " 2>&1";
  const auto r = gf::test::run_shell(cmd);
  return {r.code, r.out};
}

void write_json(const fs::path& p, const Json& j) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << j.dump(2) << "\n";
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t i = s.find(from); i != std::string::npos; i = s.find(from, i + to.size()))
    s.replace(i, from.size(), to);
  return s;
}

// depth -> jsonl_sink `log` (out_dir as given; null leaves it unset).
Json sink_graph(const Json& out_dir) {
  Json node{{"id", "log"}, {"stage", "jsonl_sink"}, {"in", {{"depth", "depth"}}}};
  if (!out_dir.is_null()) node["params"] = {{"out_dir", out_dir}};
  return {{"name", "sink"},
          {"plugins", {"io"}},
          {"inputs", {{"depth", "depth_image"}}},
          {"nodes", Json::array({node})},
          {"outputs", {{"depth", "depth"}}}};
}

const std::string kRemedy = "; give a path relative to the output folder, or pass --allow-write-anywhere";

std::string run_args(const fs::path& graph, const std::string& out, const std::string& more = "") {
  return "run " + graph.string() + " --stream " + kWorld + " --set source.frames=2 -q --plugin-path " +
         kPluginDir + (out.empty() ? "" : " --out " + out) + (more.empty() ? "" : " " + more);
}

// ---------------------------------------------------------------------------------------------------------
// Plugin names

// The names after "plugins found: " in a refusal, up to " (a plugin file".
std::set<std::string> plugins_listed(const std::string& out) {
  std::set<std::string> names;
  auto a = out.find("plugins found: "), b = out.find(" (a plugin file");
  if (a == std::string::npos || b == std::string::npos || b < a) return names;
  std::stringstream ss(out.substr(a + 15, b - a - 15));
  for (std::string n; std::getline(ss, n, ',');) names.insert(n.substr(n.find_first_not_of(' ')));
  return names;
}

TEST(GraphRules, PluginEntriesThatAreNotShortNamesAreRefusedAndLoadNothing) {
  TempTree t;
  const std::string marker_file = t.str("marker_loaded");
  const std::string env = "GF_MARKER_FILE=" + marker_file;
  const std::string dir = fs::path(kMarker).parent_path().string();
  const std::vector<std::pair<std::string, std::string>> refused = {
      {kMarker, "is a path"},
      {"/some/folder/evil", "is a path"},
      {"../marker/libgraspflow_marker", "is a path"},
      {"marker\\x", "is a path"},
      {"..", "contains `..`"},
      {"marker..", "contains `..`"},
      {"libgraspflow_marker.so", "has characters outside [a-z0-9_]"},
      {"Marker", "has characters outside [a-z0-9_]"},
      {"mark-er", "has characters outside [a-z0-9_]"},
      {"", "is empty"},
  };
  for (const auto& [name, why] : refused) {
    SCOPED_TRACE(name);
    const fs::path g = t / "g.json";
    write_json(g, {{"plugins", {"io", name}}, {"nodes", Json::array()}});
    const auto before = snapshot(t.root);
    const Result r = cli(t / "work", "validate " + g.string() + " --plugin-path " + dir, env);
    EXPECT_EQ(r.code, 1) << r.out;
    const std::string want = "error: " + g.string() + ":/plugins/1: plugin name `" + name + "` " + why +
                             "; a graph names plugins by their short name ([a-z0-9_]) on the plugin search "
                             "path, plugins found: ";
    EXPECT_EQ(r.out.rfind(want, 0), 0u) << r.out;
    EXPECT_NE(r.out.find(" (a plugin file is loaded from the command line only: --plugin-file PATH)\n"),
              std::string::npos)
        << r.out;
    const auto listed = plugins_listed(r.out);
    for (const char* p : {"io", "marker", "vision", "geometry", "sim"}) EXPECT_TRUE(listed.count(p)) << p;
    EXPECT_FALSE(fs::exists(marker_file)) << "the plugin's code was loaded";
    EXPECT_EQ(snapshot(t.root), before);
    if (name != kMarker && name != "..") continue;  // each CLI call costs seconds on a loaded machine
    // `run` refuses it the same way, before anything runs.
    const Result run = cli(t / "work", run_args(g, t.str("out"), "--plugin-path " + dir), env);
    EXPECT_EQ(run.code, 1) << run.out;
    EXPECT_NE(run.out.find(":/plugins/1: plugin name `" + name + "` " + why), std::string::npos) << run.out;
    EXPECT_FALSE(fs::exists(marker_file));
    EXPECT_EQ(snapshot(t.root), before);
  }
}

TEST(GraphRules, PluginsLoadFromChosenPlacesOnlyFromTheCommandLine) {
  TempTree t;
  const std::string marker_file = t.str("marker_loaded");
  const std::string env = "GF_MARKER_FILE=" + marker_file;
  const fs::path g = t / "g.json";
  write_json(g, {{"plugins", {"marker"}}, {"nodes", Json::array()}});
  // Not on the search path: an unknown plugin.
  Result r = cli(t / "work", "validate " + g.string(), env);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(g.string() + ":/plugins/0: unknown plugin `marker`"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(marker_file));
  // --plugin-file PATH: loaded up front, the graph names it by its short name.
  r = cli(t / "work", "validate " + g.string() + " --plugin-file " + kMarker, env);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out, g.string() + ": ok\n");
  EXPECT_TRUE(fs::exists(marker_file));
  fs::remove(marker_file);
  // --plugin-path DIR.
  r = cli(t / "work", "validate " + g.string() + " --plugin-path " + fs::path(kMarker).parent_path().string(),
          env);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(marker_file));
  // A --plugin-file that is not there says so and exits 1.
  r = cli(t / "work", "validate " + g.string() + " --plugin-file " + t.str("nope.so"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(r.out, "error: --plugin-file " + t.str("nope.so") + ": plugin file `" + t.str("nope.so") +
                       "` does not exist\n");
}

// ---------------------------------------------------------------------------------------------------------
// Output confinement

struct Escape {
  std::string name;
  Json out_dir;
  std::string why;             // the message after "`out_dir`: `<out_dir>` ", before the remedy
  fs::path written_with_flag;  // where --allow-write-anywhere puts frames.jsonl
};

std::vector<Escape> escapes(const TempTree& t) {
  const std::string folder = "the output folder " + t.str("out") + " (--out)";
  return {
      {"absolute", t.str("outside/abs"), "is an absolute path; outputs are written under " + folder,
       t / "outside/abs/frames.jsonl"},
      {"dotdot", "../outside/esc",
       "leaves " + folder + " through `..` (it names " + t.str("outside/esc") + ")",
       t / "outside/esc/frames.jsonl"},
      {"dotdot_inside_first", "a/../../outside/esc2",
       "leaves " + folder + " through `..` (it names " + t.str("outside/esc2") + ")",
       t / "outside/esc2/frames.jsonl"},
      {"symlink", "link/x",
       "leaves " + folder + " through the symbolic link " + t.str("out/link") + " -> " + t.str("outside") +
           " (it names " + t.str("outside/x") + ")",
       t / "outside/x/frames.jsonl"},
      {"symlink_deeper", "real/deep_link/y",
       "leaves " + folder + " through the symbolic link " + t.str("out/real/deep_link") + " -> " +
           t.str("outside") + " (it names " + t.str("outside/y") + ")",
       t / "outside/y/frames.jsonl"},
  };
}

void make_links(const TempTree& t) {
  fs::create_directories(t / "out/real");
  fs::create_directory_symlink(t / "outside", t / "out/link");
  fs::create_directory_symlink(t / "outside", t / "out/real/deep_link");
  fs::create_directory_symlink(t / "out/real", t / "out/inner_link");  // stays inside: allowed
}

TEST(GraphRules, EscapingOutDirsAreRefusedAtValidationAndCreateNothing) {
  TempTree t;
  make_links(t);
  for (const auto& e : escapes(t)) {
    SCOPED_TRACE(e.name);
    const fs::path g = t / ("g_" + e.name + ".json");
    write_json(g, sink_graph(e.out_dir));
    const std::string want = "error: " + g.string() + ":/nodes/0/params/out_dir: [node log] `out_dir`: `" +
                             e.out_dir.get<std::string>() + "` " + e.why + kRemedy + "\n";
    const auto before = snapshot(t.root);
    const Result v =
        cli(t / "work", "validate " + g.string() + " --out " + t.str("out") + " --plugin-path " + kPluginDir);
    EXPECT_EQ(v.code, 1);
    EXPECT_EQ(v.out, want);
    const Result r = cli(t / "work", run_args(g, t.str("out")));
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(r.out, want);
    EXPECT_EQ(snapshot(t.root), before) << "a refused graph created something";
    // The same through --set, reported at the --set argument (one case: the path is checked the same way).
    if (e.name == "dotdot") {
      const fs::path plain = t / "g_plain.json";
      write_json(plain, sink_graph(nullptr));
      const std::string set = "log.out_dir=" + e.out_dir.get<std::string>();
      const Result s = cli(t / "work", run_args(plain, t.str("out"), "--set " + set));
      EXPECT_EQ(s.code, 1);
      EXPECT_EQ(s.out, "error: " + plain.string() + ":--set " + set + ": [node log] `out_dir`: `" +
                           e.out_dir.get<std::string>() + "` " + e.why + kRemedy + "\n");
      fs::remove(plain);
    }
    // --allow-write-anywhere: the run writes where the graph says.
    const Result a = cli(t / "work", run_args(g, t.str("out"), "--allow-write-anywhere"));
    EXPECT_EQ(a.code, 0) << a.out;
    EXPECT_TRUE(fs::is_regular_file(e.written_with_flag)) << e.written_with_flag;
    const std::string lines = slurp(e.written_with_flag);
    EXPECT_GE(std::count(lines.begin(), lines.end(), '\n'), 1) << lines;
    const Result va = cli(t / "work", "validate " + g.string() + " --out " + t.str("out") +
                                          " --allow-write-anywhere --plugin-path " + kPluginDir);
    EXPECT_EQ(va.code, 0) << va.out;
  }
}

TEST(GraphRules, OutDirsInsideTheOutputFolderAreWrittenThere) {
  TempTree t;
  make_links(t);
  // Relative to --out, through `..` that stays inside, and through a link that stays inside.
  const std::vector<std::pair<std::string, fs::path>> ok = {
      {"frames", t / "out/frames/frames.jsonl"},
      {"a/../b", t / "out/b/frames.jsonl"},
      {"inner_link/z", t / "out/real/z/frames.jsonl"},
  };
  for (const auto& [dir, file] : ok) {
    SCOPED_TRACE(dir);
    const fs::path g = t / "g.json";
    write_json(g, sink_graph(dir));
    const auto outside = snapshot(t / "outside");
    const Result r = cli(t / "work", run_args(g, t.str("out")));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::is_regular_file(file)) << file;
    EXPECT_EQ(snapshot(t / "outside"), outside);
  }
  // Without out_dir the sink writes to OUT/<node id>; without --out, a given out_dir is relative to the
  // default output folder `out` in the working directory.
  write_json(t / "g.json", sink_graph(nullptr));
  EXPECT_EQ(cli(t / "work", run_args(t / "g.json", t.str("out2"))).code, 0);
  EXPECT_TRUE(fs::is_regular_file(t / "out2/log/frames.jsonl"));
  write_json(t / "g.json", sink_graph("mine"));
  const Result d = cli(t / "work", run_args(t / "g.json", ""));
  EXPECT_EQ(d.code, 0) << d.out;
  EXPECT_TRUE(fs::is_regular_file(t / "work/out/mine/frames.jsonl"));
  // ... and an escape from the default folder names it.
  write_json(t / "g.json", sink_graph("../../x"));
  const Result e = cli(t / "work", run_args(t / "g.json", ""));
  EXPECT_EQ(e.code, 1);
  EXPECT_EQ(e.out, "error: " + t.str("g.json") +
                       ":/nodes/0/params/out_dir: [node log] `out_dir`: `../../x` "
                       "leaves the output folder " +
                       t.str("work/out") + " (the default; set it with --out DIR) through `..` (it names " +
                       t.str("x") + ")" + kRemedy + "\n");
  EXPECT_FALSE(fs::exists(t / "x"));
}

// The output folder of a running graph is swapped for a link to a folder outside (atomically, between two
// frames): the sink refuses to write through it, the run stops with the node and the link, and nothing
// lands outside.
TEST(GraphRules, ALinkMadeDuringTheRunIsRefusedWhenTheFileIsOpened) {
  TempTree t;
  const fs::path g = t / "g.json";
  write_json(g, {{"name", "overlay"},
                 {"plugins", {"io"}},
                 {"inputs", {{"rgb", "rgb_image"}}},
                 {"nodes", Json::array({{{"id", "ov"},
                                         {"stage", "overlay_sink"},
                                         {"params", {{"out_dir", "ov"}}},
                                         {"in", {{"rgb", "rgb"}}}}})},
                 {"outputs", Json::object()}});
  const std::string cmd = "exec env -u GRASPFLOW_PLUGIN_PATH " + kBin + " run " + g.string() + " --stream " +
                          kWorld + " --set source.frames=1000000 -q --plugin-path " + kPluginDir + " --out " +
                          t.str("out") + " > " + t.str("run.log") + " 2>&1";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  auto wait_for = [&](auto done, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  };
  auto has_png = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(t / "out/ov", ec))
      if (e.path().extension() == ".png") return true;
    return false;
  };
  int status = 0;
  bool exited = false;
  const bool started = wait_for(has_png, 120);
  if (started) {
    fs::create_directory_symlink(t / "outside", t / "out/ov_link");
    ASSERT_EQ(
        renameat2(AT_FDCWD, t.str("out/ov").c_str(), AT_FDCWD, t.str("out/ov_link").c_str(), RENAME_EXCHANGE),
        0)
        << std::strerror(errno);
    exited = wait_for([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 120);
  }
  if (!exited) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(started) << "no overlay written within 120 s:\n" << slurp(t / "run.log");
  ASSERT_TRUE(exited) << "the run went on writing through the link:\n" << slurp(t / "run.log");
  const std::string log = slurp(t / "run.log");
  EXPECT_EQ(WEXITSTATUS(status), 1) << log;
  EXPECT_NE(log.find("error: node `ov` (stage overlay_sink) failed on frame t="), std::string::npos) << log;
  EXPECT_NE(log.find("`" + t.str("out/ov") +
                     "` is a symbolic link: a sink never writes through one (its folder was checked before "
                     "the run; the link appeared since)"),
            std::string::npos)
      << log;
  EXPECT_TRUE(snapshot(t / "outside").empty()) << "something was written through the link";
  EXPECT_TRUE(has_png() || fs::is_symlink(t / "out/ov"));
}

// tests/core/graphs_bad/outputs/: escaping out_dir files with their exact messages ({OUT} is the output
// folder, {GRAPH} the file); the corpus test of tests/core checks the others without an output folder.
TEST(GraphRules, OutputCorpus) {
  TempTree t;
  fs::create_directories(t / "out");
  fs::create_directory_symlink("/", t / "out/link");
  const fs::path dir = GF_SOURCE_DIR "/tests/core/graphs_bad/outputs";
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    ++files;
    SCOPED_TRACE(e.path().filename().string());
    const auto before = snapshot(t.root);
    const Result r = cli(t / "work", "validate " + e.path().string() + " --out " + t.str("out") +
                                         " --plugin-path " + kPluginDir);
    EXPECT_EQ(r.code, 1) << r.out;
    std::ifstream expect(fs::path(e.path()).replace_extension(".expect"));
    int lines = 0;
    for (std::string l; std::getline(expect, l);) {
      if (l.empty()) continue;
      ++lines;
      l = replace_all(replace_all(l, "{OUT}", t.str("out")), "{GRAPH}", e.path().string());
      EXPECT_NE(r.out.find(l), std::string::npos) << "missing: " << l << "\ngot:\n" << r.out;
    }
    EXPECT_GE(lines, 1);
    EXPECT_EQ(snapshot(t.root), before);
    EXPECT_EQ(cli(t / "work", "validate " + e.path().string() + " --out " + t.str("out") +
                                  " --allow-write-anywhere --plugin-path " + kPluginDir)
                  .code,
              0);
  }
  EXPECT_GE(files, 3);
}

// ---------------------------------------------------------------------------------------------------------
// Read paths

Json pcd_graph(const std::string& path) {
  return {{"name", "read"},
          {"plugins", {"io"}},
          {"nodes", Json::array({{{"id", "pcd"}, {"stage", "pcd_source"}, {"params", {{"path", path}}}}})},
          {"outputs", {{"points", "pcd.points"}}}};
}

TEST(GraphRules, ReadPathsAreRelativeToTheGraphFileAndReportedWithTheirPointer) {
  TempTree t;
  const fs::path g = t / "graphs/g.json";
  write_json(g, pcd_graph("../data/missing.pcd"));
  Result r = cli(t / "work", "validate " + g.string() + " --plugin-path " + kPluginDir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "error: " + g.string() + ":/nodes/0/params/path: [node pcd] param `path`: cannot read `" +
                       t.str("data/missing.pcd") +
                       "` (`../data/missing.pcd` relative to the graph file's folder " + t.str("graphs") +
                       "): no such file or folder\n");
  r = cli(t / "work", "run " + g.string() + " -q --plugin-path " + kPluginDir);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find(":/nodes/0/params/path: [node pcd] param `path`: cannot read"), std::string::npos);
  // A path through a file is not readable either.
  write_json(g, pcd_graph("g.json/x.pcd"));
  r = cli(t / "work", "validate " + g.string() + " --plugin-path " + kPluginDir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "error: " + g.string() + ":/nodes/0/params/path: [node pcd] param `path`: cannot read `" +
                       t.str("graphs/g.json/x.pcd") +
                       "` (`g.json/x.pcd` relative to the graph file's folder " + t.str("graphs") +
                       "): Not a directory\n");
  // A --set value is relative to the working directory, and reported at the --set argument.
  r = cli(t / "work", "validate " + g.string() + " --set pcd.path=nope.pcd --plugin-path " + kPluginDir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out,
            "error: " + g.string() +
                ":--set pcd.path=nope.pcd: [node pcd] param `path`: cannot read `nope.pcd`: no such file "
                "or folder\n");
  // The real PCL cloud, named relative to the graph file, from another working directory.
  const fs::path cloud = GF_SOURCE_DIR "/tests/data/pcl_table_scene_mug/table_scene_mug_stereo_textured.pcd";
  fs::create_directories(t / "data");
  fs::copy_file(cloud, t / "data/scene.pcd");
  write_json(g, pcd_graph("../data/scene.pcd"));
  r = cli(t / "work", "run " + g.string() + " -q --plugin-path " + kPluginDir);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  // The shipped tabletop graph names its cloud relative to itself: it runs from any working directory.
  r = cli(t / "work", std::string("run ") + GF_SOURCE_DIR "/graphs/tabletop_cylinder.json -q --plugin-path " +
                          kPluginDir);
  EXPECT_EQ(r.code, 0) << r.out;
  const Json line = Json::parse(r.out.substr(0, r.out.find('\n')));
  EXPECT_TRUE(line["outputs"]["cylinder"]["valid"].get<bool>()) << r.out.substr(0, 400);
}

}  // namespace
