// The graphs the mission runs, one perception step (render from the true pose, run a graph with the
// estimated pose) and the overlay of a decision.
#include "mission_impl.hpp"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace gf::mission {
using namespace detail;

#ifndef GF_MISSION_SOURCE_GRAPHS
#define GF_MISSION_SOURCE_GRAPHS ""
#endif
#ifndef GF_MISSION_SOURCE_SCRIPTS
#define GF_MISSION_SOURCE_SCRIPTS ""
#endif
#ifndef GF_MISSION_INSTALL_GRAPHS
#define GF_MISSION_INSTALL_GRAPHS ""
#endif

namespace fs = std::filesystem;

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

Perception::Perception(PluginLoader& loader, const std::string& dir)
    : detect_(Graph::load((fs::path(dir) / "detect.json").string(), loader)),
      top_(Graph::load((fs::path(dir) / "top_grasp.json").string(), loader)),
      side_(Graph::load((fs::path(dir) / "side_grasp.json").string(), loader)),
      forward_(Graph::load(
          (fs::path(dir) /
           (fs::exists(fs::path(dir) / "side_forward.json") ? "side_forward.json" : "side_grasp.json"))
              .string(),
          loader)) {}

nlohmann::json Perception::latency_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto* g : {&detect_, &top_, &side_, &forward_})
    for (const auto& s : g->profiler().stats())
      if (s.calls > 0)
        j[g->spec().name + "." + s.node] = {
            {"p50", s.p50_us / 1000.0}, {"p99", s.p99_us / 1000.0}, {"calls", s.calls}};
  return j;
}

Mission::Impl::View Mission::Impl::perceive(Graph& g, const Eigen::Vector3d* expected) {
  View v;
  v.est = drone.odometry();
  v.T_est_camera = drone.camera_from(v.est);
  const int64_t ts = drone.time_ns() + (++tick);
  v.frame = sim.render(drone.true_camera(), ts);
  gf::Pose pose{v.T_est_camera};
  // A stage that fails on this frame (bad input it cannot handle) refuses the view, it never ends the
  // mission: the view has no outputs, so every step that reads it refuses or retries with its reason.
  try {
    std::map<std::string, Packet> in{{"rgb", Packet::make(gf::RgbImage{v.frame.rgb}, ts)},
                                     {"depth", Packet::make(gf::DepthImage{v.frame.depth}, ts)},
                                     {"camera", Packet::make(camera, ts)},
                                     {"pose", Packet::make(pose, ts)}};
    const auto& names = g.input_names();
    if (expected && std::find(names.begin(), names.end(), "target") != names.end())
      in.emplace("target", Packet::make(WorldPoint{*expected, true, 1, ""}, ts));
    v.out = g.run(in, ts);
  } catch (const std::exception& e) {
    v.out = gf::Frame{};
    log(std::string("perception error (view refused): ") + e.what());
  }
  flight.observe(v.frame, v.T_est_camera, camera);
  return v;
}

// The overlay of a decision: blobs, centroid, cylinder axis, plane edge, grasp point, and the decision.
void Mission::Impl::overlay(const View& v, const std::string& step, const std::string& text,
                            const gf::Grasp* plan_override) {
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
    if (auto q = px(g->point)) cv::drawMarker(bgr, *q, cv::Scalar(0, 0, 255), cv::MARKER_TILTED_CROSS, 18, 2);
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

}  // namespace gf::mission
