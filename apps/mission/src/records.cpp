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

// Reading: every key is required; a missing one or one of the wrong type names itself.
const Json& at(const Json& j, const char* key) {
  if (!j.is_object() || !j.contains(key))
    throw std::runtime_error(std::string("record: no key `") + key + "`");
  return j.at(key);
}
double dbl(const Json& j, const char* key) {
  const Json& v = at(j, key);
  if (v.is_null()) return NAN;
  if (!v.is_number()) throw std::runtime_error(std::string("record: `") + key + "` is not a number");
  return v.get<double>();
}
int integer(const Json& j, const char* key) {
  const Json& v = at(j, key);
  if (!v.is_number_integer())
    throw std::runtime_error(std::string("record: `") + key + "` is not an integer");
  return v.get<int>();
}
bool boolean(const Json& j, const char* key) {
  const Json& v = at(j, key);
  if (!v.is_boolean()) throw std::runtime_error(std::string("record: `") + key + "` is not true or false");
  return v.get<bool>();
}
std::string str(const Json& j, const char* key) {
  const Json& v = at(j, key);
  if (!v.is_string()) throw std::runtime_error(std::string("record: `") + key + "` is not a string");
  return v.get<std::string>();
}
std::vector<std::string> strings(const Json& j, const char* key) {
  const Json& v = at(j, key);
  if (!v.is_array()) throw std::runtime_error(std::string("record: `") + key + "` is not an array");
  std::vector<std::string> out;
  for (const auto& e : v) {
    if (!e.is_string()) throw std::runtime_error(std::string("record: `") + key + "` holds a non-string");
    out.push_back(e.get<std::string>());
  }
  return out;
}
Json vec(const Eigen::Vector3d& v) {
  return Json::array({v.x(), v.y(), v.z()});
}
Eigen::Vector3d vec(const Json& j, const char* key) {
  const Json& v = at(j, key);
  if (!v.is_array() || v.size() != 3)
    throw std::runtime_error(std::string("record: `") + key + "` is not [x, y, z]");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out[i] = v[std::size_t(i)].is_null() ? NAN : v[std::size_t(i)].get<double>();
  return out;
}

Json object_record(const ObjectReport& o) {
  return {{"id", o.id},
          {"decision", o.decision},
          {"truth_decision", o.truth_decision},
          {"grasped", o.grasped},
          {"reason", o.reason},
          {"retries", o.retries},
          {"have_blob", o.have_blob},
          {"have_initial", o.have_initial},
          {"have_grasp", o.have_grasp},
          {"blob_center", vec(o.blob_center)},
          {"initial_centroid", vec(o.initial_centroid)},
          {"grasp_point", vec(o.grasp_point)},
          {"truth", vec(o.truth)},
          {"approach_dir", vec(o.approach_dir)},
          {"yaw_err_deg", o.yaw_err_deg},
          {"edge_distance_m", o.edge_distance_m},
          {"edge_distance_truth_m", o.edge_distance_truth_m},
          {"exec_err2d_cm", o.exec_err2d_cm},
          {"exec_depth_cm", o.exec_depth_cm},
          {"axis_err_deg", o.axis_err_deg}};
}

ObjectReport object_from_record(const Json& j) {
  ObjectReport o;
  o.id = str(j, "id");
  o.decision = str(j, "decision");
  o.truth_decision = str(j, "truth_decision");
  o.grasped = boolean(j, "grasped");
  o.reason = str(j, "reason");
  o.retries = integer(j, "retries");
  o.have_blob = boolean(j, "have_blob");
  o.have_initial = boolean(j, "have_initial");
  o.have_grasp = boolean(j, "have_grasp");
  o.blob_center = vec(j, "blob_center");
  o.initial_centroid = vec(j, "initial_centroid");
  o.grasp_point = vec(j, "grasp_point");
  o.truth = vec(j, "truth");
  o.approach_dir = vec(j, "approach_dir");
  o.yaw_err_deg = dbl(j, "yaw_err_deg");
  o.edge_distance_m = dbl(j, "edge_distance_m");
  o.edge_distance_truth_m = dbl(j, "edge_distance_truth_m");
  o.exec_err2d_cm = dbl(j, "exec_err2d_cm");
  o.exec_depth_cm = dbl(j, "exec_depth_cm");
  o.axis_err_deg = dbl(j, "axis_err_deg");
  return o;
}

}  // namespace

