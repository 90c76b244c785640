// The state machine in closed loop on small worlds: the transitions of both branches and of a
// non-graspable object, memory (no revisits), bounded retries, a mission that finds nothing, and the
// command line's usage errors and world rejection.
#include <gtest/gtest.h>

#include "mission_env.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string_view>
#include <tuple>

#include "graspflow/mission/mission.hpp"
#include "graspflow/stages/sim/world.hpp"
#include "graspflow/stages/sim/world_gen.hpp"
#include "red_window.hpp"

using namespace gf::mission;

namespace {

using test_support::env;

gf::sim::Object cylinder(const std::string& id, Eigen::Vector3d p, bool standing, double yaw_deg = 0) {
  gf::sim::Object o;
  o.id = id;
  o.position = p;
  o.standing = standing;
  o.yaw_deg = yaw_deg;
  return o;
}

// A piece of furniture: a box of `size` centred at `center`, of the default colour.
gf::sim::Shelf shelf(const Eigen::Vector3d& center, const Eigen::Vector3d& size) {
  gf::sim::Shelf s;
  s.center = center;
  s.size = size;
  return s;
}

// An empty world named `file` in reports, with Kinect depth noise.
gf::sim::World kinect_world(const std::string& file) {
  gf::sim::World w;
  w.file = file;
  w.camera.depth_noise = gf::sim::DepthNoise::Kinect;
  return w;
}

// One lying cylinder, a shelf with a cylinder near its edge and one in its middle, a blue box.
gf::sim::World small_world() {
  gf::sim::World w;
  w.file = "<small world>";
  w.shelves.push_back(shelf({1.9, 0.2, 0.4}, {0.5, 1.2, 0.8}));
  w.objects.push_back(cylinder("lying", {0.6, 0.3, 0.04}, false, 35));
  w.objects.push_back(cylinder("edge", {1.70, -0.1, 0.9}, true));   // 0.05 m from the front edge
  w.objects.push_back(cylinder("middle", {1.90, 0.5, 0.9}, true));  // 0.25 m from every edge
  gf::sim::Object box;
  box.id = "blue";
  box.shape = gf::sim::Shape::Box;
  box.color = {30, 60, 200};
  box.position = {0.6, -0.4, 0.05};
  box.size = {0.12, 0.12, 0.10};
  w.objects.push_back(box);
  w.drone.start = {0, 0, 0};
  w.drone.scan_altitude_m = 1.8;
  w.drone.scan_area = {0.3, -0.6, 2.2, 0.8};
  return w;
}

// A transition line of the mission log, "...] FROM   -> TO   why": its states and why. (Parsed by hand:
// GCC 12's <regex> warns -Wmaybe-uninitialized inside libstdc++ in the sanitizer builds.)
struct Transition {
  std::string from, to, why;
};
std::optional<Transition> transition(const std::string& l) {
  auto state = [&](std::size_t& i) {
    const std::size_t b = i;
    while (i < l.size() && (std::isupper(static_cast<unsigned char>(l[i])) || l[i] == '_')) ++i;
    return l.substr(b, i - b);
  };
  auto spaces = [&](std::size_t& i) {
    const std::size_t b = i;
    while (i < l.size() && l[i] == ' ') ++i;
    return i > b;
  };
  for (std::size_t at = l.find("] "); at != std::string::npos; at = l.find("] ", at + 1)) {
    std::size_t i = at + 2;
    Transition t;
    t.from = state(i);
    if (t.from.empty() || !spaces(i) || l.compare(i, 3, "-> ") != 0) continue;
    i += 3;
    t.to = state(i);
    if (t.to.empty() || !spaces(i)) continue;
    t.why = l.substr(i);
    return t;
  }
  return std::nullopt;
}

int count(const std::vector<std::string>& log, const std::string& from, const std::string& to) {
  return int(std::count_if(log.begin(), log.end(), [&](const std::string& l) {
    const auto t = transition(l);
    return t && t->from == from && t->to == to;
  }));
}

// Whether some line of the log holds `text`.
bool logged(const MissionReport& r, const std::string& text) {
  return std::any_of(r.log.begin(), r.log.end(),
                     [&](const std::string& l) { return l.find(text) != std::string::npos; });
}

int grasped_count(const MissionReport& r) {
  return int(
      std::count_if(r.objects.begin(), r.objects.end(), [](const ObjectReport& o) { return o.grasped; }));
}

const ObjectReport* find(const MissionReport& r, const std::string& id) {
  for (const auto& o : r.objects)
    if (o.id == id) return &o;
  return nullptr;
}

}  // namespace

