#include "graspflow/mission/eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

namespace gf::mission {
namespace {

std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

struct Err {
  bool ok = false;
  Eigen::Vector3d d = Eigen::Vector3d::Zero();  // estimate - truth, world
  double e2d = 0, e3d = 0, p1 = 0, p2 = 0;      // p1, p2: the planar components (top: x, y; side: lateral, z)
};

Err error_of(bool have, const Eigen::Vector3d& est, const Eigen::Vector3d& truth, const Eigen::Vector3d& a,
             Protocol p) {
  Err e;
  if (!have) return e;
  e.ok = true;
  e.d = est - truth;
  double depth = e.d.dot(a);
  e.e2d = (e.d - depth * a).norm();
  e.e3d = e.d.norm();
  if (p == Protocol::Top) {
    e.p1 = e.d.x();
    e.p2 = e.d.y();
  } else {
    Eigen::Vector3d lat = Eigen::Vector3d::UnitZ().cross(a);
    if (lat.norm() > 1e-9) lat.normalize();
    e.p1 = e.d.dot(lat);
    e.p2 = e.d.z();
  }
  return e;
}

struct Stat {
  int n = 0;
  double sum = 0, max = 0;
  void add(double v) {
    ++n;
    sum += v;
    max = std::max(max, v);
  }
  double mean() const { return n ? sum / n : 0; }
  nlohmann::json json() const {
    if (!n) return {{"mean", nullptr}, {"max", nullptr}, {"n", 0}};
    return {{"mean", mean()}, {"max", max}, {"n", n}};
  }
};

// The reference's figures (DESIGN.md section 6); NaN where it reports none.
struct Reference {
  double grasp2d = NAN, grasp3d = NAN, yaw_mean = NAN, yaw_max = NAN, edge_max_cm = NAN;
  std::string decisions = "-";
};
Reference reference(Protocol p, Odometry o) {
  Reference r;
  if (p == Protocol::Top) {
    r.grasp2d = o == Odometry::Noisy ? 5.27 : 0.99;
    r.grasp3d = o == Odometry::Noisy ? NAN : 3.97;
    r.yaw_mean = 0.12;
    r.yaw_max = 0.4;
  } else {
    r.grasp2d = o == Odometry::Noisy ? 2.19 : 0.17;
    r.grasp3d = o == Odometry::Noisy ? NAN : 3.28;
    r.yaw_mean = 2.5;
    r.edge_max_cm = 0.8;
    r.decisions = "48/50";
  }
  return r;
}

std::string num(double v) {
  return std::isnan(v) ? "      -" : fmt("%7.2f", v);
}

}  // namespace

const char* to_string(Protocol p) {
  return p == Protocol::Side ? "side" : "top";
}

Protocol parse_protocol(const std::string& s) {
  if (s == "top") return Protocol::Top;
  if (s == "side") return Protocol::Side;
  throw std::invalid_argument("unknown protocol `" + s + "` (choices: top, side)");
}

sim::World make_trial_world(Protocol p, uint64_t seed, int trial) {
  std::mt19937_64 rng(seed * 1000003ull + uint64_t(trial) * 7919ull + (p == Protocol::Side ? 17 : 3));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  sim::World w;
  w.file = fmt("<%s trial %d, seed %llu>", to_string(p), trial, (unsigned long long)seed);
  w.camera.depth_noise = sim::DepthNoise::Kinect;
  w.drone.start = {0, 0, 0};
  sim::Object o;
  o.id = "cylinder";
  o.shape = sim::Shape::Cylinder;
  o.color = {200, 30, 30};
  o.radius = 0.04;
  o.length = 0.20;
  if (p == Protocol::Top) {
    o.standing = false;
    o.position = {0.8 + 0.4 * u(rng), 0.8 + 0.4 * u(rng), o.radius};
    o.yaw_deg = -90 + 180 * u(rng);
    w.drone.scan_altitude_m = 1.5;
    w.drone.scan_area = {0.7, 0.7, 1.3, 1.3};
  } else {
    sim::Shelf s;
    s.center = {1.6, 1.0, 0.4};
    s.size = {0.5, 1.2, 0.8};
    w.shelves.push_back(s);
    const double front = s.center.x() - s.size.x() / 2;  // the edge facing the start
    o.standing = true;
    o.position = {front + o.radius + (s.size.x() / 2 - o.radius) * u(rng), 0.6 + 0.8 * u(rng),
                  s.center.z() + s.size.z() / 2 + o.length / 2};
    w.drone.scan_altitude_m = 1.8;
    w.drone.scan_area = {1.3, 0.7, 1.9, 1.3};
  }
  w.objects.push_back(o);
  return w;
}

EvalReport run_eval(const EvalConfig& cfg, Perception& per) {
  if (cfg.trials <= 0) throw std::invalid_argument("eval: --trials must be at least 1");
  EvalReport rep;
  rep.cfg = cfg;
  DroneModel model;
  model.odometry = cfg.odometry;
  rep.drone_model = model.describe();
  std::vector<int> run = cfg.only;
  if (run.empty())
    for (int t = 0; t < cfg.trials; ++t) run.push_back(t);
  const auto t0 = std::chrono::steady_clock::now();
  int done = 0;
  for (int t : run) {
    if (t < 0 || t >= cfg.trials)
      throw std::invalid_argument(fmt("eval: trial %d is not in 0..%d", t, cfg.trials - 1));
    sim::World w = make_trial_world(cfg.protocol, cfg.seed, t);
    MissionConfig mc;
    mc.drone = model;
    mc.seed = cfg.seed * 100003ull + uint64_t(t);
    MissionReport mr = Mission(w, mc, per).run();
    TrialResult r;
    r.trial = t;
    const sim::Object& o = w.objects.front();
    r.object_id = o.id;
    r.truth = o.position;
    r.truth_yaw_deg = o.yaw_deg;
    r.truth_decision = truth_decision(w, o, mc.d_max_m, &r.truth_edge_m);
    r.collisions = mr.collisions;
    r.flight_time_s = mr.flight_time_s;
    for (const auto& ob : mr.objects) {
      if (ob.id != o.id) continue;
      r.processed = true;
      r.object = ob;
      r.decision = ob.decision;
      r.grasped = r.grasped || ob.grasped;
      break;
    }
    if (!r.processed)
      r.no_plan = "object not detected during the scan";
    else if (!r.object.have_grasp && r.truth_decision != "none")
      r.no_plan = r.object.reason.empty() ? "no plan" : r.object.reason;
    rep.trials.push_back(r);
    if (cfg.progress) cfg.progress(++done, int(run.size()));
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.latency_ms = per.latency_json();
  return rep;
}

namespace {
struct Summary {
  Stat blob2d, blob3d, init2d, init3d, grasp2d, grasp3d, yaw, edge_cm;
  int correct = 0, total = 0, ok = 0, due = 0, collisions = 0;
};
Summary summarize(const EvalReport& rep) {
  Summary s;
  for (const auto& r : rep.trials) {
    const auto& o = r.object;
    Eigen::Vector3d a = r.processed ? o.approach_dir : -Eigen::Vector3d::UnitZ();
    Err b = error_of(r.processed && o.have_blob, o.blob_center, r.truth, a, rep.cfg.protocol);
    Err i = error_of(r.processed && o.have_initial, o.initial_centroid, r.truth, a, rep.cfg.protocol);
    Err g = error_of(r.processed && o.have_grasp, o.grasp_point, r.truth, a, rep.cfg.protocol);
    if (b.ok) s.blob2d.add(b.e2d * 100), s.blob3d.add(b.e3d * 100);
    if (i.ok) s.init2d.add(i.e2d * 100), s.init3d.add(i.e3d * 100);
    if (g.ok) s.grasp2d.add(g.e2d * 100), s.grasp3d.add(g.e3d * 100);
    if (r.processed && o.yaw_err_deg >= 0) s.yaw.add(o.yaw_err_deg);
    if (r.processed && o.edge_distance_m >= 0 && r.truth_edge_m >= 0)
      s.edge_cm.add(std::abs(o.edge_distance_m - r.truth_edge_m) * 100);
    ++s.total;
    if (r.decision == r.truth_decision) ++s.correct;
    if (r.truth_decision != "none") {
      ++s.due;
      if (r.grasped) ++s.ok;
    }
    s.collisions += r.collisions;
  }
  return s;
}
}  // namespace

nlohmann::json EvalReport::to_json() const {
  Summary s = summarize(*this);
  nlohmann::json no_plan = nlohmann::json::array();
  for (const auto& r : trials)
    if (!r.no_plan.empty()) no_plan.push_back({{"trial", r.trial}, {"reason", r.no_plan}});
  nlohmann::json j = {{"protocol", to_string(cfg.protocol)},
                      {"trials", int(trials.size())},
                      {"odometry", to_string(cfg.odometry)},
                      {"seed", cfg.seed},
                      {"drone_model", drone_model},
                      {"blob_center", {{"err2d_cm", s.blob2d.json()}, {"err3d_cm", s.blob3d.json()}}},
                      {"initial_centroid", {{"err2d_cm", s.init2d.json()}, {"err3d_cm", s.init3d.json()}}},
                      {"grasp_centroid", {{"err2d_cm", s.grasp2d.json()}, {"err3d_cm", s.grasp3d.json()}}},
                      {"yaw_err_deg", s.yaw.json()},
                      {"decisions", {{"correct", s.correct}, {"total", s.total}}},
                      {"grasp_success", {{"ok", s.ok}, {"total", s.due}}},
                      {"collisions", s.collisions},
                      {"no_plan", no_plan}};
  if (cfg.protocol == Protocol::Side) j["edge_distance_err_cm"] = s.edge_cm.json();
  return j;
}

nlohmann::json EvalReport::timing_json() const {
  return {{"wall_s", wall_s},
          {"trials_per_min", wall_s > 0 ? 60.0 * double(trials.size()) / wall_s : 0.0},
          {"latency_ms", latency_ms}};
}

std::string EvalReport::table() const {
  Summary s = summarize(*this);
  Reference ref = reference(cfg.protocol, cfg.odometry);
  std::ostringstream o;
  o << fmt("graspflow eval: protocol %s, %d trials, odometry %s, seed %llu\n", to_string(cfg.protocol),
           int(trials.size()), to_string(cfg.odometry), (unsigned long long)cfg.seed);
  if (cfg.odometry == Odometry::Noisy) o << drone_model << "\n";
  o << fmt("%-34s %7s %7s   %7s %7s\n", "", "mean", "max", "ref", "ref max");
  auto row = [&](const char* name, const Stat& st, double rmean, double rmax) {
    o << fmt("%-34s %s %s   %s %s   (n=%d)\n", name, st.n ? num(st.mean()).c_str() : num(NAN).c_str(),
             st.n ? num(st.max).c_str() : num(NAN).c_str(), num(rmean).c_str(), num(rmax).c_str(), st.n);
  };
  const char* across = cfg.protocol == Protocol::Top ? "2D xy" : "2D lateral+vertical";
  row(fmt("blob centre %s (cm)", across).c_str(), s.blob2d, NAN, NAN);
  row("blob centre 3D (cm)", s.blob3d, NAN, NAN);
  row(fmt("initial centroid %s (cm)", across).c_str(), s.init2d, NAN, NAN);
  row("initial centroid 3D (cm)", s.init3d, NAN, NAN);
  row(fmt("grasp centroid %s (cm)", across).c_str(), s.grasp2d, ref.grasp2d, NAN);
  row("grasp centroid 3D (cm)", s.grasp3d, ref.grasp3d, NAN);
  row(cfg.protocol == Protocol::Top ? "cylinder yaw error (deg)" : "approach yaw error (deg)", s.yaw,
      ref.yaw_mean, ref.yaw_max);
  if (cfg.protocol == Protocol::Side) row("edge distance error (cm)", s.edge_cm, NAN, ref.edge_max_cm);
  o << fmt("%-34s %d/%d   (reference %s)\n", "decisions correct", s.correct, s.total, ref.decisions.c_str());
  o << fmt("%-34s %d/%d\n", "grasps succeeded (of those due)", s.ok, s.due);
  o << fmt("%-34s %d\n", "collisions", s.collisions);
  int np = 0;
  for (const auto& r : trials)
    if (!r.no_plan.empty()) {
      if (np++ < 8) o << fmt("  no plan, trial %d: %s\n", r.trial, r.no_plan.c_str());
    }
  if (np > 8) o << fmt("  ... %d trials without a plan in all\n", np);
  return o.str();
}

std::string EvalReport::csv() const {
  std::ostringstream o;
  o << "trial,truth_x,truth_y,truth_z,truth_yaw_deg,truth_edge_m,truth_decision,decision,grasped";
  for (const char* k : {"blob", "initial", "grasp"})
    for (const char* c : {"dx", "dy", "dz", "p1", "p2", "err2d", "err3d"}) o << "," << k << "_" << c << "_cm";
  o << ",yaw_err_deg,edge_err_cm,retries,collisions,flight_time_s,reason\n";
  for (const auto& r : trials) {
    const auto& ob = r.object;
    Eigen::Vector3d a = r.processed ? ob.approach_dir : -Eigen::Vector3d::UnitZ();
    o << fmt("%d,%.4f,%.4f,%.4f,%.3f,%.4f,%s,%s,%d", r.trial, r.truth.x(), r.truth.y(), r.truth.z(),
             r.truth_yaw_deg, r.truth_edge_m, r.truth_decision.c_str(), r.decision.c_str(), int(r.grasped));
    for (auto [have, est] :
         {std::pair{ob.have_blob, ob.blob_center}, std::pair{ob.have_initial, ob.initial_centroid},
          std::pair{ob.have_grasp, ob.grasp_point}}) {
      Err e = error_of(r.processed && have, est, r.truth, a, cfg.protocol);
      if (!e.ok) {
        o << ",,,,,,,";
        continue;
      }
      o << fmt(",%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", e.d.x() * 100, e.d.y() * 100, e.d.z() * 100, e.p1 * 100,
               e.p2 * 100, e.e2d * 100, e.e3d * 100);
    }
    o << (r.processed && ob.yaw_err_deg >= 0 ? fmt(",%.4f", ob.yaw_err_deg) : std::string(","));
    o << (r.processed && ob.edge_distance_m >= 0 && r.truth_edge_m >= 0
              ? fmt(",%.3f", std::abs(ob.edge_distance_m - r.truth_edge_m) * 100)
              : std::string(","));
    std::string reason = !r.no_plan.empty() ? r.no_plan : ob.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '"', '\'');
    o << fmt(",%d,%d,%.2f,\"%s\"\n", r.processed ? ob.retries : 0, r.collisions, r.flight_time_s,
             reason.c_str());
  }
  return o.str();
}

}  // namespace gf::mission
