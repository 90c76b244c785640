// The mission campaign (eval --protocol mission) on a handful of worlds: the figures are the sums of the
// per-world rows and of the worlds' truth, two jobs give the same bytes as one, a broken world file is a
// row with its error (the campaign goes on), and the truth helpers (grasp pose clearance, reason classes)
// give the numbers geometry says.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "graspflow/mission/campaign.hpp"
#include "graspflow/stages/sim/world_gen.hpp"

using namespace gf::mission;
namespace sim = gf::sim;

namespace {

CampaignConfig base(int trials, int jobs) {
  CampaignConfig cfg;
  cfg.trials = trials;
  cfg.seed = 5;
  cfg.jobs = jobs;
  cfg.graphs_dir = GF_SOURCE_DIR "/graphs";
  cfg.plugin_paths = {GF_BINARY_DIR "/plugins"};
  // Small rooms, so that a handful of missions takes seconds: at most one piece of furniture, two lying and
  // one standing cylinder, one distractor.
  cfg.ranges.room_x_m[0] = cfg.ranges.room_y_m[0] = 1.8;
  cfg.ranges.room_x_m[1] = cfg.ranges.room_y_m[1] = 2.2;
  cfg.ranges.furniture[1] = 1;
  cfg.ranges.lying[1] = 2;
  cfg.ranges.standing_on_support[1] = 1;
  cfg.ranges.distractors[1] = 1;
  cfg.ranges.floor_standing_probability = 0;
  return cfg;
}

// The campaign everyone here looks at: 3 generated worlds, perfect odometry, flown once with 1 job.
const CampaignReport& one_job() {
  static const CampaignReport r = run_campaign(base(3, 1));
  return r;
}

}  // namespace

TEST(EvalCampaign, FiguresAreTheSumsOfTheRowsAndOfTheTruth) {
  const CampaignReport& rep = one_job();
  std::cout << rep.table();
  const nlohmann::json j = rep.to_json();
  ASSERT_EQ(rep.trials.size(), 3u);
  int graspable = 0, grasped = 0, false_grasps = 0, collisions = 0, revisits = 0, unfinished = 0, refused = 0,
      missed = 0;
  double flight_max = 0;
  for (std::size_t k = 0; k < rep.trials.size(); ++k) {
    const CampaignTrial& t = rep.trials[k];
    EXPECT_EQ(t.trial, int(k));
    // The rows hold every object of the world, with the truth computed from the world itself.
    const sim::World w = sim::generate_world(5, int(k), base(1, 1).ranges);
    EXPECT_EQ(t.world, w.file);
    ASSERT_GE(t.objects.size(), w.objects.size());
    int world_graspable = 0;
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      EXPECT_EQ(t.objects[i].id, w.objects[i].id);
      const std::string truth = truth_decision(w, w.objects[i], 0.15);
      EXPECT_EQ(t.objects[i].truth_decision, truth);
      world_graspable += truth != "none";
    }
    EXPECT_EQ(t.graspable, world_graspable);
    for (const auto& r : t.objects) {
      if (r.truth_decision != "none") {
        ++graspable;
        grasped += r.grasped;
        if (!r.grasped) (r.processed ? refused : missed)++;
      } else {
        false_grasps += r.attempted;
        EXPECT_FALSE(r.grasped) << r.id;  // the judge never calls a distractor grasped
      }
    }
    collisions += t.collisions;
    revisits += t.revisits;
    unfinished += !t.error.empty();
    flight_max = std::max(flight_max, t.flight_time_s);
  }
  EXPECT_GT(graspable, 0);  // the worlds of seed 5 hold something to grasp
  EXPECT_EQ(j["worlds"], 3);
  EXPECT_EQ(j["graspable"], graspable);
  EXPECT_EQ(j["grasped"], grasped);
  EXPECT_EQ(j["false_grasps"], false_grasps);
  EXPECT_EQ(j["refused_graspable"], refused);
  EXPECT_EQ(j["missed_graspable"], missed);
  EXPECT_EQ(j["collisions"], collisions);
  EXPECT_EQ(j["revisits"], revisits);
  EXPECT_EQ(j["unfinished"], unfinished);
  EXPECT_DOUBLE_EQ(j["flight_time_s"]["max"].get<double>(), flight_max);
  int tallied = 0;
  for (const auto& e : j["refusal_reasons"]) tallied += e["count"].get<int>();
  EXPECT_EQ(tallied, refused);
  // trials.csv: a header and a line per world and object.
  std::size_t lines = 0, objects = 0;
  for (char c : rep.csv()) lines += c == '\n';
  for (const auto& t : rep.trials) objects += std::max<std::size_t>(1, t.objects.size());
  EXPECT_EQ(lines, 1 + objects);
}

