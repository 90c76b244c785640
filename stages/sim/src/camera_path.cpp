#include "graspflow/stages/sim/camera_path.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace gf::sim {

using nlohmann::json;

static Eigen::Quaterniond body_rotation(const Eigen::Vector3d& rpy_deg) {
  Eigen::Vector3d r = rpy_deg * (M_PI / 180.0);
  return Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX());
}

Eigen::Isometry3d down_looking_mount() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();  // image right
  R.col(1) = -Eigen::Vector3d::UnitX();  // image down
  R.col(2) = -Eigen::Vector3d::UnitZ();  // optical axis
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  return T;
}

Eigen::Isometry3d camera_pose(const Eigen::Vector3d& position, const Eigen::Vector3d& rpy_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = body_rotation(rpy_deg).toRotationMatrix() * down_looking_mount().linear();
  T.translation() = position;
  return T;
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up) {
  Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);  // image right
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);  // image down
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

CameraPath::CameraPath(std::vector<PathPose> poses) : poses_(std::move(poses)) {
  if (poses_.empty()) poses_.push_back({});
  for (const auto& p : poses_) q_.push_back(body_rotation(p.rpy_deg));
}

CameraPath CameraPath::hover(const World& w) {
  const auto& a = w.drone.scan_area;
  PathPose p;
  p.position = {0.5 * (a[0] + a[2]), 0.5 * (a[1] + a[3]), w.drone.scan_altitude_m};
  return CameraPath({p});
}

Eigen::Isometry3d CameraPath::at(double t) const {
  std::size_t i = 0;
  if (poses_.size() == 1 || t <= poses_.front().t_s) {
    i = 0;
  } else if (t >= poses_.back().t_s) {
    i = poses_.size() - 1;
  } else {
    auto it = std::upper_bound(poses_.begin(), poses_.end(), t,
                               [](double x, const PathPose& p) { return x < p.t_s; });
    std::size_t k = std::size_t(it - poses_.begin());  // poses_[k-1].t <= t < poses_[k].t
    const PathPose &a = poses_[k - 1], &b = poses_[k];
    double s = (t - a.t_s) / (b.t_s - a.t_s);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_[k - 1].slerp(s, q_[k]).toRotationMatrix() * down_looking_mount().linear();
    T.translation() = (1 - s) * a.position + s * b.position;
    return T;
  }
  return camera_pose(poses_[i].position, poses_[i].rpy_deg);
}

CameraPath CameraPath::parse(const std::string& text, const std::string& file) {
  json root = parse_json_text(text, file);
  std::vector<std::string> problems;
  auto problem = [&](const std::string& p, const std::string& what) {
    problems.push_back(file + ":" + p + ": " + what);
  };
  if (!root.is_array() || root.empty())
    throw WorldError({file + ":/: expected a non-empty array of timed poses "
                             "{\"t\": s, \"position\": [x,y,z], \"rpy_deg\": [r,p,y]}"});
  std::vector<PathPose> poses;
  for (std::size_t i = 0; i < root.size(); ++i) {
    const json& j = root[i];
    std::string p = "/";
    p += std::to_string(i);  // (not "/" + ...: a GCC 12 -Wrestrict false positive)
    if (!j.is_object()) {
      problem(p, "expected an object {\"t\", \"position\", \"rpy_deg\"}");
      continue;
    }
    for (const auto& [k, v] : j.items())
      if (k != "t" && k != "position" && k != "rpy_deg")
        problem(p + "/" + k, "unknown key `" + k + "`; valid keys: t, position, rpy_deg");
    PathPose pose;
    if (!j.contains("t") || !j["t"].is_number() || !std::isfinite(j["t"].get<double>()))
      problem(p + "/t", "expected a number (seconds)");
    else
      pose.t_s = j["t"].get<double>();
    auto vec = [&](const char* key, Eigen::Vector3d& out, bool required) {
      if (!j.contains(key)) {
        if (required) problem(p, std::string("missing `") + key + "` ([x, y, z])");
        return;
      }
      const json& v = j[key];
      if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
        return problem(p + "/" + key, "expected an array of 3 numbers");
      out = {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
      if (!out.allFinite()) problem(p + "/" + key, "numbers must be finite");
    };
    vec("position", pose.position, true);
    vec("rpy_deg", pose.rpy_deg, false);
    if (!poses.empty() && problems.empty() && pose.t_s <= poses.back().t_s)
      problem(p + "/t", "times must increase (" + std::to_string(pose.t_s) + " after " +
                            std::to_string(poses.back().t_s) + ")");
    poses.push_back(pose);
  }
  if (!problems.empty()) throw WorldError(problems);
  return CameraPath(std::move(poses));
}

CameraPath CameraPath::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw WorldError({path + ": cannot open the path file"});
  std::stringstream s;
  s << f.rdbuf();
  return parse(s.str(), path);
}

}  // namespace gf::sim
