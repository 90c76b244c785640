#include "graspflow/mission/planner.hpp"

#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace gf::mission {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
constexpr double kPi = 3.14159265358979323846;

std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

// Uniform samples from our own generator, so that a plan depends on the planner's seed only (OMPL's
// default samplers draw from a process-wide seed sequence, which threads running missions would share).
class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, uint64_t seed) : ob::StateSampler(space), gen_(seed) {}
  void sampleUniform(ob::State* s) override {
    auto* c = s->as<ob::CompoundState>();
    const auto* r3 = space_->as<ob::CompoundStateSpace>()->getSubspace(0)->as<ob::RealVectorStateSpace>();
    const auto& b = r3->getBounds();
    for (int i = 0; i < 3; ++i)
      c->as<ob::RealVectorStateSpace::StateType>(0)->values[i] =
          uni(b.low[std::size_t(i)], b.high[std::size_t(i)]);
    c->as<ob::SO2StateSpace::StateType>(1)->value = uni(-kPi, kPi);
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double d) override {
    space_->copyState(s, near);
    auto* c = s->as<ob::CompoundState>();
    for (int i = 0; i < 3; ++i) c->as<ob::RealVectorStateSpace::StateType>(0)->values[i] += uni(-d, d);
    c->as<ob::SO2StateSpace::StateType>(1)->value += uni(-d, d);
    space_->enforceBounds(s);
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double sd) override {
    space_->copyState(s, mean);
    auto* c = s->as<ob::CompoundState>();
    std::normal_distribution<double> n(0, sd);
    for (int i = 0; i < 3; ++i) c->as<ob::RealVectorStateSpace::StateType>(0)->values[i] += n(gen_);
    c->as<ob::SO2StateSpace::StateType>(1)->value += n(gen_);
    space_->enforceBounds(s);
  }

 private:
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen_); }
  std::mt19937_64 gen_;
};

// RRT-Connect (Kuffner and LaValle 2000: two trees grown towards each other) with its generator seeded too.
class SeededRRTConnect : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, uint64_t seed) : og::RRTConnect(si) {
    rng_.setLocalSeed(std::uint_fast32_t(seed));
  }
};

// OMPL's simplifier draws the vertex pairs it tries from its own RNG, which OMPL seeds from the clock
// unless told: seeded here too, so a plan is a function of the map and the request.
class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, uint64_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(std::uint_fast32_t(seed));
  }
};

BodyPose lerp(const BodyPose& a, const BodyPose& b, double s) {
  BodyPose m;
  m.p = a.p + s * (b.p - a.p);
  m.yaw = a.yaw + s * std::remainder(b.yaw - a.yaw, 2 * kPi);
  m.roll = a.roll + s * (b.roll - a.roll);
  return m;
}

}  // namespace

Planner::Planner(const OccupancyMap& map, const DroneModel& model, PlannerConfig cfg)
    : map_(map), model_(model), cfg_(std::move(cfg)) {
  static const bool quiet = [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);  // our refusal reasons say it
    return true;
  }();
  (void)quiet;
}

double Planner::clearance_for(const DroneModel& m, double resolution_m) {
  // Perfect odometry: the body is where it is told; the map is off by the depth noise and is conservative
  // by up to a voxel already (an occupied voxel is blocked as a whole).
  if (m.odometry == Odometry::Perfect) return std::max(0.03, 0.5 * resolution_m);
  // Noisy: the body wanders up to hover_peak_m around its set-point; the map is built from frames whose
  // pose is off by the odometry noise (a face seen once may lie 3 sigma inwards; seen many times, the
  // union of the frames' hits lies outwards of it).
  return std::max(0.10, m.hover_peak_m + 3 * m.odom_sigma_m);
}

PlannerConfig Planner::for_model(const DroneModel& m, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  PlannerConfig c;
  c.bounds_min = lo;
  c.bounds_max = hi;
  c.clearance_m = clearance_for(m, 0.05);
  return c;
}

OrientedBox Planner::body_box(const BodyPose& b, double inflate) const {
  const Eigen::Isometry3d T = b.T_world_body();
  return {T.translation(), T.linear(), model_.body_half_extents_m.array() + inflate};
}