TEST(MissionStateMachine, BothBranchesOnASmallWorld) {
  MissionConfig cfg;
  cfg.seed = 3;
  MissionReport r = Mission(small_world(), cfg, *env().per).run();
  for (const auto& l : r.log) std::cout << l << "\n";
  EXPECT_EQ(count(r.log, "TAKE_OFF", "SCAN"), 1);
  EXPECT_EQ(count(r.log, "CLASSIFY", "TOP_ALIGN"), 1);
  EXPECT_EQ(count(r.log, "TOP_PLAN", "GRASP"), 1);
  EXPECT_EQ(count(r.log, "CLASSIFY", "SIDE_EDGE"), 2);
  EXPECT_EQ(count(r.log, "SIDE_EDGE", "SIDE_APPROACH"), 1);
  for (auto [a, b] : {std::pair{"SIDE_APPROACH", "SIDE_CLIMB"},
                      {"SIDE_CLIMB", "SIDE_ROLL"},
                      {"SIDE_ROLL", "SIDE_FACE"},
                      {"SIDE_FACE", "SIDE_DESCEND"},
                      {"SIDE_DESCEND", "SIDE_PLAN"},
                      {"SIDE_PLAN", "GRASP"}})
    EXPECT_EQ(count(r.log, a, b), 1) << a << " -> " << b;
  EXPECT_EQ(count(r.log, "SIDE_EDGE", "NOT_GRASPABLE"), 1);
  EXPECT_EQ(count(r.log, "RETURN", "LAND"), 1);
  EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
  // Every transition says why.
  for (const auto& l : r.log) {
    const auto t = transition(l);
    if (t) {
      EXPECT_FALSE(t->why.empty()) << l;
    }
  }
  EXPECT_EQ(r.graspable, 2);
  EXPECT_EQ(r.grasped, 2);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_EQ(r.revisits, 0);
  ASSERT_NE(find(r, "lying"), nullptr);
  EXPECT_EQ(find(r, "lying")->decision, "top");
  EXPECT_TRUE(find(r, "lying")->grasped);
  ASSERT_NE(find(r, "edge"), nullptr);
  EXPECT_EQ(find(r, "edge")->decision, "side");
  EXPECT_TRUE(find(r, "edge")->grasped);
  ASSERT_NE(find(r, "middle"), nullptr);
  EXPECT_EQ(find(r, "middle")->decision, "none");
  EXPECT_NE(find(r, "middle")->reason.find("d_max"), std::string::npos) << find(r, "middle")->reason;
  EXPECT_EQ(find(r, "blue"), nullptr);  // the distractor is never processed
  // The grasp points: cylinder axis centres, well within the gripper margin.
  for (const char* id : {"lying", "edge"}) {
    const auto* o = find(r, id);
    EXPECT_LT((o->grasp_point - o->truth).norm(), 0.02) << id;
  }
  nlohmann::json j = r.to_json();
  for (const char* k : {"graspable", "grasped", "collisions", "revisits", "flight_time_s", "objects"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const auto& o : j["objects"])
    for (const char* k : {"id", "decision", "grasped", "grasp_err2d_cm", "grasp_err3d_cm"})
      EXPECT_TRUE(o.contains(k)) << k;
}

TEST(MissionStateMachine, NothingToFindFliesTheWholeScanAndLands) {
  gf::sim::World w = small_world();
  w.objects.erase(w.objects.begin(), w.objects.begin() + 3);  // only the blue box is left
  MissionConfig cfg;
  MissionReport r = Mission(w, cfg, *env().per).run();
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(count(r.log, "SCAN", "DETECT"), r.windows);
  EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
  EXPECT_TRUE(logged(r, "found nothing"));
}

TEST(MissionStateMachine, RefusedStepsAreRetriedABoundedNumberOfTimes) {
  // A red box lying on the floor: it is red, but no cylinder fits it; every retry refuses.
  gf::sim::World w = small_world();
  w.objects.clear();
  gf::sim::Object box;
  box.id = "red_box";
  box.shape = gf::sim::Shape::Box;
  box.color = {200, 30, 30};
  box.position = {0.8, 0.1, 0.05};
  box.size = {0.20, 0.10, 0.10};
  w.objects.push_back(box);
  MissionConfig cfg;
  cfg.max_retries = 2;
  MissionReport r = Mission(w, cfg, *env().per).run();
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_EQ(r.objects[0].decision, "none");
  EXPECT_FALSE(r.objects[0].grasped);
  EXPECT_EQ(r.objects[0].retries, 2);
  EXPECT_NE(r.objects[0].reason.find("after 2 retries"), std::string::npos) << r.objects[0].reason;
  EXPECT_EQ(r.revisits, 0);  // remembered: not processed again from the other windows
}

// The issue's endless loop: a standing cylinder in the middle of a large shelf is refused (its edge is far
// beyond d_max) and seen again from every window that follows. It is processed once, and never approached
// again, with noisy odometry too.
TEST(MissionMemory, ARefusedObjectIsNeverApproachedAgain) {
  gf::sim::World w = kinect_world("<large shelf>");
  w.shelves.push_back(shelf({1.4, 0.3, 0.4}, {1.6, 1.2, 0.8}));
  w.objects.push_back(cylinder("middle", {1.3, 0.35, 0.9}, true));  // 0.55 m from the nearest edge
  w.objects.push_back(cylinder("lying", {0.3, -0.6, 0.04}, false, 20));
  w.drone.start = {0, 0, 0};
  w.drone.scan_altitude_m = 1.9;
  w.drone.scan_area = {0.2, -0.8, 2.4, 1.2};
  for (Odometry odo : {Odometry::Perfect, Odometry::Noisy}) {
    MissionConfig cfg;
    cfg.drone.odometry = odo;
    cfg.seed = 5;
    MissionReport r = Mission(w, cfg, *env().per).run();
    ASSERT_GT(r.windows, 3) << "the object must be in view from several windows";
    int middle = 0;
    for (const auto& o : r.objects) middle += o.id == "middle";
    EXPECT_EQ(middle, 1) << to_string(odo);
    ASSERT_NE(find(r, "middle"), nullptr);
    EXPECT_NE(find(r, "middle")->reason.find("d_max"), std::string::npos) << find(r, "middle")->reason;
    EXPECT_EQ(r.revisits, 0) << to_string(odo);
    EXPECT_EQ(count(r.log, "DETECT", "APPROACH"), int(r.objects.size())) << to_string(odo);
    // Seen again from later windows, and known there.
    EXPECT_TRUE(logged(r, "all of objects processed before")) << to_string(odo);
    EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
  }
}

// The shipped graphs without the support cut: a copy of graphs/ whose support_cut finds no support (no
// flat surface spans 100 m), loaded once.
static Perception& perception_without_support_cut() {
  static std::unique_ptr<Perception> per = [] {
    const std::filesystem::path dir =
        std::filesystem::path(::testing::TempDir()) / "graphs_without_support_cut";
    std::filesystem::remove_all(dir);
    std::filesystem::copy(GF_SOURCE_DIR "/graphs", dir);
    std::string red;
    {
      std::ifstream in(dir / "detect_red.json");
      red.assign(std::istreambuf_iterator<char>(in), {});
    }
    const std::string key = "\"max_object_m\": 0.3";
    if (red.find(key) == std::string::npos) throw std::runtime_error("detect_red.json has no " + key);
    red.replace(red.find(key), key.size(), "\"max_object_m\": 100");
    std::ofstream(dir / "detect_red.json") << red;
    return std::make_unique<Perception>(env().loader, dir.string());
  }();
  return *per;
}

// A room with one table of `color` (a box of `size` centred at `center`), scanned from 1.6 m over
// [0.2, -1.0] - [2.4, 1.4] from the origin.
static gf::sim::World table_room(const char* file, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                                 const gf::sim::Color& color) {
  gf::sim::World w = kinect_world(file);
  w.shelves.push_back(shelf(center, size));
  w.shelves.back().color = color;
  w.drone.start = {0, 0, 0};
  w.drone.scan_altitude_m = 1.6;
  w.drone.scan_area = {0.2, -1.0, 2.4, 1.4};
  return w;
}

// A table whose brown falls inside detect_red's window (RGB 129, 86, 66: hue 9.5 of 180, saturation 125,
// inside [170, 10] x [120, 255]; world 12 of seed 20261224, where this was found, has such a table with a
// red box on it) is a red region wider than any object. Before max_region_m, every scan window that saw
// part of it opened a new track somewhere on its top, cut differently by the image border each time: the
// box on it was processed 4 times (3 revisits, 55 s of flight). Now such a region is never a candidate,
// the log says why, and the red cylinder on the floor is grasped. The shipped graphs take this table's
// flat faces out of the mask before (support_cut, ACanOnAReddishTableIsFound): max_region_m is tested here
// without that cut, as it stands for a red surface that is not flat.
TEST(MissionMemory, AReddishTableIsNotAnObject) {
  gf::sim::World w = table_room("<reddish table>", {1.4, 0.4, 0.225}, {0.95, 1.15, 0.45}, {129, 86, 66});
  gf::sim::Object box;
  box.id = "box";
  box.shape = gf::sim::Shape::Box;
  box.color = {201, 28, 20};
  box.size = {0.07, 0.12, 0.17};
  box.position = {1.3, 0.2, 0.45 + 0.085};
  w.objects.push_back(box);
  w.objects.push_back(cylinder("lying", {0.4, -0.7, 0.04}, false, 30));
  for (double max_region : {0.0, 0.45}) {
    MissionConfig cfg;
    cfg.seed = 3;
    cfg.max_region_m = max_region;
    MissionReport r = Mission(w, cfg, perception_without_support_cut()).run();
    SCOPED_TRACE(max_region);
    EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
    EXPECT_EQ(r.collisions, 0);
    const ObjectReport* can = find(r, "lying");
    ASSERT_NE(can, nullptr);
    EXPECT_TRUE(can->grasped) << can->reason;
    const bool said = logged(r, "wider than any object");
    if (max_region > 0) {
      EXPECT_EQ(r.revisits, 0);
      EXPECT_TRUE(said);
    } else {
      EXPECT_FALSE(said);
      std::printf("every blob a candidate: %d objects processed, %d revisits, %.0f s\n",
                  int(r.objects.size()), r.revisits, r.flight_time_s);
    }
  }
  // With the cut (the shipped graphs) the table's faces are out of the mask: no revisit without
  // max_region_m either.
  {
    MissionConfig cfg;
    cfg.seed = 3;
    cfg.max_region_m = 0;
    const MissionReport r = Mission(w, cfg, *env().per).run();
    EXPECT_EQ(r.revisits, 0);
    EXPECT_EQ(r.collisions, 0);
    ASSERT_NE(find(r, "lying"), nullptr);
    EXPECT_TRUE(find(r, "lying")->grasped) << find(r, "lying")->reason;
  }
  // Where it was found (3 revisits), and world 25 of seed 4711, whose reddish table seen from the first
  // scan window is narrower than max_region_m, cut by the border: its track moved with the closer views,
  // and the window's next look opened a new one (1 revisit) until the track kept its detections
  // (ATrackHoldsWhatIsSeenWhereItWasOnceSeen).
  for (const auto& [seed, k] : {std::pair<uint64_t, int>{20261224, 12}, {4711, 25}}) {
    const gf::sim::World found = gf::sim::generate_world(seed, k);
    const MissionReport r = Mission(found, MissionConfig{}, *env().per).run();
    EXPECT_EQ(r.revisits, 0) << found.file;
    EXPECT_EQ(r.collisions, 0) << found.file;
  }
}

// The grasp planned must not be on an object processed before. World 71 of seed 606 (noisy odometry, the
// campaign's mission seed), a campaign seed first flown in session 19: a can standing 0.18 m behind one
// grasped before, on the same shelf. Approached from the side, the forward view fits the can grasped
// before, in front of it, and that point lies inside the gate of the track being processed (a track holds
// every place it was seen, and one of its scan views had taken the neighbour's blob). It was grasped
// again: 1 revisit. Now the plan is refused when the memory associates its point with a track processed
// before (as CLASSIFY does with the centroid), and the can behind is marked not graspable.
// World k of a campaign's seed flown as the campaign flies it (its mission seed), expecting no revisit
// and no collision.
MissionReport fly_campaign_world(uint64_t seed, int k, bool noisy) {
  const gf::sim::World w = gf::sim::generate_world(seed, k);
  MissionConfig cfg;
  cfg.drone.odometry = noisy ? Odometry::Noisy : Odometry::Perfect;
  cfg.seed = seed * 100003ull + uint64_t(k);
  MissionReport r = Mission(w, cfg, *env().per).run();
  EXPECT_EQ(r.revisits, 0) << w.file;
  EXPECT_EQ(r.collisions, 0) << w.file;
  return r;
}

TEST(MissionMemory, AGraspIsNeverPlannedOnAnObjectProcessedBefore) {
  const MissionReport r = fly_campaign_world(606, 71, true);
  EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
  EXPECT_TRUE(logged(r, "grasped before: an object processed before"));
  EXPECT_EQ(grasped_count(r), 4);
  // And the two worlds of ObjectMemory.OneToOneTheDetectionNearerWhereTheTrackWasSeenKeepsIt, flown: world
  // 17 of seed 1225 (perfect) and world 13 of seed 2718 (noisy), 1 revisit each under the earlier rankings.
  for (const auto& [seed, k, noisy] : {std::tuple<uint64_t, int, bool>{1225, 17, false}, {2718, 13, true}})
    fly_campaign_world(seed, k, noisy);
}

// A detection lies on its blob. Worlds 99 and 181 of seed 24101 (perfect odometry), first flown in session
// 24: seen from a scan window, red seen past a shelf (in world 99 a can lying on the floor) made two parts,
// merged into one blob whose centre lay between them, on the shelf top. Read there, the detection opened
// a new track 0.2-0.25 m from the can standing on that shelf (processed before); the approach found only
// objects processed before and refused: 1 revisit each. back_project now reads a blob's depth on its own
// pixels (BackProject.ThePointOfABlobIsOnItsOwnPixels).
TEST(MissionMemory, ADetectionIsReadOnItsBlobNotOnWhatIsBetweenItsParts) {
  for (int k : {99, 181}) {
    const MissionReport r = fly_campaign_world(24101, k, false);
    EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
    EXPECT_EQ(grasped_count(r), k == 99 ? 3 : 5) << "world " << k;
  }
}

// Two blobs of one image with only something nearer between them are parts of one object. World 8 of seed
// 23101 (perfect odometry), first flown in session 23: from a scan window, a can lying behind a shelf's
// edge showed as two blobs, the shelf top between them. Both lay inside the gate of the can's track
// (grasped before), but the blobs of one image are associated one to one, so the second opened a track,
// which was approached and refused as the can processed before: 1 revisit. Now it is the same object, and
// the can lying 0.25 m from it, with the floor between them in the image, stays an object of its own.
TEST(MissionMemory, TwoPartsOfOneCanSeenPastAShelfAreOneObject) {
  const MissionReport r = fly_campaign_world(23101, 8, false);
  EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
  EXPECT_TRUE(logged(r, "the part of another's object seen past something nearer"));
  EXPECT_EQ(grasped_count(r), 6);
}

// A plan fitted on another object seen before is that object's, not the one being processed, whatever
// that other object's status. World 18 of seed 21401 (noisy odometry, the campaign's mission seed), first
// flown in session 21: `middle_0` stands on a shelf behind `edge_1` (grasped before) as seen from its
// approach pose, and `edge_0` stands 0.19 m beside it. The forward view's centroid nearest the target was
// `edge_0`'s, inside the wide gate of `middle_0`'s track (noisy odometry); the grasp planned on it was
// refused for the shelf, and `edge_0`, approached later as its own track, was "refused before": 1 revisit,
// `edge_0` processed twice and `middle_0` never. Now the side plan refuses a cylinder that the memory
// associates with another track (seen or processed), keeps its aim, and `edge_0` is grasped as itself.
TEST(MissionSide, AnObjectHiddenFromTheSideIsNotTakenForItsNeighbour) {
  const MissionReport r = fly_campaign_world(21401, 18, true);
  EXPECT_EQ(count(r.log, "LAND", "DONE"), 1);
  const ObjectReport* hidden = find(r, "middle_0");
  ASSERT_NE(hidden, nullptr);
  EXPECT_FALSE(hidden->grasped);
  EXPECT_NE(hidden->reason.find("not processed yet), not track"), std::string::npos) << hidden->reason;
  const ObjectReport* beside = find(r, "edge_0");
  ASSERT_NE(beside, nullptr);
  EXPECT_TRUE(beside->grasped) << beside->reason;
}

// A red can on a reddish table is one red region with it: the table's flat faces, wider than any object,
// are taken out of the mask (support_cut in detect_red.json) and the can is a region of its own. Without
// the cut (a support no object can span is never found: max_object_m 100 m) the region is wider than
// max_region_m and the can is never a candidate. The built table: a can standing 8 cm from its edge (a side
// grasp) and one lying on its top (a top grasp). Then 6 tables drawn at random (size, height, yaw, a colour
// of the red window, the can standing near an edge or lying anywhere on the top), with the cut only.
TEST(MissionMemory, ACanOnAReddishTableIsFound) {
  auto fly = [](const gf::sim::World& w, Perception& per, const std::string& what) {
    MissionConfig cfg;
    cfg.seed = 3;
    MissionReport r = Mission(w, cfg, per).run();
    EXPECT_EQ(count(r.log, "LAND", "DONE"), 1) << what;
    EXPECT_EQ(r.collisions, 0) << what;
    EXPECT_EQ(r.revisits, 0) << what;
    return r;
  };
  auto expect_grasped = [](const MissionReport& r, bool standing, const std::string& what) {
    const ObjectReport* can = find(r, "can");
    ASSERT_NE(can, nullptr) << what;
    EXPECT_TRUE(can->grasped) << what << ": " << can->reason;
    EXPECT_EQ(can->decision, standing ? "side" : "top") << what;
    const double err = (can->grasp_point - can->truth).norm();
    EXPECT_LT(err, 0.02) << what;
    std::printf("%s: %s grasp, %.1f mm from its centre\n", what.c_str(), can->decision.c_str(), 1000 * err);
  };
  for (bool standing : {true, false}) {
    gf::sim::World w =
        table_room("<can on a reddish table>", {1.4, 0.4, 0.225}, {0.95, 1.15, 0.45}, {129, 86, 66});
    w.objects.push_back(standing ? cylinder("can", {1.4 - 0.475 + 0.08, 0.3, 0.45 + 0.1}, true)
                                 : cylinder("can", {1.4, 0.4, 0.45 + 0.04}, false, 30));
    const std::string what = std::string(standing ? "standing" : "lying") + " can on the built table";
    const MissionReport uncut = fly(w, perception_without_support_cut(), what + ", no cut");
    EXPECT_TRUE(find(uncut, "can") == nullptr || !find(uncut, "can")->grasped) << what;
    expect_grasped(fly(w, *env().per, what), standing, what);
  }
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d size{0.7 + 0.5 * U(rng), 0.7 + 0.5 * U(rng), 0.35 + 0.3 * U(rng)};
    const gf::sim::Color color = gf::test::random_red_window_color(rng);  // inside detect_red's window
    gf::sim::World w = table_room("<can on a random reddish table>", {1.4, 0.2, size.z() / 2}, size, color);
    const bool standing = k % 2 == 0;
    // Standing: 6-10 cm in from the edge facing the drone's start (-x); lying: anywhere on the top, 15 cm
    // clear of the edges.
    const Eigen::Vector3d p = standing
                                  ? Eigen::Vector3d(1.4 - size.x() / 2 + 0.06 + 0.04 * U(rng),
                                                    0.2 + (U(rng) - 0.5) * (size.y() - 0.3), size.z() + 0.1)
                                  : Eigen::Vector3d(1.4 + (U(rng) - 0.5) * (size.x() - 0.3),
                                                    0.2 + (U(rng) - 0.5) * (size.y() - 0.3), size.z() + 0.04);
    w.objects.push_back(cylinder("can", p, standing, 360 * U(rng)));
    const auto& c = color;
    const std::string what = "table " + std::to_string(k) + " (RGB " + std::to_string(c[0]) + " " +
                             std::to_string(c[1]) + " " + std::to_string(c[2]) + ")";
    expect_grasped(fly(w, *env().per, what), standing, what);
  }
}

