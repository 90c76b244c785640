// The object memory and the state table: one object seen from three poses with noisy odometry is one
// track (and two objects are two), the gate holds the pose error, and the mission's transition table has no
// cycle without progress (checked by the table's constructor and, independently here, by enumerating every
// cycle), a table with such a cycle is rejected, and a handler that does not make the progress its
// transition declares is caught.
#include <gtest/gtest.h>

#include "mission_env.hpp"

#include <functional>
#include <set>

#include "graspflow/mission/memory.hpp"
#include "graspflow/mission/state_table.hpp"
#include "graspflow/stages/sim/simulator.hpp"

using namespace gf::mission;

namespace {

using test_support::env;

gf::sim::Object cylinder(const std::string& id, Eigen::Vector3d p, bool standing, double yaw_deg) {
  gf::sim::Object o;
  o.id = id;
  o.position = p;
  o.standing = standing;
  o.yaw_deg = yaw_deg;
  return o;
}

template <typename T>
const T* output(const gf::Frame& f, const char* name) {
  if (!f.has(name)) return nullptr;
  const gf::Packet& p = f.output(name);
  return p.holds<T>() ? &p.get<T>() : nullptr;
}

// The detections of the detect graph from three scan poses (the object near the image centre, then off to
// two sides), with the drone's odometry as the mission gets it; each carries the view's pose error and the
// blob-centre bound of the mission's defaults.
std::vector<Detection> three_views(const gf::sim::World& w, Odometry odo, uint64_t seed) {
  DroneModel m;
  m.odometry = odo;
  BodyPose start;
  start.p = {0, 0, 0.08};
  Drone drone(m, start, seed);
  gf::sim::Simulator sim(w, seed);
  gf::Camera cam = sim.camera();
  cam.T_body_camera = m.T_body_camera();
  MissionConfig mc;
  std::vector<Detection> out;
  int64_t tick = 0;
  for (Eigen::Vector2d xy :
       {Eigen::Vector2d(0.9, 0.6), Eigen::Vector2d(0.5, 0.9), Eigen::Vector2d(1.2, 0.3)}) {
    BodyPose b{{xy.x(), xy.y(), 1.6}, 0.3 * double(tick), 0};
    drone.fly_to(b);
    drone.hover(0.3);
    BodyPose est = drone.odometry();
    Eigen::Isometry3d T = drone.camera_from(est);
    const int64_t ts = drone.time_ns() + (++tick);
    gf::sim::Frame f = sim.render(drone.true_camera(), ts);
    gf::Frame r = env().per->detect().run({{"rgb", gf::Packet::make(gf::RgbImage{f.rgb}, ts)},
                                           {"depth", gf::Packet::make(gf::DepthImage{f.depth}, ts)},
                                           {"camera", gf::Packet::make(cam, ts)},
                                           {"pose", gf::Packet::make(gf::Pose{T}, ts)}},
                                          ts);
    const auto* pts = output<gf::Points>(r, "points");
    const auto* blobs = output<gf::Blobs>(r, "blobs");
    if (!pts || !blobs) continue;
    for (std::size_t i = 0; i < pts->xyz.size(); ++i) {
      if (!pts->valid.empty() && !pts->valid[i]) continue;
      const bool whole =
          i < blobs->items.size() && !blobs->items[i].touches_border && blobs->items[i].parts == 1;
      const double lever = (pts->xyz[i] - T.translation()).head<2>().norm();
      out.push_back(
          {pts->xyz[i], pose_sigma_m(m, lever), whole ? mc.object_radius_m : mc.object_half_extent_m});
    }
  }
  return out;
}

gf::sim::World one_object(bool standing) {
  gf::sim::World w;
  w.file = "<memory test>";
  w.camera.depth_noise = gf::sim::DepthNoise::Kinect;
  if (standing) {
    gf::sim::Shelf s;
    s.center = {0.9, 0.6, 0.35};
    s.size = {0.6, 0.6, 0.7};
    w.shelves.push_back(s);
    w.objects.push_back(cylinder("standing", {0.9, 0.6, 0.8}, true, 0));
  } else {
    w.objects.push_back(cylinder("lying", {0.9, 0.6, 0.04}, false, 30));
  }
  return w;
}

}  // namespace