bool Planner::pose_free(const BodyPose& b, Eigen::Vector3d* voxel, const Excuse* excuse) const {
  return !map_.box_blocked(body_box(b, 0), cfg_.clearance_m, voxel, excuse);
}

double Planner::clearance(const BodyPose& b, double search_m) const {
  return map_.box_clearance(body_box(b, 0), search_m);
}

int Planner::choose_yaw(const BodyPose& b, const std::vector<double>& yaws, std::vector<double>* out) const {
  int best = -1;
  double best_c = -1;
  if (out) out->clear();
  for (std::size_t i = 0; i < yaws.size(); ++i) {
    BodyPose p = b;
    p.yaw = yaws[i];
    const double c = clearance(p, cfg_.clearance_m + 0.1);
    if (out) out->push_back(c);
    if (c > best_c + 1e-9) best_c = c, best = int(i);
  }
  return best_c >= cfg_.clearance_m ? best : -1;
}

TrajectoryCheck Planner::check(const Trajectory& t, const Excuse* excuse) const {
  TrajectoryCheck r;
  if (t.segments() == 0) return r;
  // Step: no point of the body moves more than half a voxel between samples.
  const Trajectory::Peaks pk = t.peaks(3, 100.0);
  const double reach = (model_.body_half_extents_m.array() + cfg_.clearance_m).matrix().norm();
  const double speed = pk.v + reach * pk.angular_rate * std::sqrt(2.0);  // yaw and roll rates together
  const double T = t.duration();
  const double dt = speed > 1e-9 ? std::min(T, 0.5 * map_.resolution() / (speed * 1.1)) : T;
  const int n = std::max(1, int(std::ceil(T / dt)));
  for (int i = 0; i <= n; ++i) {
    const double ti = T * i / n;
    const BodyPose b = BodyPose::from_vec(t.eval(ti));
    ++r.samples;
    Eigen::Vector3d v;
    if (!pose_free(b, &v, excuse)) {
      r.free = false;
      r.t = ti;
      r.pose = b;
      r.voxel = v;
      return r;
    }
  }
  return r;
}