// Every mission over generated worlds ends (the table's argument, the budget; never the transition guard)
// without a collision and without processing an object twice, its flights checked against the occupancy map
// (the default). The generator's worlds are not in the repository and nobody tuned on them. Without the map
// (--no-map) the drone does collide in these rooms (10 of these 20 worlds): that is why the map exists.
TEST(MissionProperty, EveryMissionOnGeneratedWorldsTerminatesWithoutCollision) {
  int worlds = 0, objects = 0;
  for (int k = 0; k < 20; ++k) {
    gf::sim::World w = gf::sim::generate_world(/*seed=*/77, k);
    ASSERT_TRUE(gf::sim::world_problems(w).empty()) << w.file;
    MissionConfig cfg;
    cfg.drone.odometry = k % 2 ? Odometry::Noisy : Odometry::Perfect;
    cfg.seed = 100 + uint64_t(k);
    cfg.flight.use_map = true;
    MissionReport r;
    ASSERT_NO_THROW(r = Mission(w, cfg, *env().per).run()) << w.file;
    EXPECT_EQ(count(r.log, "LAND", "DONE"), 1) << w.file;
    EXPECT_EQ(r.collisions, 0) << w.file << ": " << (r.collision_log.empty() ? "" : r.collision_log[0]);
    // No object processed twice (world 14 of seed 77 processed one twice when this test was written; a
    // reddish table cut by the image border opened a new track per window until max_region_m).
    EXPECT_EQ(r.revisits, 0) << w.file;
    EXPECT_LE(r.flight_time_s, r.budget_s + 120)
        << w.file;  // the budget's overrun: one step and the way home
    ++worlds;
    objects += int(r.objects.size());
  }
  EXPECT_EQ(worlds, 20);
  EXPECT_GT(objects, 10);  // the worlds hold objects the missions processed
}