TEST(EvalCampaign, TwoJobsGiveTheSameBytesAsOne) {
  const CampaignReport& one = one_job();
  CampaignConfig cfg = base(3, 2);
  std::vector<int> seen;
  cfg.progress = [&](int done, int total, double) {
    EXPECT_EQ(total, 3);
    seen.push_back(done);
  };
  const CampaignReport two = run_campaign(cfg);
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(two.to_json().dump(2), one.to_json().dump(2));
  EXPECT_EQ(two.csv(), one.csv());
  EXPECT_EQ(two.timing_json()["jobs"], 2);
  EXPECT_EQ(one.timing_json()["jobs"], 1);
}

TEST(EvalCampaign, ABrokenWorldFileIsARowWithItsError) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("gf_campaign_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // An empty room (quick to fly) and a file that is not JSON.
  sim::World empty;
  empty.drone.scan_area = {-0.5, -0.5, 0.5, 0.5};
  std::ofstream(dir / "a_empty.json") << sim::world_json(empty).dump(2);
  std::ofstream(dir / "b_broken.json") << "{ \"shelves\": [ {\"center\": [1, 2, 0.4] ";
  std::ofstream(dir / "c_bad_key.json") << R"({"floor": {"colour": [1, 2, 3]}})";
  CampaignConfig cfg = base(0, 1);
  cfg.world_files = {(dir / "a_empty.json").string(), (dir / "b_broken.json").string(),
                     (dir / "c_bad_key.json").string()};
  const CampaignReport rep = run_campaign(cfg);
  ASSERT_EQ(rep.trials.size(), 3u);
  EXPECT_EQ(rep.trials[0].error, "");
  EXPECT_NE(rep.trials[1].error.find("b_broken.json"), std::string::npos) << rep.trials[1].error;
  EXPECT_NE(rep.trials[1].error.find("not valid JSON"), std::string::npos) << rep.trials[1].error;
  EXPECT_NE(rep.trials[2].error.find("/floor/colour: unknown key"), std::string::npos) << rep.trials[2].error;
  const nlohmann::json j = rep.to_json();
  EXPECT_EQ(j["worlds"], 3);
  EXPECT_EQ(j["unfinished"], 2);
  EXPECT_EQ(j["failed_worlds"].size(), 2u);
  EXPECT_NE(rep.csv().find("not valid JSON"), std::string::npos);
  fs::remove_all(dir);
}

