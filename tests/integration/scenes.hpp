// Simulated scenes and graph plumbing shared by the integration and accuracy tests.
//
// Worlds are built in code (one object, optionally a shelf) so every trial knows its exact ground truth;
// cameras look straight down as in tricopter mode (gf::sim::camera_pose), or anywhere via look_at().
// Graphs are loaded from the source tree with the plugins of the build tree.
#pragma once

#include <map>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "graspflow/core/graspflow.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace gf::testing {

// An empty floor world; depth noise as given (the camera is the default 640x480, f = 525).
sim::World floor_world(sim::DepthNoise noise);
// The red 8 x 20 cm cylinder lying on the floor at (x, y), axis at yaw_deg.
sim::Object lying_cylinder(double x, double y, double yaw_deg, const std::string& id = "red");
// The red cylinder standing at (x, y) on a support whose top is at support_z.
sim::Object standing_cylinder(double x, double y, double support_z, const std::string& id = "red");
// A shelf box 0.5 x 1.2 x 0.8 m (top at 0.8 m) centred at (x, y).
sim::Shelf shelf(double x, double y, double yaw_deg = 0);

// Camera looking straight down from `position`, image top edge towards body yaw.
Eigen::Isometry3d look_down(const Eigen::Vector3d& position, double body_yaw_deg);

// The embedded graph inputs {rgb, depth, camera, pose} of a frame.
std::map<std::string, Packet> graph_inputs(const sim::Frame& f, const Camera& cam);

// Loads GF_SOURCE_DIR/<relpath> with the build tree's plugins (one registry for the whole test binary).
Graph load_graph(const std::string& relpath, const std::vector<std::string>& sets = {});
Registry& test_registry();
PluginLoader& test_loader();

// Writes GF_BINARY_DIR/accuracy/<name>.json (tmp + rename) and prints it.
void write_results(const std::string& name, const nlohmann::json& j);

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double mean() const;
  double max() const;
  double percentile(double p) const;
  nlohmann::json to_json(int digits_scale = 1) const;  // {n, mean, max, p50, p95}
};

}  // namespace gf::testing
