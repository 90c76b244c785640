// The mission's state machine (private to the library). The members are defined by concern:
//   mission.cpp        the run loop over the state table (state_table.cpp), the budget, the summary
//   states_scan.cpp    TAKE_OFF, SCAN, DETECT, APPROACH, CLASSIFY and the retry / open / close of an object
//   states_top.cpp     TOP_ALIGN, TOP_PLAN
//   states_side.cpp    SIDE_EDGE, SIDE_APPROACH .. SIDE_DESCEND, SIDE_PLAN
//   states_end.cpp     GRASP, NOT_GRASPABLE, LEAVE, RETURN, LAND
//   perception.cpp     the graphs (Perception), perceive() and the overlays
//   report.cpp         the report JSON, the flight plot and the ground-truth scoring (match, identify)
//   memory.cpp         the object memory (graspflow/mission/memory.hpp)
//   flight.cpp         body poses and every flight (flight.hpp)
#pragma once

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>

#include "flight.hpp"
#include "graspflow/mission/memory.hpp"
#include "graspflow/mission/mission.hpp"
#include "graspflow/mission/scan.hpp"
#include "graspflow/mission/state_table.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace gf::mission {
namespace detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

inline std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}
inline std::string vec3(const Eigen::Vector3d& v) {
  return fmt("(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
}

template <typename T>
const T* output(const gf::Frame& f, const char* name) {
  if (!f.has(name)) return nullptr;
  const Packet& p = f.output(name);
  return p.holds<T>() ? &p.get<T>() : nullptr;
}

// Angle between two lines (direction sign ignored), degrees.
inline double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  double c = std::abs(a.normalized().dot(b.normalized()));
  return std::acos(std::min(1.0, c)) / kDeg;
}
// Difference of two line yaws (mod 180), degrees in [0, 90].
inline double yaw_diff_deg(double a_deg, double b_deg) {
  double d = std::fmod(std::abs(a_deg - b_deg), 180.0);
  return std::min(d, 180.0 - d);
}

}  // namespace detail

struct Mission::Impl {
  // What a state handler did: the outcome the state table maps to the next state, and why.
  struct Step {
    Outcome outcome = Outcome::Next;
    std::string reason;
  };

  struct View {  // one perception step
    sim::Frame frame;
    BodyPose est;
    Eigen::Isometry3d T_est_camera;
    gf::Frame out;
  };

  // Several views while hovering (each with its own odometry sample): the plan is the mean of the views'
  // plans, which averages the white odometry noise down by sqrt(plan_frames). A view that refuses counts
  // against the plan; a majority of refusals refuses the step (the first refusal is the reason).
  struct Fused {
    int ok = 0, n = 0;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    Eigen::Vector2d yaw2 = Eigen::Vector2d::Zero();  // doubled-angle sum: line yaws mod 180
    double cyl_yaw2x = 0, cyl_yaw2y = 0;
    int cyl = 0;
    gf::Grasp first;
    std::string refusal;
    bool accepted() const { return ok > 0 && 2 * ok > n; }
    double yaw_deg() const { return std::atan2(yaw2.y(), yaw2.x()) / 2 / detail::kDeg; }
    double cyl_yaw_deg() const { return std::atan2(cyl_yaw2y, cyl_yaw2x) / 2 / detail::kDeg; }
    void add(const gf::Grasp& g) {
      if (ok++ == 0) first = g;
      point += g.point;
      yaw2 += Eigen::Vector2d(std::cos(2 * g.yaw_deg * detail::kDeg), std::sin(2 * g.yaw_deg * detail::kDeg));
    }
    gf::Grasp result() const {
      gf::Grasp g = first;
      g.point = point / ok;
      g.yaw_deg = yaw_deg();
      return g;
    }
  };

  sim::World world;
  MissionConfig cfg;
  Perception& per;
  sim::Simulator sim;
  Drone drone;
  Flight flight;
  gf::Camera camera;
  ScanPlan scan;
  ScanPlan survey_plan;  // the scan area grown by the body's reach: every pose near an object is seen
  MissionReport rep;
  State state = State::TakeOff;
  std::size_t window = 0;
  int64_t tick = 0;
  int overlay_count = 0;
  double cruise_cam_z = 1.5;
  ObjectMemory memory;
  std::map<std::string, int> processed;  // ground-truth ids processed (scoring: revisits)
  int opened_in_window = 0;              // objects opened at the current window
  double budget_s = 0;                   // flight budget (s)
  bool budget_spent = false;
  bool climb_out_first = false;  // RETURN starts from an object's approach
  static constexpr int kTransitionGuard = 5000;
  // The object being processed.
  ObjectReport cur;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // best current estimate of the object's position
  double view_height = 0;
  PlaneEdge edge;
  Grasp plan;
  double side_yaw = 0;
  double side_closer = 0;   // the side poses this much nearer the object than the edge's approach pose
  double side_lateral = 0;  // ... this much to the left of the approach line
  double side_raise = 0;    // ... this much higher
  double climb_m = 1.0;     // the height above object height where the drone rolls (climb_height)
  bool cur_open = false;
  int cur_track = -1;
  bool edge_refined = false;
  std::optional<Eigen::Vector3d> axis_from_above;

  Impl(const sim::World& w, MissionConfig c, Perception& p);