TEST(ObjectMemory, OneObjectSeenFromThreePosesWithNoisyOdometryIsOneTrack) {
  int worlds = 0;
  double worst = 0;
  for (bool standing : {false, true})
    for (uint64_t seed = 1; seed <= 8; ++seed) {
      auto dets = three_views(one_object(standing), Odometry::Noisy, seed);
      ASSERT_EQ(dets.size(), 3u) << "seed " << seed;
      ObjectMemory mem;
      for (const auto& d : dets) mem.observe(d);
      EXPECT_EQ(mem.tracks().size(), 1u) << (standing ? "standing" : "lying") << ", seed " << seed;
      EXPECT_EQ(mem.track(0).views, 3);
      const Eigen::Vector3d truth = one_object(standing).objects[0].position;
      worst = std::max(worst, (mem.track(0).p - truth).head<2>().norm());
      ++worlds;
    }
  // The fused track lies on the object (its radius plus the pose error), not merely somewhere in a wide gate.
  EXPECT_LT(worst, 0.08) << worlds << " worlds";
}

TEST(ObjectMemory, TwoObjectsAThirdOfAMetreApartAreTwoTracks) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    gf::sim::World w = one_object(false);
    w.objects.push_back(cylinder("second", {0.9, 0.27, 0.04}, false, -40));
    auto dets = three_views(w, Odometry::Noisy, seed);
    ObjectMemory mem;
    for (const auto& d : dets) mem.observe(d);
    EXPECT_EQ(mem.tracks().size(), 2u) << "seed " << seed;
  }
}

// Two blobs in one image are two objects even when both fall in one track's gate (a red can 0.19 m from
// a refused red ball, seen as blob centres with the object's half extent as their bound): the view is
// associated one to one, the nearer detection keeps the track and the other opens its own.
TEST(ObjectMemory, TwoBlobsOfOneImageNeverJoinOneTrack) {
  ObjectMemory mem;
  const int ball = mem.add({{1.0, 2.30, 0.6}, 0.015, 0.10});
  mem.close(ball, TrackStatus::Refused, "a ball");
  const std::vector<Detection> view{{{0.99, 2.48, 0.7}, 0.015, 0.10}, {{0.99, 2.29, 0.6}, 0.015, 0.10}};
  ASSERT_EQ(mem.associate(view[0]), ball);  // alone, the can's blob falls in the ball's gate
  const std::vector<int> ks = mem.associate_view(view);
  EXPECT_EQ(ks[1], ball);  // the ball's own blob keeps its track
  EXPECT_EQ(ks[0], -1);    // the can is a new object
  // Order does not matter: the pairs go by distance.
  const std::vector<int> rev = mem.associate_view({view[1], view[0]});
  EXPECT_EQ(rev[0], ball);
  EXPECT_EQ(rev[1], -1);
}

// One to one, the detection nearer where a track was seen keeps it. World 17 of seed 1225 (first flown in
// session 19): a scan window saw a can and a box beside it as one blob merged from parts (its bound the
// object's half extent, 0.15 m); the track it opened was then seen from close at the can, and refused. A
// later window saw the two apart: by distance normalized by the gate's width, the box's blob (merged again,
// so a wide gate) lay nearer that track than the can's whole blob, took it, and the can opened a new track,
// approached and left as the can processed before (1 revisit). By distance the can is 3 cm from where the
// track was seen from close and the box 6 cm from its merged first view: the can keeps the track. And the
// other way round (world 13 of seed 2718, noisy): a merged blob opened the track, and the next window saw
// that blob again 4 cm away beside a neighbour's whole blob 26 cm away, both inside the wide gate; the
// merged blob keeps it (first ranking the whole blobs gave the track to the neighbour: 1 revisit).
TEST(ObjectMemory, OneToOneTheDetectionNearerWhereTheTrackWasSeenKeepsIt) {
  const double s = ObjectMemory::kDepthFloorM;
  {
    ObjectMemory mem;
    const int t = mem.add({{1.123, 0.789, 0.144}, s, 0.15});  // can and box, one merged blob
    mem.open(t);
    mem.fuse(t, {{1.008, 0.936, 0.200}, s, 0.05});  // the can, from close
    mem.close(t, TrackStatus::Refused, "no safe descent to the object");
    const Detection box{{1.153, 0.741, 0.150}, s, 0.15}, can{{0.981, 0.940, 0.202}, s, 0.05};
    ASSERT_GT(mem.gate_margin(mem.track(t), box), 0);  // both lie inside the track's gates
    ASSERT_GT(mem.gate_margin(mem.track(t), can), 0);
    EXPECT_EQ(mem.associate_view({box, can}), (std::vector<int>{-1, t}));
    EXPECT_EQ(mem.associate_view({can, box}), (std::vector<int>{t, -1}));
  }
  {
    ObjectMemory mem;
    const double n = 0.027;  // noisy odometry's sigma at the scan altitude
    const int t = mem.add({{2.787, 0.787, 1.043}, n, 0.15});
    const Detection again{{2.758, 0.745, 1.192}, n, 0.15}, neighbour{{2.638, 0.560, 1.10}, n, 0.05};
    ASSERT_GT(mem.gate_margin(mem.track(t), neighbour), 0);
    EXPECT_EQ(mem.associate_view({again, neighbour}), (std::vector<int>{t, -1}));
    EXPECT_EQ(mem.associate_view({neighbour, again}), (std::vector<int>{-1, t}));
  }
}