// A lying cylinder along x, its centre `gap` from a shelf's face: the body (0.35 m half-width) centred
// over it would reach into the shelf or within the clearance of it.
gf::sim::World cylinder_beside_a_shelf(double gap) {
  gf::sim::World w = kinect_world("<cylinder beside a shelf>");
  w.shelves.push_back(shelf({1.6, 0.0, 0.4}, {0.6, 1.2, 0.8}));  // face at x = 1.3
  w.objects.push_back(cylinder("lying", {1.3 - gap, 0.0, 0.04}, false, 0));
  w.drone.start = {0, 0, 0};
  w.drone.scan_altitude_m = 1.8;
  w.drone.scan_area = {0.4, -0.6, 2.0, 0.6};
  return w;
}

// The delta arm reaches sideways: where the centred grasp pose is blocked the body stands off within the
// reach the plan may use (all of it with perfect odometry, the reach less the hover wander with noisy),
// and the object is grasped. Without the reach it is refused, with the reason.
TEST(MissionTop, TheBodyStandsOffFurnitureWithinTheArmsReach) {
  for (auto [odo, gap] : {std::pair{Odometry::Perfect, 0.33}, std::pair{Odometry::Noisy, 0.42}}) {
    const gf::sim::World w = cylinder_beside_a_shelf(gap);
    MissionConfig cfg;
    cfg.drone.odometry = odo;
    cfg.seed = 5;
    MissionReport r = Mission(w, cfg, *env().per).run();
    EXPECT_EQ(r.collisions, 0) << to_string(odo);
    const ObjectReport* o = find(r, "lying");
    ASSERT_NE(o, nullptr) << to_string(odo);
    EXPECT_TRUE(o->grasped) << to_string(odo) << ": " << o->reason;
    double off = -1;  // from the last "grasped `lying` ... body X m off" line
    for (const auto& line : r.log) {
      const std::size_t g = line.find("grasped `lying`"), b = line.rfind(" body ");
      if (g == std::string::npos || b == std::string::npos || b < g) continue;
      char* end = nullptr;
      const double x = std::strtod(line.c_str() + b + 6, &end);
      if (end != line.c_str() + b + 6 && std::string_view(end).rfind(" m off", 0) == 0) off = x;
    }
    EXPECT_GT(off, 0.02) << to_string(odo) << ": the body did not stand off";
    EXPECT_LE(off, cfg.drone.planned_reach_m() + 1e-9) << to_string(odo);

    cfg.drone.arm_reach_m = 0;
    r = Mission(w, cfg, *env().per).run();
    o = find(r, "lying");
    ASSERT_NE(o, nullptr) << to_string(odo);
    EXPECT_FALSE(o->grasped) << to_string(odo);
    EXPECT_NE(o->reason.find("no safe grasp pose"), std::string::npos) << o->reason;
    EXPECT_NE(o->reason.find("within the arm's reach (0.00 m sideways)"), std::string::npos) << o->reason;
    EXPECT_EQ(r.collisions, 0) << to_string(odo);
  }
}

