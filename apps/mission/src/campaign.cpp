// The mission campaign: fly every world (in worker threads, each with its own perception), score each
// object against the truth, tally the figures in trial order.
#include "graspflow/mission/campaign.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "graspflow/stages/sim/world_gen.hpp"

namespace gf::mission {
namespace {

std::string fmt(const char* f, auto... args) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

std::string one_line(std::string s) {
  for (std::size_t k; (k = s.find('\n')) != std::string::npos;) s.replace(k, 1, " | ");
  return s;
}

bool red(const sim::Color& c) {
  return c[0] > 150 && c[1] < 90 && c[2] < 90;
}

// The truth of every object of a world, before flying.
std::vector<CampaignObject> truth_rows(const sim::World& w, const DroneModel& model, double d_max_m) {
  std::vector<CampaignObject> rows;
  for (const auto& o : w.objects) {
    CampaignObject r;
    r.id = o.id;
    r.shape = sim::to_string(o.shape);
    r.color = red(o.color) ? "red" : "other";
    r.standing = o.shape == sim::Shape::Cylinder && o.standing;
    r.truth_decision = truth_decision(w, o, d_max_m, &r.edge_m);
    r.furniture_m = w.shelves.empty() ? -1 : sim::distance_to_furniture(w, o.position);
    if (r.truth_decision != "none") r.pose_clear_m = grasp_pose_clearance(w, o, model, d_max_m);
    r.reason = "not processed";
    rows.push_back(r);
  }
  return rows;
}

// What the mission did with each object: its reports grouped by the truth id they matched.
void score(const MissionReport& mr, CampaignTrial& t) {
  for (const ObjectReport& ob : mr.objects) {
    auto it = std::find_if(t.objects.begin(), t.objects.end(),
                           [&](const CampaignObject& r) { return r.id == ob.id; });
    if (ob.id == "?" || it == t.objects.end()) {  // a detection of nothing the world holds
      CampaignObject r;
      r.id = "?";
      r.shape = r.color = "-";
      t.objects.push_back(r);
      it = t.objects.end() - 1;
    }
    CampaignObject& r = *it;
    ++r.processed;
    r.decision = ob.decision;
    r.attempted = r.attempted || ob.exec_err2d_cm >= 0;
    r.grasped = r.grasped || ob.grasped;
    r.reason = r.grasped ? "" : ob.reason.empty() ? "not grasped, no reason given" : one_line(ob.reason);
  }
  t.collisions = mr.collisions;
  t.revisits = mr.revisits;
  t.flight_time_s = mr.flight_time_s;
  t.collision_log = mr.collision_log;
}

void tally(CampaignTrial& t) {
  t.graspable = t.grasped = t.false_grasps = 0;
  for (const auto& r : t.objects) {
    if (r.truth_decision != "none") {
      ++t.graspable;
      t.grasped += r.grasped;
    } else if (r.attempted) {
      ++t.false_grasps;
    }
  }
}

struct Job {
  Registry registry;
  PluginLoader loader{registry};
  std::unique_ptr<Perception> per;
};

CampaignTrial fly_one(const CampaignConfig& cfg, const DroneModel& model, int k, Perception& per) {
  const auto t0 = std::chrono::steady_clock::now();
  CampaignTrial t;
  t.trial = cfg.first + k;
  const bool files = !cfg.world_files.empty();
  MissionConfig mc;
  mc.drone = model;
  mc.flight.use_map = cfg.use_map;
  mc.seed = cfg.seed * 100003ull + uint64_t(t.trial);
  if (!cfg.graphs_dir.empty()) mc.graphs_dir = cfg.graphs_dir;
  sim::World w;
  try {
    t.world = files ? cfg.world_files[std::size_t(k)] : "";
    w = files ? sim::load_world(cfg.world_files[std::size_t(k)])
              : sim::generate_world(cfg.seed, t.trial, cfg.ranges);
    if (!files) t.world = w.file;
    t.objects = truth_rows(w, model, mc.d_max_m);
  } catch (const std::exception& e) {
    t.error = "world: " + one_line(e.what());
    return t;
  }
  try {
    score(Mission(w, mc, per).run(), t);
  } catch (const std::exception& e) {
    t.error = "mission: " + one_line(e.what());
    for (auto& r : t.objects) r.reason = "mission unfinished";
  }
  tally(t);
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

// Digits (and a sign or decimal point attached to them) become `#`, so reasons with numbers tally together.
std::map<std::string, int>& add_reason(std::map<std::string, int>& m, const std::string& reason) {
  ++m[reason_class(reason)];
  return m;
}

nlohmann::json reasons_json(const std::map<std::string, int>& m) {
  // Most frequent first, ties by text: a stable order.
  std::vector<std::pair<std::string, int>> v(m.begin(), m.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  nlohmann::json a = nlohmann::json::array();
  for (const auto& [k, n] : v) a.push_back({{"reason", k}, {"count", n}});
  return a;
}

struct Figures {
  int worlds = 0, graspable = 0, grasped = 0, false_grasps = 0, refused = 0, missed = 0, clear = 0,
      grasped_clear = 0, collisions = 0, revisits = 0, unfinished = 0, finished = 0;
  double flight_sum = 0, flight_max = 0;
  std::map<std::string, int> refusals, misses, unfinished_why;
};

Figures figures(const std::vector<CampaignTrial>& trials) {
  Figures f;
  for (const auto& t : trials) {
    ++f.worlds;
    f.graspable += t.graspable;
    f.grasped += t.grasped;
    f.false_grasps += t.false_grasps;
    f.collisions += t.collisions;
    f.revisits += t.revisits;
    if (!t.error.empty()) {
      ++f.unfinished;
      add_reason(f.unfinished_why, t.error);
    } else {
      ++f.finished;
      f.flight_sum += t.flight_time_s;
      f.flight_max = std::max(f.flight_max, t.flight_time_s);
    }
    for (const auto& r : t.objects) {
      if (r.truth_decision == "none") continue;
      if (r.pose_clear_m >= kClearance) {
        ++f.clear;
        f.grasped_clear += r.grasped;
      }
      if (r.grasped) continue;
      if (r.processed > 0) {
        ++f.refused;
        add_reason(f.refusals, r.reason);
      } else {
        ++f.missed;
        add_reason(f.misses, r.reason);
      }
    }
  }
  return f;
}

double ratio(int a, int b) {
  return b > 0 ? double(a) / double(b) : 0.0;
}

}  // namespace

std::string reason_class(const std::string& reason) {
  std::string out;
  for (std::size_t i = 0; i < reason.size();) {
    const char c = reason[i];
    const bool starts_number =
        std::isdigit((unsigned char)c) || ((c == '-' || c == '+' || c == '.') && i + 1 < reason.size() &&
                                           std::isdigit((unsigned char)reason[i + 1]) &&
                                           (i == 0 || !std::isalnum((unsigned char)reason[i - 1])));
    if (!starts_number) {
      out += c;
      ++i;
      continue;
    }
    ++i;
    while (i < reason.size() && (std::isdigit((unsigned char)reason[i]) || reason[i] == '.')) ++i;
    out += '#';
  }
  return out;
}

double grasp_pose_clearance(const sim::World& w, const sim::Object& o, const DroneModel& model,
                            double d_max_m) {
  Eigen::Vector3d approach;
  const std::string truth = truth_decision(w, o, d_max_m, nullptr, &approach);
  if (truth == "none") return -1;
  // The body's box at the pose that puts the gripper on the object centre, as a yaw-only box.
  const Eigen::Vector3d& h = model.body_half_extents_m;
  Eigen::Vector3d centre, half;
  double yaw_deg = 0;
  if (truth == "top") {  // tricopter mode, gripper axis (body x) along the cylinder
    centre = o.position - model.gripper_offset_m;
    half = h;
    yaw_deg = o.yaw_deg;
  } else {  // horizontal mode: the body's z turns to the heading, its x upright
    const Eigen::Vector3d heading = approach.normalized();
    centre = o.position + model.gripper_offset_m.z() * heading;  // gripper offset is along -z: ahead
    half = {h.z(), h.y(), h.x()};
    yaw_deg = std::atan2(heading.y(), heading.x()) * 180 / M_PI;
  }
  auto clearance_at = [&](const Eigen::Vector3d& c) {
    double clear = 1e9;
    for (const auto& s : w.shelves)
      clear = std::min(clear, sim::yawed_box_distance(c, half, yaw_deg, s.center, 0.5 * s.size, s.yaw_deg));
    // Every other object too: a cylinder standing on the floor beside the target blocks the body as a
    // shelf does.
    for (const auto& other : w.objects) {
      if (&other == &o) continue;
      double oy = 0;
      const Eigen::Vector3d oh = sim::object_half_extents(other, &oy);
      clear = std::min(clear, sim::yawed_box_distance(c, half, yaw_deg, other.position, oh, oy));
    }
    return clear;
  };
  // The body may stand off across the gripper's axis by the arm's planned reach (the mission's rings of
  // poses): top, in the horizontal plane; rolled, up, down or along the edge.
  const double yaw = yaw_deg * M_PI / 180;
  const Eigen::Vector3d u =
      truth == "top" ? Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0) : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d v = Eigen::Vector3d(-std::sin(yaw), std::cos(yaw), 0);
  double clear = -1;
  for (const auto& d : DroneModel::arm_offsets(model.planned_reach_m()))
    clear = std::max(clear, clearance_at(centre - d.x() * u - d.y() * v));
  return clear;
}

CampaignReport run_campaign(const CampaignConfig& cfg) {
  const bool files = !cfg.world_files.empty();
  const int total = files ? int(cfg.world_files.size()) : cfg.trials;
  if (total <= 0)
    throw std::invalid_argument("eval: --trials must be at least 1 (or --worlds a folder with worlds)");
  if (cfg.jobs < 1) throw std::invalid_argument("eval: --jobs must be at least 1");
  // The trials this run flies: all, or the shard's (`only`); slot s of rep.trials is trial index run[s].
  std::vector<int> run = cfg.only;
  if (run.empty())
    for (int k = 0; k < total; ++k) run.push_back(k);
  for (int k : run)
    if (k < 0 || k >= total)
      throw std::invalid_argument("eval: trial " + std::to_string(k) + " is not in 0.." +
                                  std::to_string(total - 1));
  const int n = int(run.size());
  CampaignReport rep;
  rep.cfg = cfg;
  rep.cfg.progress = nullptr;
  DroneModel model;
  model.odometry = cfg.odometry;
  rep.drone_model = model.describe();
  rep.trials.resize(std::size_t(n));
  const auto t0 = std::chrono::steady_clock::now();
  // Loaders and graphs are made here, one after the other; each job then only touches its own.
  const int jobs = std::max(1, std::min(cfg.jobs, n));
  std::vector<std::unique_ptr<Job>> js;
  for (int j = 0; j < jobs; ++j) {
    auto job = std::make_unique<Job>();
    for (const auto& p : cfg.plugin_paths) job->loader.add_search_path(p);
    job->per = std::make_unique<Perception>(job->loader,
                                            cfg.graphs_dir.empty() ? default_graphs_dir() : cfg.graphs_dir);
    js.push_back(std::move(job));
  }
  std::atomic<int> next{0};
  std::mutex mu;
  int done = 0;
  auto work = [&](Job& job) {
    for (int s; (s = next++) < n;) {
      CampaignTrial t = fly_one(cfg, model, run[std::size_t(s)], *job.per);
      std::lock_guard<std::mutex> lock(mu);
      rep.trials[std::size_t(s)] = std::move(t);
      ++done;
      if (cfg.progress)
        cfg.progress(done, n, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  };
  if (jobs == 1) {
    work(*js.front());
  } else {
    std::vector<std::thread> threads;
    for (auto& job : js) threads.emplace_back(work, std::ref(*job));
    for (auto& th : threads) th.join();
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.latency_ms = nlohmann::json::array();
  for (auto& job : js) rep.latency_ms.push_back(job->per->latency_json());
  return rep;
}

nlohmann::json CampaignReport::to_json() const {
  const Figures f = figures(trials);
  nlohmann::json failed = nlohmann::json::array();
  for (const auto& t : trials) {
    int refused = 0;
    for (const auto& r : t.objects) refused += r.truth_decision != "none" && !r.grasped;
    if (t.error.empty() && !t.collisions && !t.revisits && !t.false_grasps && !refused) continue;
    nlohmann::json e{{"trial", t.trial},
                     {"world", t.world},
                     {"collisions", t.collisions},
                     {"revisits", t.revisits},
                     {"false_grasps", t.false_grasps},
                     {"not_grasped", refused}};
    if (!t.error.empty()) e["error"] = t.error;
    failed.push_back(e);
  }
  nlohmann::json j{
      {"protocol", "mission"},
      {"odometry", to_string(cfg.odometry)},
      {"seed", cfg.seed},
      {"worlds_from", cfg.world_files.empty() ? "generated" : "files"},
      {"drone_model", drone_model},
      {"worlds", f.worlds},
      {"graspable", f.graspable},
      {"grasped", f.grasped},
      {"grasp_rate", ratio(f.grasped, f.graspable)},
      {"false_grasps", f.false_grasps},
      {"refused_graspable", f.refused},
      {"refusal_reasons", reasons_json(f.refusals)},
      {"missed_graspable", f.missed},
      {"miss_reasons", reasons_json(f.misses)},
      {"clear_graspable", f.clear},
      {"grasped_clear", f.grasped_clear},
      {"clearance_m", kClearance},
      {"collisions", f.collisions},
      {"revisits", f.revisits},
      {"unfinished", f.unfinished},
      {"unfinished_reasons", reasons_json(f.unfinished_why)},
      {"flight_time_s", {{"mean", f.finished ? f.flight_sum / f.finished : 0.0}, {"max", f.flight_max}}},
      {"failed_worlds", failed}};
  if (cfg.world_files.empty()) j["first"] = cfg.first;
  return j;
}

nlohmann::json CampaignReport::timing_json() const {
  double slowest = 0;
  for (const auto& t : trials) slowest = std::max(slowest, t.wall_s);
  return {{"wall_s", wall_s},
          {"jobs", std::min<int>(cfg.jobs, int(trials.size()))},
          {"worlds_per_min", wall_s > 0 ? 60.0 * double(trials.size()) / wall_s : 0.0},
          {"slowest_world_s", slowest},
          {"latency_ms", latency_ms}};
}

std::string CampaignReport::table() const {
  const Figures f = figures(trials);
  std::ostringstream o;
  o << fmt("graspflow eval: protocol mission, %d worlds (%s), odometry %s, seed %llu\n", f.worlds,
           cfg.world_files.empty() ? "generated" : "files", to_string(cfg.odometry),
           (unsigned long long)cfg.seed);
  if (cfg.odometry == Odometry::Noisy) o << drone_model << "\n";
  o << fmt("  %-28s %d / %d  (%.3f)\n", "grasped / graspable", f.grasped, f.graspable,
           ratio(f.grasped, f.graspable));
  o << fmt("  %-28s %d / %d  (grasp pose clear of furniture and objects by %.2f m in the truth)\n",
           "grasped / clear graspable", f.grasped_clear, f.clear, kClearance);
  o << fmt("  %-28s %d\n", "false grasps", f.false_grasps);
  o << fmt("  %-28s %d\n", "collisions", f.collisions);
  o << fmt("  %-28s %d\n", "revisits", f.revisits);
  o << fmt("  %-28s %d\n", "unfinished", f.unfinished);
  o << fmt("  %-28s %.1f s mean, %.1f s max\n", "flight time", f.finished ? f.flight_sum / f.finished : 0.0,
           f.flight_max);
  o << fmt("  %-28s %.1f s (%.1f worlds/min, %d jobs)\n", "wall time", wall_s,
           wall_s > 0 ? 60.0 * f.worlds / wall_s : 0.0, std::min<int>(cfg.jobs, f.worlds));
  auto list = [&](const char* title, int count, const std::map<std::string, int>& m) {
    o << fmt("  %-28s %d\n", title, count);
    for (const auto& e : reasons_json(m))
      o << fmt("    %4d  %s\n", e["count"].get<int>(), e["reason"].get<std::string>().c_str());
  };
  list("refused graspable", f.refused, f.refusals);
  list("missed graspable", f.missed, f.misses);
  list("unfinished worlds", f.unfinished, f.unfinished_why);
  int shown = 0;
  for (const auto& t : trials) {
    if (t.error.empty() && !t.collisions && !t.revisits && !t.false_grasps) continue;
    if (shown++ == 0) o << "  worlds with failures:\n";
    if (shown > 30) continue;
    o << fmt("    %4d %s:", t.trial, t.world.c_str());
    if (!t.error.empty()) o << " unfinished (" << t.error << ")";
    if (t.collisions) o << fmt(" %d collisions", t.collisions);
    if (t.revisits) o << fmt(" %d revisits", t.revisits);
    if (t.false_grasps) o << fmt(" %d false grasps", t.false_grasps);
    o << "\n";
  }
  if (shown > 30) o << fmt("    ... %d worlds with failures in all\n", shown);
  return o.str();
}

std::string CampaignReport::csv() const {
  auto q = [](std::string s) {
    std::replace(s.begin(), s.end(), '"', '\'');
    return "\"" + s + "\"";
  };
  auto num = [](double v) { return v < 0 ? std::string() : fmt("%.4f", v); };
  std::ostringstream o;
  o << "trial,world,object,shape,color,standing,truth_decision,furniture_m,edge_m,pose_clear_m,processed,"
       "decision,attempted,grasped,false_grasp,reason,world_collisions,world_revisits,world_flight_s,error\n";
  for (const auto& t : trials) {
    auto world_cols = [&] {
      return fmt("%d,%d,%.2f,", t.collisions, t.revisits, t.flight_time_s) + q(t.error) + "\n";
    };
    if (t.objects.empty()) o << t.trial << "," << q(t.world) << ",,,,,,,,,,,,,,," << world_cols();
    for (const auto& r : t.objects) {
      o << t.trial << "," << q(t.world) << "," << q(r.id) << "," << r.shape << "," << r.color << ","
        << int(r.standing) << "," << r.truth_decision << "," << num(r.furniture_m) << "," << num(r.edge_m)
        << "," << num(r.pose_clear_m) << "," << r.processed << "," << r.decision << "," << int(r.attempted)
        << "," << int(r.grasped) << "," << int(r.attempted && r.truth_decision == "none") << ","
        << q(r.reason) << "," << world_cols();
    }
  }
  return o.str();
}

}  // namespace gf::mission
