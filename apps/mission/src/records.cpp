// Trials as JSON records and back (campaign.hpp, eval.hpp: to_record): what a shard of an evaluation keeps
// so that `graspflow merge` rebuilds, from the records of every shard, the very report an unsharded run
// makes. Lossless: nlohmann's doubles round-trip, NaN is written as null and read back as NaN. Timing
// (CampaignTrial::wall_s) is left out: a record is the same bytes for the same trial and seed.
#include <cmath>
#include <stdexcept>

#include "graspflow/mission/campaign.hpp"
#include "graspflow/mission/eval.hpp"

namespace gf::mission {
namespace {

using Json = nlohmann::json;

// One list of fields per struct, visited by both directions: f(key, member) for every member a record
// holds. Writing visits a const object, reading a mutable one.
template <class O, class F>
void object_fields(O& o, F&& f) {
  f("id", o.id), f("decision", o.decision), f("truth_decision", o.truth_decision), f("grasped", o.grasped);
  f("reason", o.reason), f("retries", o.retries), f("have_blob", o.have_blob),
      f("have_initial", o.have_initial);
  f("have_grasp", o.have_grasp), f("blob_center", o.blob_center), f("initial_centroid", o.initial_centroid);
  f("grasp_point", o.grasp_point), f("truth", o.truth), f("approach_dir", o.approach_dir);
  f("yaw_err_deg", o.yaw_err_deg), f("edge_distance_m", o.edge_distance_m);
  f("edge_distance_truth_m", o.edge_distance_truth_m), f("exec_err2d_cm", o.exec_err2d_cm);
  f("exec_depth_cm", o.exec_depth_cm), f("axis_err_deg", o.axis_err_deg);
}
template <class R, class F>
void trial_result_fields(R& r, F&& f) {
  f("trial", r.trial), f("object_id", r.object_id), f("truth", r.truth), f("truth_yaw_deg", r.truth_yaw_deg);
  f("truth_edge_m", r.truth_edge_m), f("truth_decision", r.truth_decision), f("decision", r.decision);
  f("processed", r.processed), f("grasped", r.grasped), f("object", r.object), f("no_plan", r.no_plan);
  f("collisions", r.collisions), f("flight_time_s", r.flight_time_s);
}
template <class R, class F>
void campaign_object_fields(R& r, F&& f) {
  f("id", r.id), f("shape", r.shape), f("color", r.color), f("truth_decision", r.truth_decision);
  f("standing", r.standing), f("furniture_m", r.furniture_m), f("edge_m", r.edge_m);
  f("pose_clear_m", r.pose_clear_m), f("processed", r.processed), f("decision", r.decision);
  f("attempted", r.attempted), f("grasped", r.grasped), f("reason", r.reason);
}
template <class T, class F>
void campaign_trial_fields(T& t, F&& f) {  // not wall_s: timing
  f("trial", t.trial), f("world", t.world), f("error", t.error), f("graspable", t.graspable);
  f("grasped", t.grasped), f("false_grasps", t.false_grasps), f("collisions", t.collisions);
  f("revisits", t.revisits), f("flight_time_s", t.flight_time_s), f("objects", t.objects);
  f("collision_log", t.collision_log);
}

// Writing.
Json put(const Eigen::Vector3d& v) {
  return Json::array({v.x(), v.y(), v.z()});
}
Json put(const ObjectReport& o);
Json put(const CampaignObject& o);
template <class T>
Json put(const T& v) {
  return v;
}
template <class T>
Json put(const std::vector<T>& v) {
  Json a = Json::array();
  for (const auto& e : v) a.push_back(put(e));
  return a;
}
template <class T, class Fields>
Json put_fields(const T& t, Fields fields) {
  Json j = Json::object();
  fields(t, [&](const char* key, const auto& v) { j[key] = put(v); });
  return j;
}
Json put(const ObjectReport& o) {
  return put_fields(o, [](const auto& x, auto&& f) { object_fields(x, f); });
}
Json put(const CampaignObject& o) {
  return put_fields(o, [](const auto& x, auto&& f) { campaign_object_fields(x, f); });
}

// Reading: every key is required; a missing one or one of the wrong type names itself. NaN was written as
// null and is read back as NaN.
[[noreturn]] void wrong(const std::string& key, const char* what) {
  throw std::runtime_error("record: `" + key + "` " + what);
}
void get(const Json& v, const std::string& key, double& out) {
  if (v.is_null())
    out = NAN;
  else if (v.is_number())
    out = v.get<double>();
  else
    wrong(key, "is not a number");
}
void get(const Json& v, const std::string& key, int& out) {
  if (!v.is_number_integer()) wrong(key, "is not an integer");
  out = v.get<int>();
}
void get(const Json& v, const std::string& key, bool& out) {
  if (!v.is_boolean()) wrong(key, "is not true or false");
  out = v.get<bool>();
}
void get(const Json& v, const std::string& key, std::string& out) {
  if (!v.is_string()) wrong(key, "is not a string");
  out = v.get<std::string>();
}
void get(const Json& v, const std::string& key, Eigen::Vector3d& out) {
  if (!v.is_array() || v.size() != 3) wrong(key, "is not [x, y, z]");
  for (int i = 0; i < 3; ++i) get(v[std::size_t(i)], key, out[i]);
}
void get(const Json& v, const std::string& key, ObjectReport& out);
void get(const Json& v, const std::string& key, CampaignObject& out);
template <class T>
void get(const Json& v, const std::string& key, std::vector<T>& out) {
  if (!v.is_array()) wrong(key, "is not an array");
  out.clear();
  for (std::size_t i = 0; i < v.size(); ++i) get(v[i], key + "/" + std::to_string(i), out.emplace_back());
}
template <class T, class Fields>
void get_fields(const Json& j, const std::string& where, T& t, Fields fields) {
  if (!j.is_object()) wrong(where.empty() ? "record" : where, "is not an object");
  fields(t, [&](const char* key, auto& v) {
    const std::string path = where.empty() ? key : where + "/" + key;
    if (!j.contains(key)) throw std::runtime_error("record: no key `" + path + "`");
    get(j.at(key), path, v);
  });
}
void get(const Json& v, const std::string& key, ObjectReport& out) {
  get_fields(v, key, out, [](auto& x, auto&& f) { object_fields(x, f); });
}
void get(const Json& v, const std::string& key, CampaignObject& out) {
  get_fields(v, key, out, [](auto& x, auto&& f) { campaign_object_fields(x, f); });
}

}  // namespace

nlohmann::json to_record(const CampaignTrial& t) {
  return put_fields(t, [](const auto& x, auto&& f) { campaign_trial_fields(x, f); });
}

CampaignTrial campaign_trial_from_record(const nlohmann::json& j) {
  CampaignTrial t;
  get_fields(j, "", t, [](auto& x, auto&& f) { campaign_trial_fields(x, f); });
  return t;
}

nlohmann::json to_record(const TrialResult& r) {
  return put_fields(r, [](const auto& x, auto&& f) { trial_result_fields(x, f); });
}

TrialResult trial_result_from_record(const nlohmann::json& j) {
  TrialResult r;
  get_fields(j, "", r, [](auto& x, auto&& f) { trial_result_fields(x, f); });
  return r;
}

}  // namespace gf::mission