// From above a red ball at a shelf edge is the same circle as a standing cylinder, and it passes the side
// branch's edge test; the forward view fits no cylinder to it, so it is refused, never grasped.
TEST(MissionSide, ARedBallAtAShelfEdgeIsNeverGrasped) {
  gf::sim::World w = small_world();
  w.objects.erase(w.objects.begin(), w.objects.begin() + 3);  // keep the blue box only
  gf::sim::Object ball;
  ball.id = "ball";
  ball.shape = gf::sim::Shape::Sphere;
  ball.radius = 0.05;
  ball.position = {1.71, -0.1, 0.85};  // 0.06 m from the front edge
  w.objects.push_back(ball);
  for (auto odo : {Odometry::Perfect, Odometry::Noisy}) {
    MissionConfig cfg;
    cfg.drone.odometry = odo;
    cfg.seed = 5;
    MissionReport r = Mission(w, cfg, *env().per).run();
    const ObjectReport* o = find(r, "ball");
    ASSERT_NE(o, nullptr) << "the ball was not processed";
    EXPECT_FALSE(o->grasped);
    EXPECT_GE(count(r.log, "SIDE_DESCEND", "SIDE_PLAN"), 1)
        << "the ball never reached the forward view: " << o->reason;
    EXPECT_EQ(count(r.log, "SIDE_PLAN", "GRASP"), 0) << o->reason;
    EXPECT_NE(o->reason.find("fits no cylinder"), std::string::npos) << o->reason;
    EXPECT_EQ(r.collisions, 0);
  }
}

