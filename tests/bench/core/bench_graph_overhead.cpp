// graphs/detect.json (hsv_threshold -> blob_detect -> back_project) run embedded, against the same three
// stage functions called directly, on the same simulated 640x480 frame, in the same process.
// Figure `detect_graph_vs_direct_ratio` (target <= 1.05), and both times in ms (medians of interleaved runs).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <stdexcept>

#include "bench_figures.hpp"
#include "graspflow/core/graspflow.hpp"
#include "graspflow/plugins/types.hpp"
#include "graspflow/stages/geometry/back_project.hpp"
#include "graspflow/stages/geometry/support_cut.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "graspflow/stages/vision/blob_detect.hpp"
#include "graspflow/stages/vision/hsv_threshold.hpp"

int main() {
  using Clock = std::chrono::steady_clock;
  gf::sim::Simulator sim(gf::sim::load_world(GF_SOURCE_DIR "/examples/worlds/two_cylinders.json"), 1);
  const Eigen::Isometry3d T = gf::sim::camera_pose({1.0, 0.9, 1.2}, {0, 0, 0});
  gf::sim::Frame fr = sim.render(T, 0);
  gf::Camera cam = sim.camera();

  gf::Registry registry;
  gf::PluginLoader loader(registry);
  loader.add_search_path(GF_BINARY_DIR "/plugins");
  gf::Graph g = gf::Graph::load(GF_SOURCE_DIR "/graphs/detect.json", loader);
  std::map<std::string, gf::Packet> in{{"rgb", gf::Packet::make(gf::RgbImage{fr.rgb}, 0)},
                                       {"depth", gf::Packet::make(gf::DepthImage{fr.depth}, 0)},
                                       {"camera", gf::Packet::make(cam, 0)},
                                       {"pose", gf::Packet::make(gf::Pose{T}, 0)}};

  // The direct path with the graph's own parameters.
  const auto& nodes = g.spec().nodes;
  // The nodes of detect_red.json, flattened into detect.json under its node `detect`.
  auto params = [&](const std::string& id) {
    const gf::NodeSpec* n = g.spec().node(id);
    if (!n) throw std::runtime_error("detect.json has no node `" + id + "` (its nodes changed?)");
    return n->params;
  };
  gf::vision::HsvConfig hc;
  auto red = params("detect/red");
  hc.hue = {red["hue"][0], red["hue"][1]};
  hc.saturation = {red["saturation"][0], red["saturation"][1]};
  hc.value = {red["value"][0], red["value"][1]};
  gf::vision::HsvThreshold hsv(hc);
  auto blob_config = [&](const std::string& id) {
    gf::vision::BlobConfig c;
    auto bp = params(id);
    c.min_area_px = bp.value("min_area_px", c.min_area_px);
    c.merge_distance_px = bp.value("merge_distance_px", c.merge_distance_px);
    c.max_blobs = bp.value("max_blobs", c.max_blobs);
    return c;
  };
  const gf::vision::BlobConfig rc = blob_config("detect/regions"), bc = blob_config("detect/blobs");
  gf::geometry::SupportCutConfig sc;
  sc.max_object_m = params("detect/support").value("max_object_m", sc.max_object_m);
  gf::geometry::BackProjectConfig pc;
  pc.window_px = params("centres").value("window_px", pc.window_px);
  (void)nodes;

  std::size_t sink = 0;
  auto direct = [&] {
    const cv::Mat red = hsv.apply(fr.rgb);
    const cv::Mat mask =
        gf::geometry::support_cut(red, gf::vision::blob_detect(red, rc), fr.depth, cam, sc).mask;
    gf::Blobs b = gf::vision::blob_detect(mask, bc);
    gf::Points p = gf::geometry::back_project(b, fr.depth, cam, T, pc);
    sink += p.xyz.size();
  };
  auto graph = [&] {
    gf::Frame f = g.run(in, 0);
    sink += f.output("points").get<gf::Points>().xyz.size();
  };
  // Interleave rounds so that machine noise hits both paths alike; compare medians.
  const int rounds = 41, reps = 20;
  std::vector<double> td, tg;
  for (int r = 0; r < rounds; ++r) {
    auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) direct();
    auto t1 = Clock::now();
    for (int i = 0; i < reps; ++i) graph();
    auto t2 = Clock::now();
    td.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count() / reps);
    tg.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count() / reps);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const double md = median(td), mg = median(tg);
  if (sink == 0) std::cerr << "warning: no blob found in the benchmark frame\n";
  gf::bench::write_figures("bench_graph_overhead",
                           {{"detect_direct_ms", md},
                            {"detect_graph_ms", mg},
                            {"detect_graph_vs_direct_ratio", mg / md},
                            {"detect_blobs_found", sink / std::size_t(rounds * reps * 2)}});
  return 0;
}
