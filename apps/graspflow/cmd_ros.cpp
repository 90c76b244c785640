// graspflow ros GRAPH: run a graph as a ROS 1 node on live topics, publishing grasps, markers, the overlay
// and per-stage diagnostics.
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "graspflow/cli.hpp"
#include "graspflow/core/list.hpp"
#include "graspflow/graph_run.hpp"
#include "graspflow/ros/node.hpp"
#include "graspflow/stages/io/overlay.hpp"

namespace gf::cli {
namespace {

std::atomic<int> g_signal{0};
extern "C" void on_ros_signal(int sig) {
  g_signal = sig;
  ros1::request_stop();
}

// The pair the graph saw, as extra outputs of the bound graph (for markers and the overlay).
constexpr const char* kExtra[] = {"ros_rgb", "ros_depth", "ros_camera", "ros_pose"};

// What a delivered frame holds, by port type: every grasp and cylinder (lists too), blobs, the overlay's
// inputs.
struct Collected {
  ros1::FrameResults r;
  io::OverlayScene scene;
  const RgbImage* rgb = nullptr;
  std::vector<Cylinder> cylinder_list;
};

void collect(const Frame& f, Collected& c) {
  for (std::size_t i = 0; i < f.outputs.size(); ++i) {
    const Packet& p = f.outputs[i];
    if (p.empty()) continue;
    const std::string& name = (*f.names)[i];
    if (name == "ros_rgb") c.rgb = &p.get<RgbImage>();
    if (name == "ros_depth") c.r.depth = &p.get<DepthImage>();
    if (name == "ros_camera") c.r.camera = c.scene.camera = &p.get<Camera>();
    if (name == "ros_pose") c.r.pose = c.scene.pose = &p.get<Pose>();
    if (p.holds<Grasp>()) c.r.grasps.push_back(&p.get<Grasp>()), c.scene.grasp = &p.get<Grasp>();
    if (p.holds<Cylinder>())
      c.r.cylinders.push_back(&p.get<Cylinder>()), c.scene.cylinder = &p.get<Cylinder>();
    if (p.holds<Blobs>()) c.r.blobs.push_back(&p.get<Blobs>()), c.scene.blobs = &p.get<Blobs>();
    if (p.holds<Mask>()) c.scene.mask = &p.get<Mask>();
    if (p.holds<WorldPoint>()) c.scene.centroid = &p.get<WorldPoint>();
    if (p.holds<PlaneEdge>()) c.scene.plane_edge = &p.get<PlaneEdge>();
    if (p.holds<BlobClass>()) c.scene.blob_class = &p.get<BlobClass>();
    if (p.holds<Verdict>()) c.scene.verdict = &p.get<Verdict>();
    if (p.holds<Rejections>()) c.scene.rejected = &p.get<Rejections>();
    if (p.holds<PacketList>()) {
      const auto& l = p.get<PacketList>();
      for (std::size_t k = 0; k < l.size(); ++k) {
        if (!l.ok(k)) continue;
        if (l.items[k].holds<Grasp>()) c.r.grasps.push_back(&l.items[k].get<Grasp>());
        if (l.items[k].holds<Cylinder>()) {
          c.r.cylinders.push_back(&l.items[k].get<Cylinder>());
          c.cylinder_list.push_back(l.items[k].get<Cylinder>());
        }
      }
    }
  }
  if (!c.cylinder_list.empty()) c.scene.cylinders = &c.cylinder_list;
  c.r.ts_ns = f.timestamp_ns;
}

Json frame_json_without_extras(const Frame& f) {
  Json line = frame_json(f);
  for (const char* k : kExtra) line["outputs"].erase(k);
  return line;
}

Registrar reg(
    "ros",
    "Run a graph as a ROS 1 node: subscribe to RGB-D topics, publish grasps, markers, overlay, diagnostics",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::string graph, name = "graspflow", out;
        std::vector<std::string> sets;
        int threads = 1;
        double master_wait_s = 10, linger_s = 0.5;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("graph", o->graph, "Graph file")->required();
      add_repeatable(
          app, "--set", o->sets,
          "Override a param: node.param=VALUE (the source node is `source`: --set "
          "source.rgb_topic=\"/cam/rgb\"); ROS private params ~node/param do the same, --set wins");
      app.add_option("--name", o->name, "Node name")->capture_default_str();
      app.add_option("--threads", o->threads, "Worker threads for the streaming pipeline")
          ->check(CLI::Range(1, 256));
      app.add_option("--out", o->out, "Also write outputs.jsonl and summary.json here, as `run --out` does");
      app.add_option("--master-wait", o->master_wait_s, "Seconds to wait for the ROS master")
          ->capture_default_str();
      app.add_option("--linger", o->linger_s,
                     "Seconds the node stays up after the last frame so subscribers get the last messages")
          ->capture_default_str();
      o->plugins.add_to(app);
      app.allow_extras();  // ROS remappings: /camera/rgb/image_color:=/my/rgb __name:=grasp_node
      app.footer(
          "Subscribes (defaults: the TUM RGB-D bags' topics) to /camera/rgb/image_color, "
          "/camera/depth/image, "
          "/camera/rgb/camera_info, /tf, /tf_static; remap them with from:=to or --set source.rgb_topic=...\n"
          "Publishes ~grasp (geometry_msgs/PoseStamped, one per grasp), ~markers "
          "(visualization_msgs/MarkerArray),\n~overlay (sensor_msgs/Image, when subscribed), /diagnostics "
          "(per-stage latency and drops, 1 Hz). Ctrl-C ends it after the frames in flight.\n"
          "Example:\n"
          "  roscore & graspflow ros graphs/top_grasp.json & rosbag play rec.bag\n"
          "  rostopic echo /graspflow/grasp");
      return [o, &app]() -> int {
        std::vector<std::string> args = app.remaining();
        ros1::node_init(o->name, args, o->master_wait_s);
        if (!args.empty()) {
          std::cerr << "error: ros: unexpected argument `" << args.front()
                    << "` (ROS remappings are from:=to)\n";
          ros1::node_shutdown();
          return kUsage;
        }
        std::vector<std::string> sets = ros1::private_param_overrides();
        for (const auto& s : sets) std::cerr << "ros: private param " << s << "\n";
        sets.insert(sets.end(), o->sets.begin(), o->sets.end());
        Runtime rt(o->plugins);
        const GraphRunOptions ro{o->graph, "ros:live", "ros_source", o->out, sets, false};
        GraphSpec spec;
        try {
          spec = prepare_graph(ro, rt);
        } catch (...) {
          ros1::node_shutdown();
          throw;
        }
        std::string world = "world";
        for (const auto& n : spec.nodes)
          if (n.id == "source")
            if (auto it = n.params.find("world_frame"); it != n.params.end() && it->is_string())
              world = it->get<std::string>();
        for (const char* k : kExtra) spec.outputs.emplace_back(k, std::string("sync.") + (k + 4));
        if (!o->out.empty()) std::filesystem::create_directories(o->out);
        Graph g = Graph::compile(spec, rt.registry);
        ros1::Publishers pub(world);

        std::signal(SIGINT, on_ros_signal);
        std::signal(SIGTERM, on_ros_signal);
        std::cerr << "ros: " << ros1::node_name() << " running " << o->graph
                  << "; publishing ~grasp, ~markers, ~overlay, /diagnostics (Ctrl-C ends it)\n";

        std::mutex mu;
        std::condition_variable cv;
        bool done = false;
        uint64_t delivered = 0;
        auto diagnostics = [&] {
          std::vector<ros1::StageDiagnostics> st;
          for (const auto& n : g.profiler().stats())
            st.push_back({n.node, n.stage, n.calls, n.mean_us * 1e-3, n.p99_us * 1e-3, n.dropped});
          const ros1::ImageCounts images = ros1::image_counts();
          std::lock_guard<std::mutex> lock(mu);
          pub.diagnostics(st, {{"images received", images.received},
                               {"images waiting", images.waiting},
                               {"frames delivered", delivered},
                               {"grasps published", pub.grasps_published()},
                               {"dropped", g.profiler().dropped_total()}});
        };
        std::thread diag([&] {
          std::unique_lock<std::mutex> lock(mu);
          while (!cv.wait_for(lock, std::chrono::seconds(1), [&] { return done; })) {
            lock.unlock();
            diagnostics();
            lock.lock();
          }
        });
        std::ostringstream lines;
        RunSummary sum;
        std::exception_ptr error;
        try {
          sum = g.stream(StreamOptions{o->threads, 0, nullptr, nullptr}, [&](const Frame& f) {
            Collected c;
            collect(f, c);
            if (c.rgb && pub.wants_overlay()) c.r.overlay = io::draw_overlay(c.rgb->mat, c.scene);
            pub.publish(c.r);
            std::lock_guard<std::mutex> lock(mu);
            ++delivered;
            if (!o->out.empty()) lines << frame_json_without_extras(f).dump() << "\n";
          });
        } catch (...) {
          error = std::current_exception();
        }
        std::this_thread::sleep_for(std::chrono::duration<double>(o->linger_s));
        {
          std::lock_guard<std::mutex> lock(mu);
          done = true;
        }
        cv.notify_all();
        diag.join();
        diagnostics();
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        const uint64_t grasps = pub.grasps_published();
        ros1::node_shutdown();
        if (error) std::rethrow_exception(error);
        if (!o->out.empty()) {
          write_file_atomic(o->out + "/outputs.jsonl", lines.str());
          write_file_atomic(o->out + "/summary.json",
                            run_summary_json(ro, sum, g, o->threads).dump(2) + "\n");
        }
        std::cerr << "ros: " << sum.frames << " frames in, " << sum.delivered << " with outputs, "
                  << g.profiler().dropped_total() << " dropped" << dropped_reasons(g) << "; " << grasps
                  << " grasps published; " << sum.wall_s << " s\n";
        return kOk;
      };
    });

}  // namespace
}  // namespace gf::cli