// Seen from the approach side, a red ball at a shelf edge stands in front of a red cylinder on the next
// shelf (world 171 of the campaign's seed 1, where this was found): the forward view takes the ball (its
// centroid is the one nearest the track), fits it as a sphere and refuses it; the cylinder is processed
// once, later, as itself. Before the forward view's gate check the ball's track was closed with the
// cylinder's plan and the cylinder was grasped as a revisit; before the 3-D choice the ball was refused
// for the cylinder behind it ("... is not track ...").
TEST(MissionSide, ACylinderBehindTheObjectIsNotTakenForIt) {
  const gf::sim::World w = gf::sim::generate_world(/*seed=*/1, 171);
  MissionConfig cfg;
  MissionReport r = Mission(w, cfg, *env().per).run();
  EXPECT_EQ(r.revisits, 0);
  EXPECT_EQ(r.collisions, 0);
  const ObjectReport* ball = find(r, "red_sphere_0");
  ASSERT_NE(ball, nullptr);
  EXPECT_FALSE(ball->grasped);
  EXPECT_NE(ball->reason.find("a sphere, not a cylinder"), std::string::npos) << ball->reason;
  const ObjectReport* can = find(r, "edge_0");
  ASSERT_NE(can, nullptr);
  EXPECT_TRUE(can->grasped) << can->reason;
}

