// Fault injection: a stage that throws on pseudo-random frames (skip_frame: exact counts and the rest
// unchanged; stop: frame, node and stage named), a stage whose constructor throws (named at load, nothing
// run), and through the `graspflow run` program: a source that stalls (progress reported, interruptible),
// SIGINT and SIGTERM mid-run (130 / 143, outputs complete up to the last delivered frame), an --out folder
// that becomes unwritable mid-run (clear error, exit 1, nothing half-written). The test stages are in
// tests/core/plugins/testing.cpp; the stalls end on a file the test creates, so nothing here is timed.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "graspflow/core/graspflow.hpp"
#include "plugins/fault_rule.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int64_t kPeriod = 33'333'333;  // counter_source's default period_ns

struct Faults : ::testing::Test {
  gf::Registry registry;
  gf::PluginLoader loader{registry};
  void SetUp() override { loader.add_search_path(GF_TEST_PLUGIN_DIR); }
  gf::Graph make(const std::string& json) {
    std::vector<gf::Diagnostic> diags;
    gf::GraphSpec spec = gf::parse_graph(json, "faults.json", diags);
    gf::load_plugins(spec, loader, diags);
    gf::validate(spec, registry, diags);
    if (!diags.empty()) throw gf::ValidationError(diags);
    return gf::Graph::compile(spec, registry);
  }
};

std::string random_fault_graph(const char* policy, int count, double p, int seed) {
  return std::string(R"({"plugins": ["testing"], "on_error": ")") + policy + R"(",
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": )" +
         std::to_string(count) + R"(}},
              {"id": "faulty", "stage": "fail_random", "params": {"probability": )" +
         std::to_string(p) + R"(, "seed": )" + std::to_string(seed) + R"(}, "in": {"a": "src.value"}},
              {"id": "shift", "stage": "add", "params": {"k": 1000}, "in": {"a": "faulty.a"}},
              {"id": "total", "stage": "running_sum", "in": {"a": "shift.sum"}}],
    "outputs": {"v": "shift.sum", "total": "total.total"}})";
}

TEST_F(Faults, RandomFaultsUnderSkipFrameAreCountedExactlyAndTheRestIsUnchanged) {
  for (int seed : {1, 2, 3})
    for (int threads : {1, 2}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", threads " + std::to_string(threads));
      const int count = 2000;
      const double p = 0.07;
      std::vector<int64_t> expect;  // the values that survive, in order
      for (int64_t i = 0; i < count; ++i)
        if (!gf::testing::fault_hits(i, seed, p)) expect.push_back(i);
      ASSERT_GT(count - int(expect.size()), 50);  // the rule does pick frames

      gf::Graph g = make(random_fault_graph("skip_frame", count, p, seed));
      std::vector<int64_t> v, total;
      std::vector<int64_t> ts;
      gf::StreamOptions o;
      o.threads = threads;
      const gf::RunSummary sum = g.stream(o, [&](const gf::Frame& f) {
        v.push_back(f.output("v").get<int64_t>());
        total.push_back(f.output("total").get<int64_t>());
        ts.push_back(f.timestamp_ns);
      });
      EXPECT_EQ(sum.frames, uint64_t(count));
      EXPECT_EQ(sum.delivered, expect.size());
      uint64_t errors = 0;
      for (const auto& n : g.profiler().stats())
        if (n.node == "faulty") errors = n.dropped.count("error") ? n.dropped.at("error") : 0;
      EXPECT_EQ(errors, uint64_t(count) - expect.size());
      EXPECT_EQ(g.profiler().dropped_total(), uint64_t(count) - expect.size());
      ASSERT_EQ(v.size(), expect.size());
      int64_t running = 0;
      for (std::size_t k = 0; k < expect.size(); ++k) {
        running += expect[k] + 1000;
        ASSERT_EQ(v[k], expect[k] + 1000) << k;
        ASSERT_EQ(total[k], running) << k;  // the stateful node saw exactly the surviving frames, in order
        ASSERT_EQ(ts[k], 1'000'000'000 + expect[k] * kPeriod) << k;
      }
    }
}