nlohmann::json to_record(const CampaignTrial& t) {
  Json objects = Json::array();
  for (const auto& r : t.objects)
    objects.push_back({{"id", r.id},
                       {"shape", r.shape},
                       {"color", r.color},
                       {"truth_decision", r.truth_decision},
                       {"standing", r.standing},
                       {"furniture_m", r.furniture_m},
                       {"edge_m", r.edge_m},
                       {"pose_clear_m", r.pose_clear_m},
                       {"processed", r.processed},
                       {"decision", r.decision},
                       {"attempted", r.attempted},
                       {"grasped", r.grasped},
                       {"reason", r.reason}});
  return {{"trial", t.trial},
          {"world", t.world},
          {"error", t.error},
          {"graspable", t.graspable},
          {"grasped", t.grasped},
          {"false_grasps", t.false_grasps},
          {"collisions", t.collisions},
          {"revisits", t.revisits},
          {"flight_time_s", t.flight_time_s},
          {"objects", objects},
          {"collision_log", t.collision_log}};
}

CampaignTrial campaign_trial_from_record(const nlohmann::json& j) {
  CampaignTrial t;
  t.trial = integer(j, "trial");
  t.world = str(j, "world");
  t.error = str(j, "error");
  t.graspable = integer(j, "graspable");
  t.grasped = integer(j, "grasped");
  t.false_grasps = integer(j, "false_grasps");
  t.collisions = integer(j, "collisions");
  t.revisits = integer(j, "revisits");
  t.flight_time_s = dbl(j, "flight_time_s");
  t.collision_log = strings(j, "collision_log");
  const Json& objects = at(j, "objects");
  if (!objects.is_array()) throw std::runtime_error("record: `objects` is not an array");
  for (const auto& o : objects) {
    CampaignObject r;
    r.id = str(o, "id");
    r.shape = str(o, "shape");
    r.color = str(o, "color");
    r.truth_decision = str(o, "truth_decision");
    r.standing = boolean(o, "standing");
    r.furniture_m = dbl(o, "furniture_m");
    r.edge_m = dbl(o, "edge_m");
    r.pose_clear_m = dbl(o, "pose_clear_m");
    r.processed = integer(o, "processed");
    r.decision = str(o, "decision");
    r.attempted = boolean(o, "attempted");
    r.grasped = boolean(o, "grasped");
    r.reason = str(o, "reason");
    t.objects.push_back(r);
  }
  return t;
}

nlohmann::json to_record(const TrialResult& r) {
  return {{"trial", r.trial},
          {"object_id", r.object_id},
          {"truth", vec(r.truth)},
          {"truth_yaw_deg", r.truth_yaw_deg},
          {"truth_edge_m", r.truth_edge_m},
          {"truth_decision", r.truth_decision},
          {"decision", r.decision},
          {"processed", r.processed},
          {"grasped", r.grasped},
          {"object", object_record(r.object)},
          {"no_plan", r.no_plan},
          {"collisions", r.collisions},
          {"flight_time_s", r.flight_time_s}};
}

TrialResult trial_result_from_record(const nlohmann::json& j) {
  TrialResult r;
  r.trial = integer(j, "trial");
  r.object_id = str(j, "object_id");
  r.truth = vec(j, "truth");
  r.truth_yaw_deg = dbl(j, "truth_yaw_deg");
  r.truth_edge_m = dbl(j, "truth_edge_m");
  r.truth_decision = str(j, "truth_decision");
  r.decision = str(j, "decision");
  r.processed = boolean(j, "processed");
  r.grasped = boolean(j, "grasped");
  r.object = object_from_record(at(j, "object"));
  r.no_plan = str(j, "no_plan");
  r.collisions = integer(j, "collisions");
  r.flight_time_s = dbl(j, "flight_time_s");
  return r;
}

}  // namespace gf::mission