// Rolled 90 degrees the body reaches 0.35 m up and down: at the approach pose of a tall shelf it meets the
// top of the lower shelf beside it (world 6 of the campaign's seed 1: two shelves 0.5 m apart, 1.27 and
// 0.97 m high). The descent then takes the nearest free pose that still holds the object in view (here
// 0.1 m higher) and the object is grasped; before, it was refused with "no safe descent to the object".
// (World 78, where this was found, descends directly since the map's top voxels end at the points seen.)
TEST(MissionSide, ABlockedDescentTakesTheNearestFreePose) {
  const gf::sim::World w = gf::sim::generate_world(/*seed=*/1, 6);
  MissionConfig cfg;
  MissionReport r = Mission(w, cfg, *env().per).run();
  EXPECT_EQ(r.collisions, 0);
  const ObjectReport* can = find(r, "edge_1");
  ASSERT_NE(can, nullptr);
  EXPECT_TRUE(can->grasped) << can->reason;
  bool moved = false;
  for (const auto& line : r.log)
    moved = moved || line.find("higher than the approach pose") != std::string::npos;
  EXPECT_TRUE(moved);
}

// A can `edge` standing at `can` among `shelves` (the one it stands on first), the drone starting at the
// origin: the side branch's furniture cases.
gf::sim::World side_case(const std::string& file, const std::vector<gf::sim::Shelf>& shelves,
                         const Eigen::Vector3d& can, double altitude, const std::array<double, 4>& area) {
  gf::sim::World w;
  w.file = file;
  w.shelves = shelves;
  w.objects.push_back(cylinder("edge", can, true));
  w.drone.start = {0, 0, 0};
  w.drone.scan_altitude_m = altitude;
  w.drone.scan_area = area;
  return w;
}

// Two side cases' can: on a shelf 0.6 m high whose front face is at x = 1.65, 0.12 m from its edge.
gf::sim::World can_on_low_shelf(const std::string& file, const gf::sim::Shelf& other, double altitude,
                                const std::array<double, 4>& area) {
  return side_case(file, {shelf({1.9, 0.2, 0.3}, {0.5, 1.2, 0.6}), other}, {1.77, 0.2, 0.7}, altitude, area);
}

// Flies `w` with `odo` and checks what each side case holds: no collision, `edge` grasped.
MissionReport fly_expecting_edge_grasped(const gf::sim::World& w, Odometry odo) {
  MissionConfig cfg;
  cfg.drone.odometry = odo;
  MissionReport r = Mission(w, cfg, *env().per).run();
  EXPECT_EQ(r.collisions, 0) << to_string(odo);
  const ObjectReport* can = find(r, "edge");
  EXPECT_TRUE(can && can->grasped) << to_string(odo) << ": " << (can ? can->reason : "never processed");
  return r;
}

// A table 0.65 m high stands under the approach pose of a cylinder 0.10 m from a shelf's front edge: the
// rolled body (0.35 m up and down from object height) meets its top at the approach distance and up to
// 0.2 m nearer (and 0.1 m higher or aside), and the space under the table top, which the downward scan
// cannot see, counts as blocked. The descent goes on nearer, looking forward from the poses it steps
// down to, and finds a free pose: 0.3 m nearer (the camera 0.5 m from the object) with perfect odometry,
// nearer still with noisy odometry's 0.10 m clearance. Both grasp it (before, perfect odometry refused
// with "no safe descent to the object"; noisy odometry did too while the descent stopped at a camera
// 0.45 m from the object). Never a collision.
TEST(MissionSide, ADescentBlockedByATableGoesOnNearer) {
  const gf::sim::World w =
      side_case("<table under the approach>",
                {
                    shelf({1.9, 0.2, 0.4}, {0.5, 1.2, 0.8}),  // front edge at x = 1.65, top 0.8 m
                    // x from 0.55 to 1.05: under the approach pose (camera at x 0.95)
                    shelf({0.80, -0.1, 0.325}, {0.50, 0.8, 0.65}),
                },
                {1.75, -0.1, 0.9}, 1.8, {0.3, -0.6, 2.2, 0.8});  // 0.10 m from the edge
  for (auto odo : {Odometry::Perfect, Odometry::Noisy}) {
    const MissionReport r = fly_expecting_edge_grasped(w, odo);
    EXPECT_EQ(count(r.log, "SIDE_DESCEND", "SIDE_PLAN"), 1) << to_string(odo);
    EXPECT_TRUE(logged(r, odo == Odometry::Perfect ? "0.3 m nearer" : " m nearer, ")) << to_string(odo);
  }
}

