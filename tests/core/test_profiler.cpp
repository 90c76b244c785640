#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "graspflow/core/profiler.hpp"

using Clock = gf::Profiler::Clock;

TEST(Profiler, PercentilesByNearestRank) {
  std::vector<float> v;
  for (int i = 1; i <= 100; ++i) v.push_back(float(i));
  EXPECT_EQ(gf::percentile(v, 50), 50);
  EXPECT_EQ(gf::percentile(v, 90), 90);
  EXPECT_EQ(gf::percentile(v, 99), 99);
  EXPECT_EQ(gf::percentile(v, 100), 100);
  EXPECT_EQ(gf::percentile({}, 50), 0);
}

TEST(Profiler, StatsSharesAndDrops) {
  gf::Profiler p;
  p.reset({{"a", "add"}, {"b", "sink"}});
  auto t0 = Clock::now();
  for (int i = 1; i <= 100; ++i) p.record(0, t0, t0 + std::chrono::microseconds(i), i);
  p.record(1, t0, t0 + std::chrono::microseconds(5050), 0);
  p.count_drop(1, "unsynced");
  p.count_drop(1, "unsynced");
  auto st = p.stats();
  EXPECT_EQ(st[0].calls, 100u);
  EXPECT_NEAR(st[0].mean_us, 50.5, 1e-6);
  EXPECT_NEAR(st[0].p50_us, 50, 1e-6);
  EXPECT_NEAR(st[0].p99_us, 99, 1e-6);
  EXPECT_NEAR(st[0].max_us, 100, 1e-6);
  EXPECT_NEAR(st[0].share, 0.5, 1e-9);
  EXPECT_EQ(st[1].dropped.at("unsynced"), 2u);
  EXPECT_EQ(p.dropped_total(), 2u);
  std::string t = p.table();
  EXPECT_NE(t.find("a (add)"), std::string::npos);
  EXPECT_NE(t.find("unsynced 2"), std::string::npos);
}

// A long stream: the samples a node keeps stop at kMaxSamples (its memory is bounded, so a soak's resident
// memory stays flat), and the reservoir's percentiles stay those of all the calls: 100,000 latencies
// spread evenly over 0-999 us, p50 within 10 us of 500 and p99 within 4 us of 990.
TEST(Profiler, LongStreamsKeepABoundedReservoirWithTruePercentiles) {
  gf::Profiler p;
  p.reset({{"a", "add"}});
  const auto t0 = Clock::now();
  for (int i = 0; i < 100000; ++i) p.record(0, t0, t0 + std::chrono::microseconds((i * 7919) % 1000), i);
  const auto st = p.stats();
  EXPECT_EQ(st[0].calls, 100000u);
  EXPECT_EQ(st[0].samples, gf::Profiler::kMaxSamples);
  EXPECT_NEAR(st[0].p50_us, 500, 10);
  EXPECT_NEAR(st[0].p99_us, 990, 4);
  EXPECT_NEAR(st[0].max_us, 999, 1e-6);
  EXPECT_NEAR(st[0].mean_us, 499.5, 1e-6);  // mean and max count every call, not the reservoir
}

TEST(Profiler, TraceIsChromeTraceEventJson) {
  gf::Profiler p;
  p.reset({{"a", "add"}});
  p.enable_trace(true);
  auto t0 = Clock::now();
  p.record(0, t0, t0 + std::chrono::microseconds(10), 42);
  auto path = std::filesystem::temp_directory_path() / "gf_trace_test.json";
  p.write_trace(path.string());
  std::ifstream f(path);
  auto j = nlohmann::json::parse(f);
  ASSERT_TRUE(j["traceEvents"].is_array());
  const auto& e = j["traceEvents"].back();
  EXPECT_EQ(e["ph"], "X");
  EXPECT_EQ(e["name"], "a");
  EXPECT_NEAR(e["dur"].get<double>(), 10.0, 0.01);
  EXPECT_EQ(e["args"]["frame_ts_ns"], 42);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  std::filesystem::remove(path);
}
