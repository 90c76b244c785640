// The mission's state machine: the run loop over the states, the summary. The states are in states_*.cpp,
// the rest by concern (see mission_impl.hpp).
#include "mission_impl.hpp"

#include <set>
#include <stdexcept>

namespace gf::mission {
using namespace detail;

const char* to_string(State s) {
  switch (s) {
    case State::TakeOff:
      return "TAKE_OFF";
    case State::Scan:
      return "SCAN";
    case State::Detect:
      return "DETECT";
    case State::Approach:
      return "APPROACH";
    case State::Classify:
      return "CLASSIFY";
    case State::TopAlign:
      return "TOP_ALIGN";
    case State::TopPlan:
      return "TOP_PLAN";
    case State::SideEdge:
      return "SIDE_EDGE";
    case State::SideApproach:
      return "SIDE_APPROACH";
    case State::SideClimb:
      return "SIDE_CLIMB";
    case State::SideRoll:
      return "SIDE_ROLL";
    case State::SideFace:
      return "SIDE_FACE";
    case State::SideDescend:
      return "SIDE_DESCEND";
    case State::SidePlan:
      return "SIDE_PLAN";
    case State::Grasp:
      return "GRASP";
    case State::NotGraspable:
      return "NOT_GRASPABLE";
    case State::Leave:
      return "LEAVE";
    case State::Return:
      return "RETURN";
    case State::Land:
      return "LAND";
    case State::Done:
      return "DONE";
  }
  return "?";
}

Mission::Impl::Impl(const sim::World& w, MissionConfig c, Perception& p)
    : world(w),
      cfg(std::move(c)),
      per(p),
      sim(w, cfg.seed),
      drone(cfg.drone, Flight::start_pose(w, cfg.drone), cfg.seed * 7919 + 17, Flight::obstacles(w)),
      flight(cfg.drone, drone, w, cfg.flight, cfg.seed),
      camera(sim.camera()) {
  camera.T_body_camera = cfg.drone.T_body_camera();
  // One more depth frame for the map, from where the drone is (the flight looks before it descends).
  flight.set_look([this] { look(); });
  if (cfg.gripper_margin_cm < 0) cfg.gripper_margin_cm = cfg.drone.odometry == Odometry::Noisy ? 6.0 : 2.0;
  cruise_cam_z = w.drone.scan_altitude_m;
  ScanConfig sc;
  sc.area = w.drone.scan_area;
  sc.altitude_m = cruise_cam_z;
  sc.overlap = cfg.scan_overlap;
  // The plane the footprints must cover: the operator flies the scan at least `scan_clearance_m` above
  // every support (the world's shelves are the drone's collision boxes for scoring, never read here).
  sc.coverage_height_m = std::max(0.0, cruise_cam_z - cfg.scan_clearance_m);
  sc.width_px = w.camera.width;
  sc.height_px = w.camera.height;
  sc.fx = w.camera.fx;
  sc.fy = w.camera.fy;
  scan = plan_lawnmower(sc);
  // The survey covers the area grown by the body's reach and the clearance, so that the space a body
  // beside an object at the area's border occupies has been seen before any descent there; with no
  // overlap (the map needs coverage, not detection margins).
  {
    ScanConfig s2 = sc;
    const double grow =
        cfg.drone.body_half_extents_m.head<2>().norm() + std::max(0.10, cfg.flight.clearance_m) + 0.05;
    s2.area = {sc.area[0] - grow, sc.area[1] - grow, sc.area[2] + grow, sc.area[3] + grow};
    s2.overlap = 0;
    survey_plan = plan_lawnmower(s2);
  }
  rep.odometry = to_string(cfg.drone.odometry);
  rep.gripper_margin_cm = cfg.gripper_margin_cm;
  rep.windows = int(scan.windows.size());
  budget_s = cfg.flight_budget_s > 0 ? cfg.flight_budget_s : default_budget_s();
}

// The default flight budget, from the scan: the lawn-mower path and the way home at the cruise speed, and
// `budget_per_window_s` for the objects of each window.
double Mission::Impl::default_budget_s() const {
  double path = 0;
  Eigen::Vector2d at = world.drone.start.head<2>();
  if (cfg.flight.use_map)  // the survey first
    for (const auto& w : survey_plan.windows) path += (w - at).norm(), at = w;
  for (const auto& w : scan.windows) path += (w - at).norm(), at = w;
  path += (world.drone.start.head<2>() - at).norm();
  return path / cfg.drone.v_max_mps + cfg.budget_per_window_s * double(scan.windows.size());
}

Measures Mission::Impl::measures() const {
  return {budget_spent ? 1 : 0, long(window), memory.closed_count(), cur.retries, edge_refined ? 1 : 0};
}

Mission::Impl::Step Mission::Impl::dispatch(State s) {
  switch (s) {
    case State::TakeOff:
      return take_off();
    case State::Scan:
      return scan_next();
    case State::Detect:
      return detect();
    case State::Approach:
      return approach();
    case State::Classify:
      return classify();
    case State::TopAlign:
      return top_align();
    case State::TopPlan:
      return top_plan();
    case State::SideEdge:
      return side_edge();
    case State::SideApproach:
      return side_approach();
    case State::SideClimb:
      return side_climb();
    case State::SideRoll:
      return side_roll();
    case State::SideFace:
      return side_face();
    case State::SideDescend:
      return side_descend();
    case State::SidePlan:
      return side_plan();
    case State::Grasp:
      return grasp();
    case State::NotGraspable:
      return not_graspable();
    case State::Leave:
      return leave();
    case State::Return:
      return go_home();
    case State::Land:
      return land();
    case State::Done:
      break;
  }
  throw std::logic_error("mission: no handler for DONE");
}

void Mission::Impl::log(const std::string& line) {
  rep.log.push_back(line);
  if (cfg.log) cfg.log(line);
}
void Mission::Impl::go(State next, const std::string& reason) {
  log(fmt("[%7.2f s] %-13s -> %-13s %s", drone.time_s(), to_string(state), to_string(next), reason.c_str()));
  state = next;
}

MissionReport Mission::Impl::run() {
  log(fmt("mission: %d objects in the world, odometry %s, gripper margin %.1f cm", int(world.objects.size()),
          to_string(cfg.drone.odometry), cfg.gripper_margin_cm));
  if (cfg.drone.odometry == Odometry::Noisy) log(cfg.drone.describe());
  // The table ends every run (state_table.hpp); the transition cap is only a last guard, and hitting it is
  // a bug that fails the tests.
  const StateTable& table = mission_table();
  int steps = 0;
  while (state != State::Done) {
    if (++steps > kTransitionGuard)
      throw std::logic_error(
          fmt("mission: %d transitions: the state table's progress argument is broken", steps));
    const Measures before = measures();
    Step step;
    if (!budget_spent && int(state) < int(State::Return) && drone.time_s() > budget_s) {
      budget_spent = true;
      if (cur_open) {  // the object in hand is refused, and RETURN climbs out of its approach first
        if (!cur.grasped && cur.reason.empty()) cur.reason = fmt("flight budget %.0f s spent", budget_s);
        close_object();
        climb_out_first = true;
      }
      step = {Outcome::BudgetSpent,
              fmt("flight budget %.0f s spent (%.0f s flown): return and land", budget_s, drone.time_s())};
    } else {
      step = dispatch(state);
    }
    const Transition& t = table.next(state, step.outcome);
    StateTable::check_progress(t, before, measures());
    go(t.to, step.reason);
  }
  // Summary against the ground truth.
  std::set<std::string> grasped;
  for (const auto& o : rep.objects)
    if (o.grasped) grasped.insert(o.id);
  rep.grasped = int(grasped.size());
  for (const auto& o : world.objects)
    if (truth_decision(world, o, cfg.d_max_m) != "none") ++rep.graspable;
  rep.collisions = drone.collisions();
  rep.collision_log = drone.collision_log();
  rep.flight_time_s = drone.time_s();
  rep.distance_m = drone.distance_flown_m();
  rep.path = drone.path();
  rep.budget_s = budget_s;
  rep.budget_spent = budget_spent;
  if (rep.objects.empty()) log("mission: found nothing to grasp; flew the whole scan and landed");
  log(
      fmt("mission: %d/%d graspable objects grasped, %d processed, %d collisions, %d revisits, %.1f s "
          "flight, %.1f m",
          rep.grasped, rep.graspable, int(rep.objects.size()), rep.collisions, rep.revisits,
          rep.flight_time_s, rep.distance_m));
  return rep;
}

Mission::Mission(const sim::World& world, MissionConfig cfg, Perception& perception)
    : impl_(std::make_unique<Impl>(world, std::move(cfg), perception)) {}
Mission::~Mission() = default;
MissionReport Mission::run() {
  return impl_->run();
}

}  // namespace gf::mission