// The forward view from the horizontal mode, camera at a can's mid-height (a 0.2 m can of radius 0.04 m
// standing on a support at 0.6 m; the simulator's Kinect, 49 deg high): whole in view from 0.30 m (the
// camera at the grasp pose), cut at the bottom from 0.30 m when 0.1 m higher, whole again from 0.6 m;
// cut at the side 0.2 m aside at 0.30 m; behind the camera when the camera faces away.
TEST(MissionSide, AViewPoseHoldsTheObjectWholeInTheForwardImage) {
  const DroneModel m;
  const Drone d(m, BodyPose{}, 1);
  const gf::Camera cam;
  const Eigen::Vector2d axis(2.0, 0.5);
  auto cut = [&](double distance, double raise, double aside, double yaw = 0) {
    // Heading +x, the camera `distance` before the axis: the body is placed so that the camera is there.
    const Eigen::Vector3d want(axis.x() - distance, axis.y() + aside, 0.7 + raise);
    BodyPose b{want, yaw, M_PI / 2};
    b.p += want - d.camera_from(b).translation();
    return upright_cylinder_cut(d.camera_from(b), cam, axis, 0.6, 0.8, 0.04, 0.05);
  };
  EXPECT_EQ(cut(0.30, 0, 0), "");
  EXPECT_EQ(cut(0.75, 0.1, 0.1), "");
  EXPECT_NE(cut(0.30, 0.1, 0).find("bottom rim leaves the image"), std::string::npos) << cut(0.30, 0.1, 0);
  EXPECT_EQ(cut(0.60, 0.1, 0), "");
  EXPECT_NE(cut(0.30, 0, 0.2).find("leaves the image"), std::string::npos);
  EXPECT_NE(cut(0.30, 0, 0, M_PI).find("behind the camera"), std::string::npos);
}

// A tall shelf stands 0.45 m behind the front face of the low shelf a can stands on, 0.12 m from its edge
// (world 4 of the campaign's seed 25001 has the like: two shelves 0.45 m apart). The grasp pose, the body
// 0.35 m from the can, is clear of both faces by 0.14 m; the rolled body is 0.16 m thick. A view with the
// camera 0.45 m from the can puts the body's back into the tall shelf, so the descent goes on nearer, to
// the grasp pose at most (the camera 0.30 m from the can), taking only poses from which the can lies
// whole in the forward image. Before, every pose was refused down to the camera 0.45 m from the can:
// "no safe descent to the object". Both odometries grasp it, without a collision, each forward view
// whole (no retry for a blob the image's border cuts).
TEST(MissionSide, BetweenTwoShelvesTheForwardViewIsTakenNearTheGraspPose) {
  const gf::sim::World w =
      can_on_low_shelf("<a tall shelf behind the approach>",
                       shelf({0.92, 0.2, 0.5}, {0.5, 1.4, 1.0}),  // x 0.67-1.17, top 1.0 m
                       1.9, {0.5, -0.5, 2.2, 0.9});
  for (auto odo : {Odometry::Perfect, Odometry::Noisy}) {
    const MissionReport r = fly_expecting_edge_grasped(w, odo);
    EXPECT_TRUE(logged(r, "m nearer")) << to_string(odo);
    EXPECT_FALSE(logged(r, "border")) << to_string(odo);
  }
}

// A shelf 1.3 m high stands beside the approach pose of a can 0.12 m from a low shelf's edge, 0.35 m to the
// side of the approach line (worlds 13 and 187 of seed 26101 have the like). Rolled at the climb height of
// 1.0 m above the can, the body's 0.35 m up, down and across reaches the tall shelf's top: before, refused
// as "no safe roll into horizontal mode". The climb height is now the nearest in 0.25 m steps that the map
// holds free for the flat body, the rolled one and the body halfway through the roll: 1.25 m, grasped.
TEST(MissionSide, ATallShelfBesideTheApproachRaisesTheRoll) {
  const gf::sim::World w =
      can_on_low_shelf("<a tall shelf beside the approach>",
                       shelf({0.95, 0.75, 0.65}, {0.3, 0.4, 1.3}),  // y 0.55-0.95, top 1.3 m
                       2.0, {0.5, -0.5, 2.2, 1.0});
  const MissionReport r = fly_expecting_edge_grasped(w, Odometry::Perfect);
  EXPECT_TRUE(logged(r, "at the approach pose 1.25 m above object height"));
  EXPECT_TRUE(logged(r, "climbed 1.25 m"));
}

TEST(MissionCli, UsageErrorsAndWorldRejection) {
  const std::string cli = GF_CLI;
  auto rc = [&](const std::string& args) {
    int s = std::system((cli + " " + args + " >/dev/null 2>&1").c_str());
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  };
  EXPECT_EQ(rc("eval --trials 0"), 2);
  EXPECT_EQ(rc("eval --protocol diagonal --trials 1"), 2);
  EXPECT_EQ(rc("eval --odometry bumpy --trials 1"), 2);
  EXPECT_EQ(rc("mission --odometry bumpy"), 2);
  const std::string bad = GF_BINARY_DIR "/tests/mission_bad_world.json";
  std::ofstream(bad)
      << R"({"objects": [{"id": "a", "shape": "cone"}], "drone": {"scan_altitude_m": "high"}})";
  const std::string err = GF_BINARY_DIR "/tests/mission_bad_world.err";
  EXPECT_EQ(std::system((cli + " mission " + bad + " 2>" + err + " >/dev/null").c_str()) >> 8, 1);
  std::ifstream f(err);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("/objects/0/shape"), std::string::npos) << text;
  EXPECT_NE(text.find("/drone/scan_altitude_m"), std::string::npos) << text;
  EXPECT_NE(text.find("before take-off"), std::string::npos) << text;
}