// A track holds what is seen where it was once seen, after closer views moved it: a red region cut by the
// image border is detected at one place from the scan (its bound the object's half extent), then fused
// with the centroids of three closer views, each cut differently (0.35-0.42 m on, tight bounds), and
// refused. Seen again from the scan window at its first place it is known. By the fused position alone
// (as before the track kept its detections) it is not: that view opened a new track (world 25 of seed
// 4711, a reddish table cut by the border: 1 revisit). A detection beyond every one of its gates is still
// new.
TEST(ObjectMemory, ATrackHoldsWhatIsSeenWhereItWasOnceSeen) {
  ObjectMemory mem;
  const double s = ObjectMemory::kDepthFloorM;
  const int t = mem.add({{0.449, 0.822, 0.675}, s, 0.15});
  mem.open(t);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.60, 1.15, 0.58), Eigen::Vector3d(0.62, 1.20, 0.57),
                                   Eigen::Vector3d(0.58, 1.17, 0.57)})
    mem.fuse(t, {p, s, 0.05});
  mem.close(t, TrackStatus::Refused, "verify refused: blob touches the top border");
  const Detection again{{0.449, 0.822, 0.674}, s, 0.15};
  const Track& tr = mem.track(t);
  const double fused_margin = ObjectMemory::kGate * std::sqrt(tr.var + s * s) + tr.bias_m + again.bias_m -
                              (tr.p - again.p).head<2>().norm();
  EXPECT_LT(fused_margin, 0);  // the fused position alone does not hold it
  EXPECT_EQ(mem.associate(again), t);
  EXPECT_EQ(mem.associate_view({again}), std::vector<int>{t});
  EXPECT_GT(mem.gate_margin(tr, again), 0.2);
  EXPECT_EQ(mem.associate({{0.05, 0.30, 0.6}, s, 0.15}), -1);  // 0.65 m from its first detection
  EXPECT_EQ(tr.seen.size(), 4u);
}

TEST(ObjectMemory, GateHoldsThePoseErrorAndAClosedTrackStaysClosed) {
  DroneModel noisy;
  noisy.odometry = Odometry::Noisy;
  DroneModel perfect;
  // Noisy: the white noise, the delay at v_max and the yaw over the lever.
  EXPECT_NEAR(pose_sigma_m(noisy, 0), std::sqrt(0.005 * 0.005 + 0.01 * 0.01 + 0.024 * 0.024), 1e-6);
  EXPECT_GT(pose_sigma_m(noisy, 1.0), pose_sigma_m(noisy, 0));
  EXPECT_EQ(pose_sigma_m(perfect, 1.0), ObjectMemory::kDepthFloorM);
  ObjectMemory mem;
  const double s = pose_sigma_m(noisy, 0.5);
  int a = mem.observe({{1, 1, 0.04}, s, 0.05});
  // 3 sigma of the combined error plus both bounds away: the same track; well beyond: a new one.
  EXPECT_EQ(mem.observe({{1 + 3 * std::sqrt(2) * s + 0.09, 1, 0.04}, s, 0.05}), a);
  EXPECT_NE(mem.observe({{1.6, 1, 0.04}, s, 0.05}), a);
  mem.open(a);
  mem.close(a, TrackStatus::Refused, "edge distance 0.30 m > d_max 0.15 m");
  EXPECT_EQ(mem.associate({{1.02, 1.01, 0.04}, s, 0.05}), a);
  EXPECT_TRUE(mem.track(a).closed());
  EXPECT_THROW(mem.open(a), std::logic_error);
  EXPECT_THROW(mem.close(a, TrackStatus::Grasped, "again"), std::logic_error);
  EXPECT_EQ(mem.closed_count(), 1);
}

// ---- the state table ------------------------------------------------------------------------------------