std::vector<BodyPose> Planner::search(const BodyPose& a, const BodyPose& b, const Excuse& excuse,
                                      std::string* why) const {
  auto r3 = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  for (int i = 0; i < 3; ++i) {
    bounds.setLow(std::size_t(i), std::min({cfg_.bounds_min(i), a.p(i), b.p(i)}));
    bounds.setHigh(std::size_t(i), std::max({cfg_.bounds_max(i), a.p(i), b.p(i)}));
  }
  r3->setBounds(bounds);
  auto so2 = std::make_shared<ob::SO2StateSpace>();
  // Yaw weighted by the reach of the body's corner: a radian of yaw moves it about that many metres.
  const double corner = (model_.body_half_extents_m.head<2>().array() + cfg_.clearance_m).matrix().norm();
  auto space = std::make_shared<ob::CompoundStateSpace>();
  space->addSubspace(r3, 1.0);
  space->addSubspace(so2, corner);
  const uint64_t seed = cfg_.seed * 1000003 + (++calls_);
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
  og::SimpleSetup ss(space);
  const double roll = a.roll;
  auto to_pose = [roll](const ob::State* s) {
    const auto* c = s->as<ob::CompoundState>();
    const auto* p = c->as<ob::RealVectorStateSpace::StateType>(0);
    return BodyPose{
        {p->values[0], p->values[1], p->values[2]}, c->as<ob::SO2StateSpace::StateType>(1)->value, roll};
  };
  // States are checked with the body grown by half a voxel more than the clearance, motions every voxel
  // (the compound distance is position + corner * yaw): the straight line between two states of the path
  // is then free at the clearance, which is what the final trajectory check asks.
  const double r = map_.resolution();
  // A goal that is free at the clearance but not at the grown margin (a pose close to a shelf) would leave
  // RRT-Connect's goal tree empty until its budget runs out, and such a start (where the drone is, a voxel
  // seen since, or a yawed body that sees a voxel's corner) is refused as "Invalid start": then the states
  // are checked at the clearance itself (the smoothed trajectory is checked at the clearance again in any
  // case). At the clearance the start is always valid: the excuse holds every voxel whose blocked part
  // can come that near it.
  const double grown = cfg_.clearance_m + r / 2;
  const double margin = map_.box_blocked(body_box(b, 0), grown, nullptr, &excuse) ||
                                map_.box_blocked(body_box(a, 0), grown, nullptr, &excuse)
                            ? cfg_.clearance_m
                            : grown;
  ss.setStateValidityChecker([&](const ob::State* s) {
    return !map_.box_blocked(body_box(to_pose(s), 0), margin, nullptr, &excuse);
  });
  ss.getSpaceInformation()->setStateValidityCheckingResolution(r / space->getMaximumExtent());
  ob::ScopedState<> start(space), goal(space);
  auto set = [](ob::ScopedState<>& st, const BodyPose& p) {
    auto* c = st->as<ob::CompoundState>();
    auto* v = c->as<ob::RealVectorStateSpace::StateType>(0);
    for (int i = 0; i < 3; ++i) v->values[i] = p.p(i);
    c->as<ob::SO2StateSpace::StateType>(1)->value = std::remainder(p.yaw, 2 * kPi);
  };
  set(start, a);
  set(goal, b);
  ss.setStartAndGoalStates(start, goal, 1e-3);
  auto planner = std::make_shared<SeededRRTConnect>(ss.getSpaceInformation(), seed);
  planner->setRange(cfg_.range_m);
  ss.setPlanner(planner);
  ss.setup();
  // Stop after plan_iterations, or once a path exists: counted, not timed, so that a plan does not depend
  // on the machine's load; plan_time_s only caps it.
  auto pdef = ss.getProblemDefinition();
  int iterations = 0;
  const int n = std::max(3, cfg_.plan_iterations);
  ob::PlannerTerminationCondition ptc =
      ob::plannerOrTerminationCondition(ob::PlannerTerminationCondition([&] {
                                          ++iterations;
                                          return iterations >= n || pdef->hasExactSolution();
                                        }),
                                        ob::timedPlannerTerminationCondition(cfg_.plan_time_s));
  ob::PlannerStatus st = ss.solve(ptc);
  if (st != ob::PlannerStatus::EXACT_SOLUTION) {
    if (why) *why = fmt("no path found in %d RRT-Connect iterations (%s)", iterations, st.asString().c_str());
    return {};
  }
  og::PathGeometric path = ss.getSolutionPath();
  // OMPL's simplifier: drop way-points, shortcut (the path gets close to the shortest one in the map).
  SeededSimplifier simp(ss.getSpaceInformation(), seed);
  simp.reduceVertices(path);
  simp.shortcutPath(path, 200);
  simp.reduceVertices(path);
  std::vector<BodyPose> out;
  for (std::size_t i = 1; i < path.getStateCount(); ++i) out.push_back(to_pose(path.getState(i)));
  if (!out.empty()) out.back() = b;  // exact goal (yaw unwrapped as asked)
  return out;
}