  void log(const std::string& line);
  void go(State next, const std::string& reason);
  MissionReport run();
  Step dispatch(State s);
  // The progress measures of the state table (state_table.hpp), now.
  Measures measures() const;
  double default_budget_s() const;

  // perception.cpp
  // One frame through a graph. `expected`: where the object being processed should be (its track), given
  // to graphs with a `target` input, whose selection then takes the blob nearest its projection.
  View perceive(Graph& g, const Eigen::Vector3d* expected = nullptr);
  void overlay(const View& v, const std::string& step, const std::string& text,
               const gf::Grasp* plan_override = nullptr);

  // report.cpp: ground truth, for scoring only (never for a decision)
  int match(const Eigen::Vector3d& p) const;
  void identify(const Eigen::Vector3d& estimate);

  // states_scan.cpp
  Detection detection(const Eigen::Vector3d& p, const View& v, double bias_m) const;
  // How far inside the gate of the track being processed a point seen in `v` lies (< 0: outside, another
  // object).
  double track_gate_margin(const Eigen::Vector3d& p, const View& v) const {
    return memory.gate_margin(memory.track(cur_track), detection(p, v, cfg.object_radius_m));
  }
  // The track processed before (grasped or refused) that a point seen in `v` belongs to, when the memory
  // associates it with that track rather than with the one being processed; -1 when none. A track's gate
  // holds every place it was seen, so an object near one processed before may lie inside both gates.
  int processed_track_at(const Eigen::Vector3d& p, const View& v) const {
    const int k = other_track_at(p, v);
    return k >= 0 && memory.track(k).closed() ? k : -1;
  }
  // The track other than the one being processed (of any status) that the memory associates a point seen
  // in `v` with (nearer its gate, normalized by the gate's width); -1 when none. A plan fitted on another
  // object seen before (one standing in front of the object or beside it while the object hides behind it)
  // is that object's, even when it also lies in the wide gate of the one being processed.
  int other_track_at(const Eigen::Vector3d& p, const View& v) const {
    const int k = memory.associate(detection(p, v, cfg.object_radius_m));
    return k >= 0 && k != cur_track ? k : -1;
  }
  // Why a cylinder fitted at `p` is refused when other_track_at found track `k` there: processed before,
  // or seen and not processed yet. `in_front`: seen from the side, where that object may also stand in
  // front of the one being processed.
  std::string other_track_reason(const Eigen::Vector3d& p, int k, bool in_front) const;

  void open_object(int track);
  Step retry(State again, const std::string& why);
  Step refuse(const std::string& why);
  void close_object();
  BodyPose window_pose(std::size_t i) const;
  Step take_off();
  // One more depth frame into the map, from where the drone is.
  void look();
  // The survey: every scan window flown once at the scan altitude, a depth frame into the map at each,
  // before anything is approached (a descent is then planned in a room seen whole). Returns the windows
  // flown.
  int survey();
  // A safe body pose that puts the camera `height` above `p` (or higher, up to the scan altitude, or up
  // to `max_offset_m` beside it) at one of `yaws`: the first free candidate, nearest the one asked for.
  // nullopt and `why` (the reason the asked-for pose is unsafe) when none is free.
  std::optional<BodyPose> safe_view(const Eigen::Vector3d& p, double height, const std::vector<double>& yaws,
                                    std::string* why, double max_offset_m = 0.10,
                                    double* chosen_height = nullptr,
                                    const std::vector<BodyPose>* skip = nullptr) const;
  // Fly to a safe view (safe_view, then fly_safe; a refused flight tries the next free view, three in all);
  // on success `height` is the view's height above `p`.
  FlightResult fly_view(const Eigen::Vector3d& p, double& height, const std::vector<double>& yaws);
  Step scan_next();
  Step detect();
  Step approach();
  Step classify();

  // states_top.cpp
  double nearest_equivalent_yaw(double yaw) const;
  Step top_align();
  Step top_plan();

  // states_side.cpp
  Step side_edge();
  BodyPose side_pose(double roll, double extra) const;
  // "" when the object, as the view from above left it, lies whole in the forward image from body pose
  // `b` (horizontal mode), else why not.
  std::string forward_view_cut(const BodyPose& b) const;
  // The height above object height at which the side approach climbs and rolls (see states_side.cpp).
  double climb_height() const;
  Step side_approach();
  Step side_climb();
  Step side_roll();
  Step side_face();
  Step side_descend();
  Step side_descend_nearer(const std::string& first);
  Step descended(double closer, double lateral, double raise, const std::string& there);
  Step side_plan();

  // states_end.cpp
  Step grasp();
  // To the grasp pose: a top grasp from 0.25 m above it, a side grasp (roll pi/2) straight ahead. The
  // centred pose first; where it is blocked, the body stands off by up to the arm's planned reach across
  // the gripper's axis (`stand_off_m`: how far; rolled, that is up, down or along the edge). Three
  // flights at most; the refusal names the centred pose's reason.
  FlightResult fly_to_grasp(double yaw, double roll, double* stand_off_m);
  Step not_graspable();
  void climb_out();  // from wherever the object left the drone: tricopter mode, above the object
  Step leave();
  Step go_home();
  Step land();
};

}  // namespace gf::mission