namespace {

int rank(Progress p) {
  return p == Progress::None ? 99 : int(p);
}

// Every simple cycle of the table, as lists of transition indices.
std::vector<std::vector<std::size_t>> cycles(const std::vector<Transition>& ts) {
  std::vector<std::vector<std::size_t>> out;
  std::vector<std::size_t> path;
  std::vector<bool> on(int(State::Done) + 1, false);
  std::function<void(State, State)> dfs = [&](State start, State s) {
    for (std::size_t i = 0; i < ts.size(); ++i) {
      if (ts[i].from != s) continue;
      State t = ts[i].to;
      if (int(t) < int(start)) continue;  // each cycle once, from its smallest state
      path.push_back(i);
      if (t == start)
        out.push_back(path);
      else if (!on[int(t)]) {
        on[int(t)] = true;
        dfs(start, t);
        on[int(t)] = false;
      }
      path.pop_back();
    }
  };
  for (int s = 0; s <= int(State::Done); ++s) {
    on[s] = true;
    dfs(State(s), State(s));
    on[s] = false;
  }
  return out;
}

}  // namespace

TEST(StateTable, EveryCycleOfTheMissionTableMakesProgress) {
  const auto& ts = mission_table().transitions();
  auto cs = cycles(ts);
  ASSERT_GT(cs.size(), 3u);  // the retries, the re-view, the object loop, the window loop
  for (const auto& c : cs) {
    // The most significant measure the cycle advances is reset by none of its transitions.
    int best = 99;
    for (auto i : c) best = std::min(best, rank(ts[i].progress));
    std::string names;
    for (auto i : c) names += std::string(to_string(ts[i].from)) + " ";
    ASSERT_LT(best, 99) << "cycle without progress: " << names;
    for (auto i : c)
      for (Progress r : ts[i].resets)
        EXPECT_GT(rank(r), best) << "cycle " << names << "resets " << to_string(r);
  }
  // Every state but DONE leaves; the budget leads home from every state before RETURN.
  for (int s = 0; s < int(State::Return); ++s)
    EXPECT_EQ(mission_table().next(State(s), Outcome::BudgetSpent).to, State::Return) << to_string(State(s));
}

TEST(StateTable, ATableWithACycleWithoutProgressIsRejected) {
  std::vector<Transition> ts = mission_table().transitions();
  // LEAVE back to DETECT without closing the track: the endless refuse-and-see-again loop.
  for (auto& t : ts)
    if (t.from == State::Leave) t.progress = Progress::None;
  try {
    StateTable bad(ts, State::TakeOff);
    FAIL() << "accepted a cycle without progress";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no progress"), std::string::npos) << e.what();
  }
  // A retry counter reset on a loop that only retries.
  ts = mission_table().transitions();
  for (auto& t : ts)
    if (t.from == State::Leave) t.progress = Progress::Retry;
  EXPECT_THROW(StateTable(ts, State::TakeOff), std::invalid_argument);
  // Two entries for one (state, outcome); a state without a way out.
  ts = mission_table().transitions();
  ts.push_back({State::Grasp, Outcome::Next, State::Return});
  EXPECT_THROW(StateTable(ts, State::TakeOff), std::invalid_argument);
  ts = mission_table().transitions();
  std::erase_if(ts, [](const Transition& t) { return t.from == State::Land; });
  EXPECT_THROW(StateTable(ts, State::TakeOff), std::invalid_argument);
}

TEST(StateTable, AHandlerThatDoesNotMakeTheDeclaredProgressIsCaught) {
  const Transition& leave = mission_table().next(State::Leave, Outcome::Next);
  Measures before{0, 2, 3, 1, 1};
  Measures closed = before;
  closed[int(Progress::TrackClosed) - 1] = 4;
  closed[int(Progress::Retry) - 1] = 0;  // less significant: free
  EXPECT_NO_THROW(StateTable::check_progress(leave, before, closed));
  EXPECT_THROW(StateTable::check_progress(leave, before, before), std::logic_error);
  Measures window = closed;
  window[int(Progress::Window) - 1] = 1;  // more significant: must not move
  EXPECT_THROW(StateTable::check_progress(leave, before, window), std::logic_error);
  const Transition& open = mission_table().next(State::Detect, Outcome::Found);
  Measures reset = before;
  reset[int(Progress::Retry) - 1] = 0, reset[int(Progress::Refine) - 1] = 0;
  EXPECT_NO_THROW(StateTable::check_progress(open, before, reset));
  Measures moved = before;
  moved[int(Progress::TrackClosed) - 1] = 4;  // a None transition that closes a track
  EXPECT_THROW(StateTable::check_progress(open, before, moved), std::logic_error);
}
