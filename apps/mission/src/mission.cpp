#include "graspflow/mission/mission.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "graspflow/mission/scan.hpp"
#include "graspflow/stages/grasp/pose_estimator.hpp"
#include "graspflow/stages/sim/simulator.hpp"

#ifndef GF_MISSION_SOURCE_GRAPHS
#define GF_MISSION_SOURCE_GRAPHS ""
#endif
#ifndef GF_MISSION_SOURCE_SCRIPTS
#define GF_MISSION_SOURCE_SCRIPTS ""
#endif
#ifndef GF_MISSION_INSTALL_GRAPHS
#define GF_MISSION_INSTALL_GRAPHS ""
#endif

namespace gf::mission {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
namespace fs = std::filesystem;

std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}
std::string vec3(const Eigen::Vector3d& v) {
  return fmt("(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
}

template <typename T>
const T* output(const gf::Frame& f, const char* name) {
  if (!f.has(name)) return nullptr;
  const Packet& p = f.output(name);
  return p.holds<T>() ? &p.get<T>() : nullptr;
}

// Angle between two lines (direction sign ignored), degrees.
double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  double c = std::abs(a.normalized().dot(b.normalized()));
  return std::acos(std::min(1.0, c)) / kDeg;
}
// Difference of two line yaws (mod 180), degrees in [0, 90].
double yaw_diff_deg(double a_deg, double b_deg) {
  double d = std::fmod(std::abs(a_deg - b_deg), 180.0);
  return std::min(d, 180.0 - d);
}

}  // namespace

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

bool is_target(const sim::Object& o) {
  return o.shape == sim::Shape::Cylinder && o.color[0] > 150 && o.color[1] < 90 && o.color[2] < 90;
}

std::string truth_decision(const sim::World& w, const sim::Object& o, double d_max_m, double* edge_m,
                           Eigen::Vector3d* approach_dir) {
  if (edge_m) *edge_m = -1;
  if (approach_dir) *approach_dir = -Eigen::Vector3d::UnitZ();
  if (!is_target(o)) return "none";
  if (!o.standing) return "top";
  const double bottom = o.position.z() - o.length / 2;
  for (const auto& s : w.shelves) {
    if (std::abs(sim::shelf_top_z(s) - bottom) > 0.02) continue;
    Eigen::Vector3d edge;
    double d = sim::distance_to_shelf_edge(s, o.position, &edge);
    if (d < 0) continue;
    if (edge_m) *edge_m = d;
    Eigen::Vector3d dir = o.position - edge;
    dir.z() = 0;
    if (approach_dir && dir.norm() > 1e-9) *approach_dir = dir.normalized();
    return d <= d_max_m ? "side" : "none";
  }
  return "none";
}

std::string default_graphs_dir() {
  if (const char* e = std::getenv("GRASPFLOW_GRAPHS"); e && *e) return e;
  for (const char* d : {"graphs", GF_MISSION_SOURCE_GRAPHS, GF_MISSION_INSTALL_GRAPHS})
    if (*d && fs::exists(fs::path(d) / "top_grasp.json")) return d;
  return "graphs";
}

std::string default_scripts_dir() {
  for (const char* d : {"scripts", GF_MISSION_SOURCE_SCRIPTS})
    if (*d && fs::exists(fs::path(d) / "plot_eval.py")) return d;
  return "";
}

