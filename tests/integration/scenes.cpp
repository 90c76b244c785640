#include "scenes.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>

namespace gf::testing {

sim::World floor_world(sim::DepthNoise noise) {
  sim::World w;
  w.camera.depth_noise = noise;
  w.camera.depth_jitter_ms = 0;
  return w;
}

sim::Object lying_cylinder(double x, double y, double yaw_deg, const std::string& id) {
  sim::Object o;
  o.id = id;
  o.shape = sim::Shape::Cylinder;
  o.color = {200, 30, 30};
  o.standing = false;
  o.radius = 0.04;
  o.length = 0.20;
  o.yaw_deg = yaw_deg;
  o.position = {x, y, o.radius};
  return o;
}

sim::Object standing_cylinder(double x, double y, double support_z, const std::string& id) {
  sim::Object o = lying_cylinder(x, y, 0, id);
  o.standing = true;
  o.position = {x, y, support_z + o.length / 2};
  return o;
}

sim::Shelf shelf(double x, double y, double yaw_deg) {
  sim::Shelf s;
  s.size = {0.5, 1.2, 0.8};
  s.center = {x, y, s.size.z() / 2};
  s.yaw_deg = yaw_deg;
  return s;
}

Eigen::Isometry3d look_down(const Eigen::Vector3d& position, double body_yaw_deg) {
  return sim::camera_pose(position, Eigen::Vector3d(0, 0, body_yaw_deg));
}

std::map<std::string, Packet> graph_inputs(const sim::Frame& f, const Camera& cam) {
  const int64_t ts = f.rgb_ts_ns;
  Pose pose;
  pose.T_world_camera = f.T_world_camera;
  return {{"rgb", Packet::make(RgbImage{f.rgb}, ts)},
          {"depth", Packet::make(DepthImage{f.depth}, ts)},
          {"camera", Packet::make(cam, ts)},
          {"pose", Packet::make(pose, ts)}};
}

Registry& test_registry() {
  static Registry r;
  return r;
}

PluginLoader& test_loader() {
  static PluginLoader l = [] {
    PluginLoader loader(test_registry());
    loader.add_search_path(GF_BINARY_DIR "/plugins");
    return loader;
  }();
  return l;
}

Graph load_graph(const std::string& relpath, const std::vector<std::string>& sets) {
  return Graph::load(std::string(GF_SOURCE_DIR) + "/" + relpath, test_loader(), sets);
}

void write_results(const std::string& name, const nlohmann::json& j) {
  const std::filesystem::path dir = std::filesystem::path(GF_BINARY_DIR) / "accuracy";
  std::filesystem::create_directories(dir);
  const auto tmp = dir / (name + ".json.tmp");
  {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
  }
  std::filesystem::rename(tmp, dir / (name + ".json"));
  std::cout << "[accuracy] " << name << ": " << j.dump() << "\n";
}

double Stats::mean() const {
  return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}
double Stats::max() const {
  return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}
double Stats::percentile(double p) const {
  if (v.empty()) return 0;
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  return s[std::min(s.size() - 1, std::size_t(p / 100 * double(s.size() - 1) + 0.5))];
}
nlohmann::json Stats::to_json(int scale) const {
  return {{"n", v.size()},
          {"mean", mean() * scale},
          {"max", max() * scale},
          {"p50", percentile(50) * scale},
          {"p95", percentile(95) * scale}};
}

}  // namespace gf::testing