TEST_F(Faults, RandomFaultUnderStopNamesTheFrameNodeAndStage) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    const int seed = 5;
    const double p = 0.02;
    int64_t first = -1;
    for (int64_t i = 0; i < 1000 && first < 0; ++i)
      if (gf::testing::fault_hits(i, seed, p)) first = i;
    ASSERT_GE(first, 1);
    gf::Graph g = make(random_fault_graph("stop", 1000, p, seed));
    std::vector<int64_t> v;
    gf::StreamOptions o;
    o.threads = threads;
    try {
      g.stream(o, [&](const gf::Frame& f) { v.push_back(f.output("v").get<int64_t>()); });
      FAIL() << "the fault did not stop the run";
    } catch (const gf::StageError& e) {
      EXPECT_EQ(e.node(), "faulty");
      EXPECT_EQ(e.stage(), "fail_random");
      const int64_t value = (e.timestamp_ns() - 1'000'000'000) / kPeriod;
      EXPECT_TRUE(gf::testing::fault_hits(value, seed, p)) << "reported a frame that did not fail: " << value;
      if (threads == 1) {
        EXPECT_EQ(value, first);
      }
      const std::string m = e.what();
      EXPECT_NE(m.find("faulty"), std::string::npos) << m;
      EXPECT_NE(m.find("fail_random"), std::string::npos) << m;
      EXPECT_NE(m.find("injected fault on value " + std::to_string(value)), std::string::npos) << m;
    }
    // Frames delivered before the stop are the ones before the failing frame, unchanged.
    for (std::size_t k = 0; k < v.size(); ++k) EXPECT_EQ(v[k], int64_t(k) + 1000);
    if (threads == 1) {
      EXPECT_EQ(int64_t(v.size()), first);
    }
  }
}

TEST_F(Faults, ConstructorThatThrowsIsNamedAtLoadAndNothingRuns) {
  const std::string json = R"({"plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "counter_source", "params": {"count": 10}},
              {"id": "camera_driver", "stage": "ctor_throws", "in": {"a": "src.value"}}],
    "outputs": {"a": "camera_driver.a"}})";
  try {
    make(json);
    FAIL() << "a stage that cannot start was accepted";
  } catch (const gf::ValidationError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    const auto& d = e.diagnostics()[0];
    EXPECT_EQ(d.node, "camera_driver");
    EXPECT_EQ(d.pointer, "/nodes/1");
    EXPECT_NE(d.message.find("ctor_throws"), std::string::npos) << d.message;
    EXPECT_NE(d.message.find("calibration file not found"), std::string::npos) << d.message;
  }
}

// ---- through the program ----

struct Proc {
  pid_t pid;
  std::string out, err;  // files
};

