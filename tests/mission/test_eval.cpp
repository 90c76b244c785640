// Short evaluations (10 trials) of both protocols with perfect and noisy odometry. The bounds are looser
// than the acceptance figures of issue 5 (measured over 50 trials by `graspflow eval`), so that a
// regression fails CI without the test depending on the last digit of a 10-trial mean.
#include <gtest/gtest.h>

#include "mission_env.hpp"

#include "graspflow/mission/eval.hpp"

using namespace gf::mission;

namespace {

using test_support::env;

nlohmann::json run(Protocol p, Odometry o) {
  EvalConfig cfg;
  cfg.protocol = p;
  cfg.odometry = o;
  cfg.trials = 10;
  cfg.seed = 11;
  EvalReport rep = run_eval(cfg, *env().per);
  std::cout << rep.table();
  return rep.to_json();
}

double mean(const nlohmann::json& j) {
  return j["mean"].is_null() ? 1e9 : j["mean"].get<double>();
}
double max(const nlohmann::json& j) {
  return j["max"].is_null() ? 1e9 : j["max"].get<double>();
}

}  // namespace

TEST(Eval, TopPerfect) {
  auto j = run(Protocol::Top, Odometry::Perfect);
  EXPECT_EQ(j["trials"], 10);
  for (const char* k : {"protocol", "trials", "odometry", "seed", "blob_center", "initial_centroid",
                        "grasp_centroid", "yaw_err_deg", "decisions", "grasp_success", "no_plan"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_FALSE(j.contains("latency_ms"));  // timing is in timing_json(): eval.json is the same bytes each run
  EXPECT_LE(mean(j["grasp_centroid"]["err2d_cm"]), 1.0);  // acceptance (50 trials): 0.5
  EXPECT_LE(mean(j["grasp_centroid"]["err3d_cm"]), 2.0);  // acceptance: 1.0
  EXPECT_LE(mean(j["yaw_err_deg"]), 0.3);                 // acceptance: 0.1
  EXPECT_LE(max(j["yaw_err_deg"]), 1.0);                  // acceptance: 0.3
  EXPECT_EQ(j["decisions"]["correct"], 10);
  EXPECT_EQ(j["grasp_success"]["ok"], j["grasp_success"]["total"]);
  EXPECT_EQ(j["collisions"], 0);
  // The grasp centroid (fitted axis) beats the visible-surface centroid, which sits ~2.5-3 cm off the axis.
  EXPECT_LT(mean(j["grasp_centroid"]["err3d_cm"]), mean(j["initial_centroid"]["err3d_cm"]));
}

TEST(Eval, SidePerfect) {
  auto j = run(Protocol::Side, Odometry::Perfect);
  EXPECT_TRUE(j.contains("edge_distance_err_cm"));
  EXPECT_LE(mean(j["grasp_centroid"]["err2d_cm"]), 0.5);  // acceptance: 0.2
  EXPECT_LE(mean(j["grasp_centroid"]["err3d_cm"]), 2.0);  // acceptance: 1.0
  EXPECT_LE(mean(j["yaw_err_deg"]), 2.0);                 // acceptance: 1.0
  EXPECT_LE(max(j["edge_distance_err_cm"]), 1.0);         // acceptance: 0.5
  EXPECT_EQ(j["decisions"]["correct"], 10);
  EXPECT_EQ(j["grasp_success"]["ok"], j["grasp_success"]["total"]);
  EXPECT_GT(j["grasp_success"]["total"].get<int>(), 0);   // the trial set holds feasible ones ...
  EXPECT_LT(j["grasp_success"]["total"].get<int>(), 10);  // ... and infeasible ones
  EXPECT_EQ(j["collisions"], 0);
}

TEST(Eval, TopNoisy) {
  auto j = run(Protocol::Top, Odometry::Noisy);
  EXPECT_NE(j["drone_model"].get<std::string>().find("noisy"), std::string::npos);
  EXPECT_LE(mean(j["grasp_centroid"]["err2d_cm"]), 3.0);  // acceptance: 1.5
  EXPECT_EQ(j["decisions"]["correct"], 10);
  EXPECT_EQ(j["grasp_success"]["ok"], j["grasp_success"]["total"]);
  EXPECT_EQ(j["collisions"], 0);
}

TEST(Eval, SideNoisy) {
  auto j = run(Protocol::Side, Odometry::Noisy);
  EXPECT_LE(mean(j["grasp_centroid"]["err2d_cm"]), 3.0);  // acceptance: 1.5
  EXPECT_GE(j["decisions"]["correct"].get<int>(), 9);
  EXPECT_EQ(j["grasp_success"]["ok"], j["grasp_success"]["total"]);
  EXPECT_EQ(j["collisions"], 0);
}