void write_flight_plot(const sim::World& w, const MissionReport& rep, const std::string& path) {
  const auto& a = w.drone.scan_area;
  double xmin = std::min(a[0], w.drone.start.x()) - 0.6, xmax = std::max(a[2], w.drone.start.x()) + 0.6;
  double ymin = std::min(a[1], w.drone.start.y()) - 0.6, ymax = std::max(a[3], w.drone.start.y()) + 0.6;
  for (const auto& p : rep.path) {
    xmin = std::min(xmin, p.x() - 0.2), xmax = std::max(xmax, p.x() + 0.2);
    ymin = std::min(ymin, p.y() - 0.2), ymax = std::max(ymax, p.y() + 0.2);
  }
  const double scale = 800.0 / std::max(xmax - xmin, ymax - ymin);  // px per metre
  const int W = int((xmax - xmin) * scale) + 1, H = int((ymax - ymin) * scale) + 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x, double y) { return cv::Point(int((x - xmin) * scale), int((ymax - y) * scale)); };
  cv::rectangle(img, px(a[0], a[1]), px(a[2], a[3]), cv::Scalar(200, 200, 200), 1);
  for (const auto& s : w.shelves) {
    std::vector<cv::Point> poly;
    const double c = std::cos(s.yaw_deg * kDeg), sn = std::sin(s.yaw_deg * kDeg);
    for (auto [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      double dx = u * s.size.x() / 2, dy = v * s.size.y() / 2;
      poly.push_back(px(s.center.x() + c * dx - sn * dy, s.center.y() + sn * dx + c * dy));
    }
    cv::fillConvexPoly(img, poly, cv::Scalar(150, 180, 210));
  }
  for (std::size_t i = 1; i < rep.path.size(); ++i)
    cv::line(img, px(rep.path[i - 1].x(), rep.path[i - 1].y()), px(rep.path[i].x(), rep.path[i].y()),
             cv::Scalar(120, 60, 20), 1, cv::LINE_AA);
  for (const auto& o : w.objects) {
    cv::Scalar col = is_target(o) ? cv::Scalar(0, 0, 230) : cv::Scalar(o.color[2], o.color[1], o.color[0]);
    const ObjectReport* r = nullptr;
    for (const auto& ob : rep.objects)
      if (ob.id == o.id) r = &ob;
    cv::circle(img, px(o.position.x(), o.position.y()), 7, col, -1, cv::LINE_AA);
    std::string label =
        o.id + (r ? std::string(r->grasped ? " grasped (" : " left (") + r->decision + ")" : " -");
    cv::putText(img, label, px(o.position.x(), o.position.y()) + cv::Point(9, 4), cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  }
  cv::drawMarker(img, px(w.drone.start.x(), w.drone.start.y()), cv::Scalar(0, 150, 0), cv::MARKER_TRIANGLE_UP,
                 16, 2);
  cv::putText(img,
              fmt("top view: %d/%d grasped, %d collisions, %d revisits, %.0f s flight, %.1f m (odometry %s)",
                  rep.grasped, rep.graspable, rep.collisions, rep.revisits, rep.flight_time_s, rep.distance_m,
                  rep.odometry.c_str()),
              {8, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  fs::path tmp = p.parent_path() / (".tmp_" + p.filename().string());
  if (!cv::imwrite(tmp.string(), img)) throw std::runtime_error("cannot write `" + tmp.string() + "`");
  fs::rename(tmp, p);
}

Perception::Perception(PluginLoader& loader, const std::string& dir)
    : detect_(Graph::load((fs::path(dir) / "detect.json").string(), loader)),
      top_(Graph::load((fs::path(dir) / "top_grasp.json").string(), loader)),
      side_(Graph::load((fs::path(dir) / "side_grasp.json").string(), loader)) {}

nlohmann::json Perception::latency_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto* g : {&detect_, &top_, &side_})
    for (const auto& s : g->profiler().stats())
      if (s.calls > 0)
        j[g->spec().name + "." + s.node] = {
            {"p50", s.p50_us / 1000.0}, {"p99", s.p99_us / 1000.0}, {"calls", s.calls}};
  return j;
}

nlohmann::json MissionReport::to_json() const {
  nlohmann::json objs = nlohmann::json::array();
  for (const auto& o : objects) {
    Eigen::Vector3d d = o.grasp_point - o.truth;
    double depth = d.dot(o.approach_dir);
    nlohmann::json j = {{"id", o.id},
                        {"decision", o.decision},
                        {"truth_decision", o.truth_decision},
                        {"grasped", o.grasped},
                        {"retries", o.retries}};
    if (o.have_grasp) {
      j["grasp_err2d_cm"] = (d - depth * o.approach_dir).norm() * 100;
      j["grasp_err3d_cm"] = d.norm() * 100;
      j["grasp_point"] = {o.grasp_point.x(), o.grasp_point.y(), o.grasp_point.z()};
      j["exec_err2d_cm"] = o.exec_err2d_cm;
      j["exec_depth_err_cm"] = o.exec_depth_cm;
      j["gripper_axis_err_deg"] = o.axis_err_deg;
    } else {
      j["grasp_err2d_cm"] = nullptr;
      j["grasp_err3d_cm"] = nullptr;
    }
    if (o.yaw_err_deg >= 0) j["yaw_err_deg"] = o.yaw_err_deg;
    if (o.edge_distance_m >= 0) j["edge_distance_m"] = o.edge_distance_m;
    if (!o.reason.empty()) j["reason"] = o.reason;
    if (!o.overlays.empty()) j["overlays"] = o.overlays;
    objs.push_back(j);
  }
  return {{"graspable", graspable},
          {"grasped", grasped},
          {"collisions", collisions},
          {"revisits", revisits},
          {"flight_time_s", flight_time_s},
          {"distance_m", distance_m},
          {"windows", windows},
          {"odometry", odometry},
          {"gripper_margin_cm", gripper_margin_cm},
          {"collision_log", collision_log},
          {"objects", objs}};
}

// ------------------------------------------------------------------------------------------------------

struct Mission::Impl {
  struct View {  // one perception step
    sim::Frame frame;
    BodyPose est;
    Eigen::Isometry3d T_est_camera;
    gf::Frame out;
  };

  sim::World world;
  MissionConfig cfg;
  Perception& per;
  sim::Simulator sim;
  Drone drone;
  gf::Camera camera;
  ScanPlan scan;
  MissionReport rep;
  State state = State::TakeOff;
  std::size_t window = 0;
  int64_t tick = 0;
  int overlay_count = 0;
  double cruise_cam_z = 1.5;
  std::vector<Eigen::Vector3d> memory;
  std::map<std::string, int> processed;
  // The object being processed.
  ObjectReport cur;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // best current estimate of the object's position
  double view_height = 0;
  PlaneEdge edge;
  Grasp plan;
  double side_yaw = 0;
  bool cur_open = false;
  bool edge_refined = false;
  std::optional<Eigen::Vector3d> axis_from_above;

  Impl(const sim::World& w, MissionConfig c, Perception& p)
      : world(w),
        cfg(std::move(c)),
        per(p),
        sim(w, cfg.seed),
        drone(cfg.drone, start_pose(w, cfg.drone), cfg.seed * 7919 + 17, obstacles(w)),
        camera(sim.camera()) {
    camera.T_body_camera = cfg.drone.T_body_camera();
    if (cfg.gripper_margin_cm < 0) cfg.gripper_margin_cm = cfg.drone.odometry == Odometry::Noisy ? 6.0 : 2.0;
    cruise_cam_z = w.drone.scan_altitude_m;
    ScanConfig sc;
    sc.area = w.drone.scan_area;
    sc.altitude_m = cruise_cam_z;
    sc.overlap = cfg.scan_overlap;
    for (const auto& s : w.shelves)
      sc.coverage_height_m = std::max(sc.coverage_height_m, sim::shelf_top_z(s));
    sc.width_px = w.camera.width;
    sc.height_px = w.camera.height;
    sc.fx = w.camera.fx;
    sc.fy = w.camera.fy;
    scan = plan_lawnmower(sc);
    rep.odometry = to_string(cfg.drone.odometry);
    rep.gripper_margin_cm = cfg.gripper_margin_cm;
    rep.windows = int(scan.windows.size());
  }

  static BodyPose start_pose(const sim::World& w, const DroneModel& m) {
    BodyPose b;
    b.p = w.drone.start;
    b.p.z() = std::max(b.p.z(), 0.0) + m.body_half_extents_m.z();  // resting on its frame
    return b;
  }
  static std::vector<Obstacle> obstacles(const sim::World& w) {
    std::vector<Obstacle> o;
    for (std::size_t i = 0; i < w.shelves.size(); ++i)
      o.push_back(
          {"shelf " + std::to_string(i), w.shelves[i].center, w.shelves[i].size, w.shelves[i].yaw_deg});
    return o;
  }

  void log(const std::string& line) {
    rep.log.push_back(line);
    if (cfg.log) cfg.log(line);
  }
  void go(State next, const std::string& reason) {
    log(fmt("[%7.2f s] %-13s -> %-13s %s", drone.time_s(), to_string(state), to_string(next),
            reason.c_str()));
    state = next;
  }

  // Body pose that puts the camera at `cam` with heading `yaw` and mode roll `roll`.
  BodyPose body_for_camera(const Eigen::Vector3d& cam, double yaw, double roll) const {
    BodyPose b{Eigen::Vector3d::Zero(), yaw, roll};
    b.p = cam - b.T_world_body().linear() * cfg.drone.camera_offset_m;
    return b;
  }
  BodyPose body_for_gripper(const Eigen::Vector3d& g, double yaw, double roll) const {
    BodyPose b{Eigen::Vector3d::Zero(), yaw, roll};
    b.p = g - b.T_world_body().linear() * cfg.drone.gripper_offset_m;
    return b;
  }
  Eigen::Vector3d camera_position(const BodyPose& b) const { return drone.camera_from(b).translation(); }

  // Fly there horizontally first at the higher of the two altitudes, then vertically (never dives across a
  // shelf edge).
  void fly_safe(const BodyPose& to) {
    const BodyPose& from = drone.setpoint();
    double z = std::max(from.p.z(), to.p.z());
    std::vector<BodyPose> w;
    if (from.p.z() < z - 0.05) w.push_back({{from.p.x(), from.p.y(), z}, from.yaw, from.roll});
    if ((Eigen::Vector2d(from.p.x(), from.p.y()) - Eigen::Vector2d(to.p.x(), to.p.y())).norm() > 0.02 ||
        std::abs(to.yaw - from.yaw) > 1e-3)
      w.push_back({{to.p.x(), to.p.y(), z}, to.yaw, to.roll});
    w.push_back(to);
    drone.fly(w);
  }

  View perceive(Graph& g) {
    View v;
    v.est = drone.odometry();
    v.T_est_camera = drone.camera_from(v.est);
    const int64_t ts = drone.time_ns() + (++tick);
    v.frame = sim.render(drone.true_camera(), ts);
    gf::Pose pose{v.T_est_camera};
    v.out = g.run({{"rgb", Packet::make(gf::RgbImage{v.frame.rgb}, ts)},
                   {"depth", Packet::make(gf::DepthImage{v.frame.depth}, ts)},
                   {"camera", Packet::make(camera, ts)},
                   {"pose", Packet::make(pose, ts)}},
                  ts);
    return v;
  }

  // The overlay of a decision: blobs, centroid, cylinder axis, plane edge, grasp point, and the decision.
  void overlay(const View& v, const std::string& step, const std::string& text,
               const gf::Grasp* plan_override = nullptr) {
    if (cfg.out_dir.empty()) return;
    cv::Mat bgr;
    cv::cvtColor(v.frame.rgb, bgr, cv::COLOR_RGB2BGR);
    auto px = [&](const Eigen::Vector3d& p) -> std::optional<cv::Point> {
      auto q = sim::project(camera, v.T_est_camera, p);
      if (!q) return std::nullopt;
      return cv::Point(int(std::lround(q->x)), int(std::lround(q->y)));
    };
    if (const auto* b = output<Blobs>(v.out, "blobs")) {
      std::vector<std::vector<cv::Point>> cs;
      for (const auto& it : b->items) cs.push_back(it.contour);
      cv::drawContours(bgr, cs, -1, cv::Scalar(0, 255, 0), 1);
      for (const auto& it : b->items) cv::circle(bgr, it.center, 3, cv::Scalar(0, 255, 0), -1);
    }
    if (const auto* c = output<WorldPoint>(v.out, "centroid"); c && c->valid)
      if (auto q = px(c->p)) cv::drawMarker(bgr, *q, cv::Scalar(255, 255, 0), cv::MARKER_CROSS, 14, 2);
    if (const auto* c = output<Cylinder>(v.out, "cylinder"); c && c->valid) {
      auto a = px(c->center - c->axis * c->length_m / 2), b = px(c->center + c->axis * c->length_m / 2);
      if (a && b) cv::line(bgr, *a, *b, cv::Scalar(255, 0, 255), 2);
    }
    if (const auto* e = output<PlaneEdge>(v.out, "plane_edge"); e && e->valid)
      if (auto q = px(e->edge_point))
        cv::drawMarker(bgr, *q, cv::Scalar(255, 128, 0), cv::MARKER_DIAMOND, 14, 2);
    const gf::Grasp* g = plan_override ? plan_override : output<gf::Grasp>(v.out, "grasp");
    if (g && g->mode != gf::Grasp::None)
      if (auto q = px(g->point))
        cv::drawMarker(bgr, *q, cv::Scalar(0, 0, 255), cv::MARKER_TILTED_CROSS, 18, 2);
    cv::putText(bgr, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255), 2);
    cv::putText(bgr, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1);
    fs::path dir = fs::path(cfg.out_dir) / "overlays";
    fs::create_directories(dir);
    std::string name = fmt("%03d_%s_%s.png", ++overlay_count, cur.id.c_str(), step.c_str());
    fs::path tmp = dir / (".tmp_" + name);
    cv::imwrite(tmp.string(), bgr);
    fs::rename(tmp, dir / name);
    cur.overlays.push_back((fs::path("overlays") / name).string());
  }

  // Ground-truth object nearest to an estimate (within 0.3 m), or -1.
  int match(const Eigen::Vector3d& p) const {
    int best = -1;
    double bd = 0.3;
    for (std::size_t i = 0; i < world.objects.size(); ++i) {
      double d = (world.objects[i].position - p).norm();
      if (d < bd) bd = d, best = int(i);
    }
    return best;
  }

  void open_object(const Eigen::Vector3d& blob_point) {
    cur = ObjectReport{};
    cur_open = true;
    target = blob_point;
    view_height = cfg.approach_height_m;
    edge = PlaneEdge{};
    edge_refined = false;
    axis_from_above.reset();
    plan = gf::Grasp{};
    int k = match(blob_point);
    cur.id = k >= 0 ? world.objects[std::size_t(k)].id : "?";
  }
  void identify(const Eigen::Vector3d& estimate) {
    int k = match(estimate);
    if (k < 0) return;
    const auto& o = world.objects[std::size_t(k)];
    cur.id = o.id;
    cur.truth = o.position;
    cur.truth_decision = truth_decision(world, o, cfg.d_max_m, &cur.edge_distance_truth_m, &cur.approach_dir);
  }

  // A refused step: view again from a better pose (re-centred on the latest estimate, higher), at most
  // max_retries times; then the object is not graspable.
  void retry(State again, const std::string& why) {
    if (cur.retries >= cfg.max_retries) {
      cur.reason = why + fmt(" (after %d retries)", cur.retries);
      go(State::NotGraspable, cur.reason);
      return;
    }
    ++cur.retries;
    view_height += cfg.retry_climb_m;
    go(again == State::Classify ? State::Approach : again,
       "retry " + std::to_string(cur.retries) + "/" + std::to_string(cfg.max_retries) + ": " + why +
           fmt("; view again from %.2f m above", view_height));
    if (again != State::Classify) {
      Eigen::Vector3d cam = target + Eigen::Vector3d(0, 0, view_height);
      fly_safe(body_for_camera(cam, drone.setpoint().yaw, 0));
    }
  }

  void close_object() {
    if (!cur_open) return;
    cur_open = false;
    if (cur.id != "?" && processed[cur.id]++ > 0) {
      ++rep.revisits;
      log(fmt("             revisit: `%s` was processed before", cur.id.c_str()));
    }
    memory.push_back(cur.have_grasp ? cur.grasp_point : target);
    rep.objects.push_back(cur);
  }

  BodyPose window_pose(std::size_t i) const {
    const auto& w = scan.windows[i];
    return body_for_camera({w.x(), w.y(), cruise_cam_z}, 0, 0);
  }

  // ---- states -----------------------------------------------------------------------------------------

  void take_off() {
    BodyPose up = drone.setpoint();
    up.p.z() = body_for_camera({0, 0, cruise_cam_z}, 0, 0).p.z();
    drone.fly_to(up);
    go(State::Scan,
       fmt("at scan altitude %.2f m; %d windows over [%.2f, %.2f, %.2f, %.2f], footprint %.2f x %.2f m",
           cruise_cam_z, int(scan.windows.size()), world.drone.scan_area[0], world.drone.scan_area[1],
           world.drone.scan_area[2], world.drone.scan_area[3], scan.footprint_m.x(), scan.footprint_m.y()));
  }

  void scan_next() {
    if (window >= scan.windows.size()) {
      go(State::Return, "last window scanned");
      return;
    }
    fly_safe(window_pose(window));
    go(State::Detect, fmt("window %d/%d at (%.2f, %.2f)", int(window) + 1, int(scan.windows.size()),
                          scan.windows[window].x(), scan.windows[window].y()));
  }

  void detect() {
    View v = perceive(per.detect());
    const auto* blobs = output<Blobs>(v.out, "blobs");
    const auto* pts = output<Points>(v.out, "points");
    std::vector<Eigen::Vector3d> fresh;
    int seen = 0;
    if (blobs && pts) {
      for (std::size_t i = 0; i < pts->xyz.size(); ++i) {
        if (!pts->valid.empty() && !pts->valid[i]) continue;
        ++seen;
        const Eigen::Vector3d& p = pts->xyz[i];
        bool known = std::any_of(memory.begin(), memory.end(), [&](const Eigen::Vector3d& m) {
          return (m - p).head<2>().norm() < cfg.memory_radius_m;
        });
        if (!known) fresh.push_back(p);
      }
    }
    if (fresh.empty()) {
      std::string why =
          !blobs || blobs->items.empty()
              ? "no blob" + (blobs && !blobs->reason.empty() ? " (" + blobs->reason + ")" : std::string())
              : fmt("%d blob(s), all processed before", seen);
      ++window;
      go(State::Scan, why);
      return;
    }
    const Eigen::Vector3d here = drone.setpoint().p;
    std::sort(fresh.begin(), fresh.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return (a - here).head<2>().norm() < (b - here).head<2>().norm();
    });
    open_object(fresh.front());
    go(State::Approach,
       fmt("%d new blob(s) in view; nearest at %s", int(fresh.size()), vec3(fresh.front()).c_str()));
  }

  void approach() {
    Eigen::Vector3d cam = target + Eigen::Vector3d(0, 0, view_height);
    fly_safe(body_for_camera(cam, drone.setpoint().yaw, 0));
    go(State::Classify, fmt("camera %.2f m above the blob at %s", view_height, vec3(target).c_str()));
  }

  void classify() {
    // The back-projected blob centre in this view (the blob nearest the image centre).
    View d = perceive(per.detect());
    if (const auto* pts = output<Points>(d.out, "points"); pts) {
      const auto* blobs = output<Blobs>(d.out, "blobs");
      double best = 1e18;
      for (std::size_t i = 0; blobs && i < pts->xyz.size() && i < blobs->items.size(); ++i) {
        if (!pts->valid.empty() && !pts->valid[i]) continue;
        cv::Point2d c = blobs->items[i].center - cv::Point2d(camera.cx, camera.cy);
        if (c.dot(c) < best) best = c.dot(c), cur.blob_center = pts->xyz[i], cur.have_blob = true;
      }
    }
    View v = perceive(per.top());
    const auto* cls = output<BlobClass>(v.out, "class");
    const auto* ver = output<Verdict>(v.out, "verdict");
    const auto* cen = output<WorldPoint>(v.out, "centroid");
    const auto* g = output<gf::Grasp>(v.out, "grasp");
    if (cen && cen->valid) {
      target = cen->p;
      identify(cen->p);
      if (!cur.have_initial) cur.initial_centroid = cen->p, cur.have_initial = true;
    } else if (cur.have_blob) {
      identify(cur.blob_center);
    }
    std::string cname = cls ? to_string(cls->kind) : "unknown";
    overlay(v, "classify", "classify: " + cname + (ver && !ver->ok ? " | verify: " + ver->reason : ""));
    if (ver && !ver->ok) return retry(State::Classify, "verify refused: " + ver->reason);
    if (!cls || cls->kind == BlobClass::Unknown)
      return retry(State::Classify, "class unknown" + (cls ? ": " + cls->reason : std::string()));
    if (cls->kind == BlobClass::Lying) {
      if (!g || g->mode != gf::Grasp::Top)
        return retry(State::Classify, "no top grasp: " + (g ? g->reason : std::string("no plan")));
      plan = *g;
      target = g->point;
      go(State::TopAlign,
         fmt("lying (circularity %.2f); cylinder yaw %.1f deg", cls->circularity, g->yaw_deg));
    } else {
      go(State::SideEdge, fmt("standing (circularity %.2f)", cls->circularity));
    }
  }

  double nearest_equivalent_yaw(double yaw) const {
    const double now = drone.setpoint().yaw;
    return now + std::remainder(yaw - now, kPi);  // a gripper is symmetric: yaw and yaw + 180 are the same
  }

  void top_align() {
    double yaw = nearest_equivalent_yaw(plan.yaw_deg * kDeg);
    Eigen::Vector3d cam = target + Eigen::Vector3d(0, 0, view_height);
    fly_safe(body_for_camera(cam, yaw, 0));
    go(State::TopPlan, fmt("gripper axis on the cylinder axis: yaw %.1f deg, camera above %s", yaw / kDeg,
                           vec3(target).c_str()));
  }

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
    double yaw_deg() const { return std::atan2(yaw2.y(), yaw2.x()) / 2 / kDeg; }
    double cyl_yaw_deg() const { return std::atan2(cyl_yaw2y, cyl_yaw2x) / 2 / kDeg; }
    void add(const gf::Grasp& g) {
      if (ok++ == 0) first = g;
      point += g.point;
      yaw2 += Eigen::Vector2d(std::cos(2 * g.yaw_deg * kDeg), std::sin(2 * g.yaw_deg * kDeg));
    }
    gf::Grasp result() const {
      gf::Grasp g = first;
      g.point = point / ok;
      g.yaw_deg = yaw_deg();
      return g;
    }
  };

  void top_plan() {
    Fused f;
    for (int i = 0; i < std::max(1, cfg.plan_frames); ++i) {
      if (i > 0) drone.hover(cfg.plan_frame_gap_s);
      View v = perceive(per.top());
      const auto* g = output<gf::Grasp>(v.out, "grasp");
      const auto* ver = output<Verdict>(v.out, "verdict");
      const auto* cyl = output<Cylinder>(v.out, "cylinder");
      if (i == 0)
        overlay(v, "top_plan",
                g ? std::string("top plan: ") + to_string(g->mode) + " " + g->reason : "top plan");
      ++f.n;
      if (ver && !ver->ok) {
        if (f.refusal.empty()) f.refusal = "verify refused: " + ver->reason;
      } else if (!g || g->mode != gf::Grasp::Top) {
        if (f.refusal.empty()) f.refusal = "no top grasp: " + (g ? g->reason : std::string("no plan"));
      } else {
        f.add(*g);
        if (cyl && cyl->valid) {
          f.cyl_yaw2x += std::cos(2 * cyl->yaw_deg * kDeg), f.cyl_yaw2y += std::sin(2 * cyl->yaw_deg * kDeg);
          ++f.cyl;
        }
      }
    }
    if (!f.accepted()) return retry(State::TopAlign, f.refusal);
    plan = f.result();
    cur.decision = "top";
    cur.grasp_point = plan.point;
    cur.have_grasp = true;
    identify(plan.point);
    if (f.cyl > 0) {
      int k = match(plan.point);
      if (k >= 0) cur.yaw_err_deg = yaw_diff_deg(f.cyl_yaw_deg(), world.objects[std::size_t(k)].yaw_deg);
    }
    go(State::Grasp, fmt("top grasp at %s, yaw %.1f deg (%s, %d/%d views)", vec3(plan.point).c_str(),
                         plan.yaw_deg, plan.point_source.c_str(), f.ok, f.n));
  }

  void side_edge() {
    View v = perceive(per.side());
    // (the plane edge is computed about the blob nearest the image centre: blob 0 is the largest, and after
    // the outward shift the object is still the only red blob in view)
    const auto* e = output<PlaneEdge>(v.out, "plane_edge");
    const auto* g = output<gf::Grasp>(v.out, "grasp");
    const auto* cen = output<WorldPoint>(v.out, "centroid");
    if (cen && cen->valid) target = cen->p;
    overlay(v, "side_edge",
            e && e->valid ? fmt("edge %.3f m, %s", e->distance_m, e->feasible ? "feasible" : "too far")
                          : "edge: " + (e ? e->reason : std::string("none")));
    if (!e || !e->valid)
      return retry(State::SideEdge, "no shelf edge: " + (e ? e->reason : std::string("none")));
    // From straight above, a standing object's silhouette can overhang a shelf edge it stands close to,
    // and the edge then bends round it. Look again once from a pose shifted outwards (past the object,
    // towards the edge just found), from where the edge is in view beside the object.
    if (!edge_refined && e->distance_m <= cfg.d_max_m + 0.05) {
      edge_refined = true;
      axis_from_above = cen && cen->valid ? std::optional<Eigen::Vector3d>(cen->p) : std::nullopt;
      Eigen::Vector3d out = e->outward;
      out.z() = 0;
      if (out.norm() > 1e-9) out.normalize();
      Eigen::Vector3d cam = target + out * cfg.edge_view_offset_m;
      cam.z() = target.z() + view_height;
      go(State::SideEdge,
         fmt("edge %.3f m; look again from %.2f m outwards so the object does not hide the edge",
             e->distance_m, cfg.edge_view_offset_m));
      fly_safe(body_for_camera(cam, drone.setpoint().yaw, 0));
      return;
    }
    edge = *e;
    // The edge line comes from the outward view; the object's axis from the view straight above (there the
    // centroid is the top cap's, on the axis; from the side, the wall pulls the blob centre outwards).
    if (axis_from_above) {
      Eigen::Vector3d d = edge.edge_point - *axis_from_above;
      d.z() = 0;
      Eigen::Vector3d out = edge.outward;
      out.z() = 0;
      if (out.norm() > 1e-9) {
        edge.distance_m = std::max(0.0, d.dot(out.normalized()));
        edge.feasible = edge.distance_m <= cfg.d_max_m;
      }
    }
    cur.edge_distance_m = edge.distance_m;
    // Approach yaw error: against the true direction from the nearest edge to the object.
    if (cur.id != "?") {
      double truth = std::atan2(cur.approach_dir.y(), cur.approach_dir.x()) / kDeg;
      cur.yaw_err_deg = std::abs(std::remainder(e->approach_yaw_deg - truth, 360.0));
    }
    if (!edge.feasible) {
      cur.reason = fmt("edge distance %.3f m > d_max %.2f m", edge.distance_m, cfg.d_max_m);
      go(State::NotGraspable, cur.reason);
      return;
    }
    if (g && g->mode == gf::Grasp::Side) plan = *g;
    side_yaw = e->approach_yaw_deg * kDeg;
    go(State::SideApproach,
       fmt("edge %.3f m <= d_max %.2f m; approach pose %s, yaw %.1f deg", edge.distance_m, cfg.d_max_m,
           vec3(e->approach.translation()).c_str(), e->approach_yaw_deg));
  }

  // The side-approach body pose: camera at object height, `extra` metres higher.
  BodyPose side_pose(double roll, double extra) const {
    Eigen::Vector3d cam = edge.approach.translation();
    // Camera at the object's mid-height: halfway between the support and the top seen from above.
    cam.z() = 0.5 * (edge.support_height_m + target.z()) + extra;
    BodyPose b = body_for_camera(cam, side_yaw, roll);
    return b;
  }

  void side_approach() {
    fly_safe(side_pose(0, 0));
    go(State::SideClimb, "at the approach pose, object height, tricopter mode");
  }
  void side_climb() {
    drone.fly_to(side_pose(0, cfg.side_climb_m));
    go(State::SideRoll, fmt("climbed %.1f m", cfg.side_climb_m));
  }
  void side_roll() {
    drone.fly_to(side_pose(kPi / 2, cfg.side_climb_m));
    go(State::SideFace, "rolled 90 deg: horizontal mode, camera looking forward");
  }
  void side_face() {
    drone.fly_to(side_pose(kPi / 2, cfg.side_climb_m));
    go(State::SideDescend, fmt("facing the object, yaw %.1f deg", side_yaw / kDeg));
  }
  void side_descend() {
    drone.fly_to(side_pose(kPi / 2, 0));
    go(State::SidePlan, "descended to object height");
  }

  void side_plan() {
    Fused f;
    const WorldPoint* last_centroid = nullptr;
    WorldPoint centroid_copy;
    for (int i = 0; i < std::max(1, cfg.plan_frames); ++i) {
      if (i > 0) drone.hover(cfg.plan_frame_gap_s);
      View v = perceive(per.side());
      const auto* cen = output<WorldPoint>(v.out, "centroid");
      const auto* cyl = output<Cylinder>(v.out, "cylinder");
      const auto* ver = output<Verdict>(v.out, "verdict");
      // The forward view cannot see the shelf top (grazing); the edge comes from the view from above.
      PoseEstimatorInputs in;
      in.cls.kind = BlobClass::Standing;
      in.plane_edge = edge;
      if (cen) in.centroid = *cen;
      if (cyl) in.cylinder = *cyl;
      if (ver) in.verdict = *ver;
      in.camera_position = v.T_est_camera.translation();
      gf::Grasp g = estimate_grasp(in, PoseEstimatorConfig{});
      if (i == 0)
        overlay(v, "side_plan", std::string("side plan: ") + to_string(g.mode) + " " + g.reason, &g);
      if (cen && cen->valid) centroid_copy = *cen, last_centroid = &centroid_copy;
      ++f.n;
      if (g.mode == gf::Grasp::Side)
        f.add(g);
      else if (f.refusal.empty())
        f.refusal = g.reason;
    }
    if (!f.accepted()) {
      if (last_centroid) {
        // Re-aim at the centroid: face it from the approach distance.
        Eigen::Vector3d d = last_centroid->p - drone.setpoint().p;
        side_yaw = std::atan2(d.y(), d.x());
        target = last_centroid->p;
      }
      if (cur.retries >= cfg.max_retries) {
        cur.reason =
            "no side grasp from the forward view: " + f.refusal + fmt(" (after %d retries)", cur.retries);
        go(State::NotGraspable, cur.reason);
        return;
      }
      ++cur.retries;
      go(State::SidePlan, "retry " + std::to_string(cur.retries) + "/" + std::to_string(cfg.max_retries) +
                              ": " + f.refusal + "; re-aimed at the centroid");
      drone.fly_to(side_pose(kPi / 2, 0));
      return;
    }
    plan = f.result();
    plan.yaw_deg = f.first.yaw_deg;  // the approach yaw, from the edge
    cur.decision = "side";
    cur.grasp_point = plan.point;
    cur.have_grasp = true;
    identify(plan.point);
    go(State::Grasp, fmt("side grasp at %s (%s, %d/%d views)", vec3(plan.point).c_str(),
                         plan.point_source.c_str(), f.ok, f.n));
  }

  void grasp() {
    const bool side = cur.decision == "side";
    const double roll = side ? kPi / 2 : 0;
    const double yaw = side ? drone.setpoint().yaw : nearest_equivalent_yaw(plan.yaw_deg * kDeg);
    BodyPose at = body_for_gripper(plan.point, yaw, roll);
    if (side) {
      drone.fly_to(at);
    } else {
      BodyPose above = at;
      above.p.z() += 0.25;
      drone.fly({above, at});
    }
    drone.hover(0.5);
    // Execution: the arm puts the gripper on the plan in the odometry frame, so it lands off by the
    // odometry error; judged against the ground truth.
    BodyPose est = drone.odometry(), tru = drone.true_pose();
    Eigen::Vector3d gripper = plan.point + (tru.p - est.p);
    Eigen::Vector3d e = gripper - cur.truth;
    double depth = e.dot(cur.approach_dir);
    double e2d = (e - depth * cur.approach_dir).norm();
    Eigen::Vector3d axis = tru.T_world_body().linear().col(0);
    int k = match(cur.truth);
    Eigen::Vector3d cyl_axis =
        k >= 0 ? sim::object_axis(world.objects[std::size_t(k)]) : Eigen::Vector3d::UnitX();
    double ang = line_angle_deg(axis, cyl_axis);
    cur.exec_err2d_cm = e2d * 100;
    cur.exec_depth_cm = depth * 100;
    cur.axis_err_deg = ang;
    const double margin = cfg.gripper_margin_cm / 100;
    std::vector<std::string> fail;
    if (cur.id == "?" || !is_target(world.objects[std::size_t(std::max(k, 0))]))
      fail.push_back("no red cylinder there");
    if (e2d > margin)
      fail.push_back(fmt("error across the approach %.1f cm > margin %.1f cm", e2d * 100, margin * 100));
    if (std::abs(depth) > cfg.drone.arm_compensation_m + margin)
      fail.push_back(fmt("approach-depth error %.1f cm > %.1f cm", depth * 100,
                         (cfg.drone.arm_compensation_m + margin) * 100));
    if (ang > cfg.gripper_axis_tol_deg)
      fail.push_back(
          fmt("gripper axis %.1f deg off the cylinder axis > %.0f deg", ang, cfg.gripper_axis_tol_deg));
    cur.grasped = fail.empty();
    std::string why;
    for (const auto& f : fail) why += (why.empty() ? "" : "; ") + f;
    if (!cur.grasped) cur.reason = why;
    go(State::Leave, cur.grasped ? fmt("grasped `%s`: error %.1f cm across, %.1f cm deep, axis %.1f deg",
                                       cur.id.c_str(), e2d * 100, depth * 100, ang)
                                 : "grasp failed: " + why);
  }

  void not_graspable() { go(State::Leave, "marked `" + cur.id + "` not graspable"); }

  void leave() {
    close_object();
    BodyPose sp = drone.setpoint();
    if (sp.roll > 1e-3) {
      drone.fly_to(side_pose(kPi / 2, 0));                 // back off to the approach pose
      drone.fly_to(side_pose(kPi / 2, cfg.side_climb_m));  // climb
      drone.fly_to(side_pose(0, cfg.side_climb_m));        // roll back into tricopter mode
    } else {
      BodyPose up = sp;
      up.p.z() = std::max(up.p.z(), target.z() + 0.4);
      drone.fly_to(up);
    }
    fly_safe(window_pose(std::min(window, scan.windows.size() - 1)));
    go(State::Detect, "back at the scan window, tricopter mode");
  }

  void go_home() {
    BodyPose home = body_for_camera({0, 0, cruise_cam_z}, 0, 0);
    home.p.x() = world.drone.start.x();
    home.p.y() = world.drone.start.y();
    fly_safe(home);
    go(State::Land, "above the start");
  }
  void land() {
    BodyPose down = drone.setpoint();
    down.p.z() = start_pose(world, cfg.drone).p.z();
    drone.fly_to(down);
    go(State::Done, "landed");
  }

  MissionReport run() {
    log(fmt("mission: %d objects in the world, odometry %s, gripper margin %.1f cm",
            int(world.objects.size()), to_string(cfg.drone.odometry), cfg.gripper_margin_cm));
    if (cfg.drone.odometry == Odometry::Noisy) log(cfg.drone.describe());
    int steps = 0;
    while (state != State::Done) {
      if (++steps > 5000)
        throw std::runtime_error("mission: state machine did not terminate (5000 transitions)");
      switch (state) {
        case State::TakeOff:
          take_off();
          break;
        case State::Scan:
          scan_next();
          break;
        case State::Detect:
          detect();
          break;
        case State::Approach:
          approach();
          break;
        case State::Classify:
          classify();
          break;
        case State::TopAlign:
          top_align();
          break;
        case State::TopPlan:
          top_plan();
          break;
        case State::SideEdge:
          side_edge();
          break;
        case State::SideApproach:
          side_approach();
          break;
        case State::SideClimb:
          side_climb();
          break;
        case State::SideRoll:
          side_roll();
          break;
        case State::SideFace:
          side_face();
          break;
        case State::SideDescend:
          side_descend();
          break;
        case State::SidePlan:
          side_plan();
          break;
        case State::Grasp:
          grasp();
          break;
        case State::NotGraspable:
          not_graspable();
          break;
        case State::Leave:
          leave();
          break;
        case State::Return:
          go_home();
          break;
        case State::Land:
          land();
          break;
        case State::Done:
          break;
      }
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
    if (rep.objects.empty()) log("mission: found nothing to grasp; flew the whole scan and landed");
    log(
        fmt("mission: %d/%d graspable objects grasped, %d processed, %d collisions, %d revisits, %.1f s "
            "flight, %.1f m",
            rep.grasped, rep.graspable, int(rep.objects.size()), rep.collisions, rep.revisits,
            rep.flight_time_s, rep.distance_m));
    return rep;
  }
};

Mission::Mission(const sim::World& world, MissionConfig cfg, Perception& perception)
    : impl_(std::make_unique<Impl>(world, std::move(cfg), perception)) {}
Mission::~Mission() = default;
MissionReport Mission::run() {
  return impl_->run();
}

}  // namespace gf::mission