Proc spawn(const std::string& args, const fs::path& dir) {
  Proc p{0, (dir / "stdout").string(), (dir / "stderr").string()};
  const std::string cmd = "exec " + std::string(GF_CLI) + " " + args + " >" + p.out + " 2>" + p.err;
  p.pid = fork();
  if (p.pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return p;
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Waits for `cond` (a deadline only so that a broken run fails instead of hanging the suite).
template <class F>
bool eventually(F cond) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!cond()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// Is signal `sig` still pending for process `pid` (not yet delivered to its handler)? From the SigPnd and
// ShdPnd masks of /proc/PID/status. A test that releases a stalled source right after kill() must wait for
// the delivery first: on a loaded machine the source could otherwise finish the run before the handler
// has set the stop flag.
bool signal_pending(pid_t pid, int sig) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("SigPnd:", 0) == 0 || line.rfind("ShdPnd:", 0) == 0)
      if ((std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1ull) return true;
  return false;
}
void signal_and_wait_delivery(pid_t pid, int sig) {
  kill(pid, sig);
  eventually([&] { return !signal_pending(pid, sig); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the handler's store, after the dequeue
}

// Exit status, or -1 (and the process killed) when it does not end.
int wait_exit(pid_t pid) {
  int status = 0;
  if (!eventually([&] { return waitpid(pid, &status, WNOHANG) == pid; })) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
}

struct Cli : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("graspflow_faults_" + std::to_string(getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override {
    std::system(("chattr -R -i " + dir.string() + " 2>/dev/null; chmod -R u+w " + dir.string()).c_str());
    fs::remove_all(dir);
  }
  // stall_source (20 frames, stalls before frame 5 until `release` exists) -> add; on 2 threads.
  std::string stall_graph(int threads = 2) {
    const fs::path g = dir / "stall.json";
    std::ofstream(g) << R"({"plugins": ["testing"],
      "nodes": [{"id": "src", "stage": "stall_source",
                 "params": {"count": 20, "stall_at": 5, "release_file": ")" +
                            (dir / "release").string() + R"("}},
                {"id": "shift", "stage": "add", "params": {"k": 1000}, "in": {"a": "src.value"}}],
      "outputs": {"v": "shift.sum"}})";
    return "run " + g.string() + " --threads " + std::to_string(threads) +
           " --plugin-path " GF_TEST_PLUGIN_DIR;
  }
  bool stalled() const { return fs::exists(dir / "release.waiting"); }
  void release() const { std::ofstream(dir / "release") << "go\n"; }
  // outputs.jsonl: every line complete, frames 0..n-1 in order with v = frame + 1000.
  std::size_t check_outputs(const fs::path& out) const {
    std::istringstream in(slurp(out / "outputs.jsonl"));
    std::size_t n = 0;
    for (std::string line; std::getline(in, line); ++n) {
      const auto j = nlohmann::json::parse(line);
      EXPECT_EQ(j["frame"], n);
      EXPECT_EQ(j["outputs"]["v"], int64_t(n) + 1000);
    }
    return n;
  }
  void no_temporaries(const fs::path& out) const {
    for (const auto& e : fs::recursive_directory_iterator(out))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
};

TEST_F(Cli, StalledSourceReportsProgressAndCanBeInterrupted) {
  const fs::path out = dir / "out";
  Proc p = spawn(stall_graph() + " --out " + out.string(), dir);
  ASSERT_TRUE(eventually([&] { return stalled(); }));
  // While the source waits, the run says how far it got.
  ASSERT_TRUE(eventually([&] { return slurp(p.err).find("no new frame for") != std::string::npos; }))
      << slurp(p.err);
  EXPECT_NE(slurp(p.err).find("run: 5 frames delivered so far"), std::string::npos) << slurp(p.err);
  kill(p.pid, SIGINT);  // the source is never released
  EXPECT_EQ(wait_exit(p.pid), 130) << slurp(p.err);
  EXPECT_EQ(check_outputs(out), 5u);
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["delivered"], 5);
  EXPECT_EQ(summary["interrupted"], true);
  no_temporaries(out);
}

TEST_F(Cli, SigintAndSigtermMidRunExit130And143WithCompleteOutputs) {
  for (int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig);
    fs::remove(dir / "release");
    fs::remove(dir / "release.waiting");
    const fs::path out = dir / ("out" + std::to_string(sig));
    Proc p = spawn(stall_graph() + " --out " + out.string(), dir);
    ASSERT_TRUE(eventually([&] { return stalled(); }));
    signal_and_wait_delivery(p.pid, sig);
    release();  // the source goes on, sees the stop at its next frame
    EXPECT_EQ(wait_exit(p.pid), 128 + sig) << slurp(p.err);
    const std::size_t n = check_outputs(out);
    EXPECT_GE(n, 5u);   // everything before the signal
    EXPECT_LT(n, 20u);  // and the run did stop
    const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(summary["delivered"], n);
    EXPECT_EQ(summary["interrupted"], true);
    no_temporaries(out);
  }
  // Without --out the JSON Lines on stdout are complete too.
  fs::remove(dir / "release");
  fs::remove(dir / "release.waiting");
  Proc p = spawn(stall_graph(1), dir);
  ASSERT_TRUE(eventually([&] { return stalled(); }));
  signal_and_wait_delivery(p.pid, SIGTERM);
  release();
  EXPECT_EQ(wait_exit(p.pid), 143) << slurp(p.err);
  std::istringstream in(slurp(p.out));
  std::size_t n = 0;
  for (std::string line; std::getline(in, line); ++n) EXPECT_EQ(nlohmann::json::parse(line)["frame"], n);
  EXPECT_GE(n, 5u);
}

TEST_F(Cli, OutFolderThatBecomesUnwritableMidRunIsAClearErrorAndNothingHalfWritten) {
  const fs::path out = dir / "out";
  fs::create_directories(out);
  Proc p = spawn(stall_graph() + " --out " + out.string(), dir);
  ASSERT_TRUE(eventually([&] { return stalled(); }));
  // Mid-run, the folder becomes unwritable (root ignores permissions: make it immutable then).
  const std::string lock = geteuid() == 0 ? "chattr +i " + out.string() : "chmod a-w " + out.string();
  ASSERT_EQ(std::system(lock.c_str()), 0) << lock;
  release();
  EXPECT_EQ(wait_exit(p.pid), 1) << slurp(p.err);
  const std::string err = slurp(p.err);
  EXPECT_NE(err.find("error: cannot write `" + (out / "outputs.jsonl").string() + "`"), std::string::npos)
      << err;
  EXPECT_TRUE(fs::is_empty(out)) << "something was written";
}

TEST_F(Cli, ConstructorThatThrowsIsNamedAtLoadAndNothingRuns) {
  const fs::path g = dir / "ctor.json";
  std::ofstream(g) << R"({"plugins": ["testing"],
    "nodes": [{"id": "src", "stage": "stall_source", "params": {"count": 10, "stall_at": 0,
               "release_file": ")" +
                          (dir / "release").string() + R"("}},
              {"id": "camera_driver", "stage": "ctor_throws", "in": {"a": "src.value"}}],
    "outputs": {"a": "camera_driver.a"}})";
  const fs::path out = dir / "out";
  Proc p = spawn("run " + g.string() + " --out " + out.string() + " --plugin-path " GF_TEST_PLUGIN_DIR, dir);
  EXPECT_EQ(wait_exit(p.pid), 1);
  const std::string err = slurp(p.err);
  EXPECT_NE(err.find("[node camera_driver] stage ctor_throws could not start: calibration file not found"),
            std::string::npos)
      << err;
  EXPECT_FALSE(stalled()) << "the source ran";  // it would have stalled at its first frame
  EXPECT_EQ(slurp(p.out), "");
  EXPECT_FALSE(fs::exists(out / "outputs.jsonl"));
}

}  // namespace