FlightPlan Planner::plan(const BodyPose& from, const std::vector<BodyPose>& waypoints) const {
  FlightPlan f;
  // Where the drone is now is excused (it is there; its own box may graze a voxel seen since): every
  // voxel whose centre lies within the clearance and a voxel of it, while the body comes no nearer to it.
  // (Grown farther, by half a voxel's diagonal, it let two flights of 200 worlds graze a shelf; excused
  // whatever the distance, a top grasp's sideways step into a shelf's corner: see Excuse.)
  const Excuse excuse{body_box(from, cfg_.clearance_m + map_.resolution()), body_box(from, 0)};
  Trajectory direct = plan_flight(model_, from, waypoints);
  if (direct.segments() == 0) {
    f.ok = true;
    f.pieces.push_back(direct);
    f.how = "hover";
    return f;
  }
  // The goal must be safe to stay at.
  const BodyPose& goal = waypoints.back();
  Eigen::Vector3d v;
  if (!pose_free(goal, &v, &excuse)) {
    f.reason = fmt("goal pose blocked: clearance %.2f m < %.2f m (voxel at (%.2f, %.2f, %.2f): %s)",
                   clearance(goal, cfg_.clearance_m), cfg_.clearance_m, v.x(), v.y(), v.z(),
                   map_.why_blocked(v).c_str());
    return f;
  }
  TrajectoryCheck c = check(direct, &excuse);
  if (c.free) {
    f.ok = true;
    f.pieces.push_back(direct);
    f.how = "direct";
    return f;
  }
  // Straight legs; the blocked ones replaced by OMPL paths.
  std::vector<BodyPose> pts{from};
  for (const auto& w : waypoints) {
    const BodyPose a = pts.back();
    Trajectory leg = plan_flight(model_, a, {w});
    if (leg.segments() == 0) continue;
    const TrajectoryCheck lc = check(leg, &excuse);
    if (lc.free) {
      pts.push_back(w);
      continue;
    }
    if (std::abs(w.roll - a.roll) > 1e-6) {
      f.reason =
          fmt("blocked while changing mode at (%.2f, %.2f, %.2f) (voxel at (%.2f, %.2f, %.2f): %s)", a.p.x(),
              a.p.y(), a.p.z(), lc.voxel.x(), lc.voxel.y(), lc.voxel.z(), map_.why_blocked(lc.voxel).c_str());
      return f;
    }
    if (!pose_free(w, &v, &excuse)) {
      f.reason = fmt("way-point blocked: clearance %.2f m < %.2f m at (%.2f, %.2f, %.2f)",
                     clearance(w, cfg_.clearance_m), cfg_.clearance_m, w.p.x(), w.p.y(), w.p.z());
      return f;
    }
    std::string why;
    std::vector<BodyPose> path = search(a, w, excuse, &why);
    if (path.empty()) {
      f.reason = "no collision-free path from " + fmt("(%.2f, %.2f, %.2f)", a.p.x(), a.p.y(), a.p.z()) +
                 " to " + fmt("(%.2f, %.2f, %.2f)", w.p.x(), w.p.y(), w.p.z()) + ": " + why;
      return f;
    }
    ++f.ompl_legs;
    for (const auto& p : path) pts.push_back(p);
  }
  // Smooth: one min-snap through the points; a colliding piece gets its straight line's midpoint.
  for (int round = 0; round <= cfg_.smoothing_rounds; ++round) {
    std::vector<BodyPose> wps(pts.begin() + 1, pts.end());
    Trajectory t = plan_flight(model_, from, wps);
    TrajectoryCheck k = check(t, &excuse);
    if (k.free) {
      f.ok = true;
      f.pieces = {t};
      f.how = fmt("planned around: %d OMPL leg(s), %d way-points, %d midpoint(s)", f.ompl_legs,
                  int(wps.size()), f.midpoints);
      return f;
    }
    if (round == cfg_.smoothing_rounds) break;
    // The piece of the blocked sample: segment i joins pts[i] and pts[i + 1].
    double acc = 0;
    std::size_t seg = 0;
    for (; seg + 1 < std::size_t(t.segments()); ++seg) {
      if (k.t <= acc + t.durations()[seg]) break;
      acc += t.durations()[seg];
    }
    seg = std::min(seg, pts.size() - 2);
    pts.insert(pts.begin() + long(seg) + 1, lerp(pts[seg], pts[seg + 1], 0.5));
    ++f.midpoints;
  }
  // Fall back to the straight lines, rest to rest: each is collision-free.
  f.pieces.clear();
  for (std::size_t i = 1; i < pts.size(); ++i) {
    Trajectory leg = plan_flight(model_, pts[i - 1], {pts[i]});
    if (leg.segments() == 0) continue;
    if (!check(leg, &excuse).free) {
      f.reason = "a straight piece of the planned path is blocked";
      return f;
    }
    f.pieces.push_back(leg);
  }
  f.ok = true;
  f.how = fmt("planned around: %d OMPL leg(s), %d straight pieces", f.ompl_legs, int(f.pieces.size()));
  return f;
}

}  // namespace gf::mission