TEST(EvalCampaign, GraspPoseClearanceIsTheBodyBoxDistance) {
  DroneModel m;       // body half extents 0.35 x 0.35 x 0.08, gripper 0.35 below the body
  m.arm_reach_m = 0;  // the body centred on the grasp point (the arm's reach: the next test)
  sim::World w;
  sim::Shelf s;
  s.center = {0, 0, 0.4};
  s.size = {1.0, 0.4, 0.8};  // sides at x = +-0.5, y = +-0.2
  w.shelves = {s};
  sim::Object o;
  o.id = "c";
  o.position = {0.5 + 0.6, 0, 0.04};  // lying 0.6 m out from the +x side, along y: the body's side faces it
  o.yaw_deg = 90;
  EXPECT_NEAR(grasp_pose_clearance(w, o, m, 0.15), 0.6 - 0.35, 1e-9);
  o.yaw_deg = 45;  // the body's corner (0.49 m from its centre) points at the shelf
  EXPECT_NEAR(grasp_pose_clearance(w, o, m, 0.15), 0.6 - 0.35 * std::sqrt(2.0), 1e-9);
  o.position.x() = 0.5 + 0.3;  // 0.3 m out: the body overlaps the shelf
  EXPECT_EQ(grasp_pose_clearance(w, o, m, 0.15), 0.0);
  // Standing 0.10 m in from the +x edge: the body (0.08 m thick along the heading) hangs 0.35 m outside the
  // object, so its face is 0.35 - 0.10 - 0.08 = 0.17 m from the shelf's side.
  o.standing = true;
  o.position = {0.4, 0.0, 0.9};
  EXPECT_NEAR(grasp_pose_clearance(w, o, m, 0.15), 0.17, 1e-9);
  o.position = {0.0, 0.0, 0.9};  // 0.2 m from the nearest edge: no grasp pose (truth none)
  EXPECT_EQ(grasp_pose_clearance(w, o, m, 0.15), -1);
}

// The delta arm's sideways reach stands the body off: the best pose within the planned reach (all of the
// arm's 0.15 m with perfect odometry, 0.05 m with noisy), in steps of the mission's rings.
TEST(EvalCampaign, GraspPoseClearanceTakesTheBestPoseWithinTheArmsReach) {
  DroneModel m;
  ASSERT_DOUBLE_EQ(m.planned_reach_m(), 0.15);
  DroneModel noisy = m;
  noisy.odometry = Odometry::Noisy;
  EXPECT_NEAR(noisy.planned_reach_m(), 0.15 - 0.07 - 3 * 0.01, 1e-12);
  m.arm_reach_m = 0;
  sim::World w;
  sim::Shelf s;
  s.center = {0, 0, 0.4};
  s.size = {1.0, 0.4, 0.8};  // sides at x = +-0.5
  w.shelves = {s};
  sim::Object o;
  o.id = "c";
  o.position = {0.5 + 0.3, 0, 0.04};  // 0.3 m out: the centred body overlaps the shelf
  o.yaw_deg = 90;
  EXPECT_EQ(grasp_pose_clearance(w, o, m, 0.15), 0.0);
  m.arm_reach_m = 0.15;
  EXPECT_NEAR(grasp_pose_clearance(w, o, m, 0.15), 0.3 + 0.15 - 0.35, 1e-9);      // stood off along +x
  EXPECT_NEAR(grasp_pose_clearance(w, o, noisy, 0.15), 0.3 + 0.05 - 0.35, 1e-9);  // just touching
  o.yaw_deg = 45;  // the corner points at the shelf, and a ring direction (135 deg in the body) at +x
  o.position.x() = 0.5 + 0.6;
  EXPECT_NEAR(grasp_pose_clearance(w, o, m, 0.15), 0.6 + 0.15 - 0.35 * std::sqrt(2.0), 1e-9);
  // Standing 0.10 m in from the +x edge, rolled: up, down or along the edge leaves the gap to the shelf's
  // side as it is (the body reaches below the shelf's top either way).
  o.standing = true;
  o.position = {0.4, 0.0, 0.9};
  EXPECT_NEAR(grasp_pose_clearance(w, o, m, 0.15), 0.17, 1e-9);
}

TEST(EvalCampaign, ReasonClassesReplaceNumbers) {
  EXPECT_EQ(reason_class("no safe approach: clearance 0.04 m < 0.10 m"),
            "no safe approach: clearance # m < # m");
  EXPECT_EQ(reason_class("edge distance 0.213 m > d_max 0.15 m (after 2 retries)"),
            "edge distance # m > d_max # m (after # retries)");
  EXPECT_EQ(reason_class("offset -1.5 cm"), "offset # cm");
  EXPECT_EQ(reason_class("no blob"), "no blob");
}
