// graspflow as a ROS 1 node, without any ROS type in this header (see bag.hpp for why).
//
// One process, one node: `graspflow ros GRAPH` calls node_init() (ros::init with the command line's
// remappings, no SIGINT handler of ROS's own), then runs the graph with the streaming runtime behind a
// `ros_source` node (plugins/ros), whose LiveInput subscribes to the image, CameraInfo and transform
// topics; every delivered frame goes to Publishers. libgraspflow_ros_bridge.so is shared so that the
// program and the plugin see the same node and the same stop flag.
//
// Threads: ROS callbacks run on an AsyncSpinner (2 threads); LiveInput hands events to the runtime's source
// thread through a bounded queue; Publishers are called from the runtime's delivery thread and from the
// 1 Hz diagnostics timer of the caller.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/ros/bag.hpp"

namespace gf::ros1 {

// ros::init(name) with the `from:=to` remappings and `__name:=`/`__ns:=` of `args`, which are removed from
// it; then the master is contacted. Throws std::runtime_error when the master cannot be reached within
// `master_wait_s` (the message says which ROS_MASTER_URI was tried).
void node_init(const std::string& name, std::vector<std::string>& args, double master_wait_s);
bool node_running();   // node_init() done and ROS not shut down
void node_shutdown();  // stops the spinner and ros::shutdown(); idempotent
std::string node_name();
// The node's private params as graph overrides: `~red/hue: [170, 10]` -> "red.hue=[170,10]". Params
// under `~source/` reach the source (topics, queue_size).
std::vector<std::string> private_param_overrides();

// Ends every LiveInput: queued events are still handed out, then next() returns nullopt (the stream ends
// and the runtime flushes `sync` and the frames in flight). Async-signal-safe.
void request_stop();
bool stop_requested();

// Colour and depth images the node's live inputs have taken off their topics, and how many of them still
// wait for their CameraInfo or transforms (the rest are queued for the graph or counted as overflow). The
// node publishes both on /diagnostics ("images received", "images waiting"): once received equals what was
// published and none waits, every image is decided and Ctrl-C loses none.
struct ImageCounts {
  uint64_t received = 0, waiting = 0;
};
ImageCounts image_counts();

// The live image stream. An event waits (at most pose_wait_s of wall time) for a CameraInfo stamped at or
// after it and, for a colour image, for the transforms that give its pose, so that the live node decides
// as rosbag_source does on the same messages; past the wait it goes with what there is.
class LiveInput {
 public:
  LiveInput(const Topics& topics, std::size_t queue_size, double pose_wait_s);
  ~LiveInput();
  LiveInput(const LiveInput&) = delete;
  LiveInput& operator=(const LiveInput&) = delete;
  // The next event (ok or with a drop reason), waiting for it; nullopt once stopped and drained.
  std::optional<ImageMsg> next();
  // Events dropped because the queue was full (the graph fell behind) since the last call.
  uint64_t take_overflow();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What one delivered frame gives to publish; pointers may be null.
struct FrameResults {
  int64_t ts_ns = 0;
  const gf::Camera* camera = nullptr;
  const gf::Pose* pose = nullptr;
  const gf::DepthImage* depth = nullptr;
  std::vector<const gf::Grasp*> grasps;
  std::vector<const gf::Cylinder*> cylinders;
  std::vector<const gf::Blobs*> blobs;
  cv::Mat overlay;  // CV_8UC3 RGB, empty = none
};

struct StageDiagnostics {
  std::string node, stage;
  uint64_t calls = 0;
  double mean_ms = 0, p99_ms = 0;
  std::map<std::string, uint64_t> dropped;
};

// Advertised under the node's private namespace: ~grasp (geometry_msgs/PoseStamped, one per grasp with a
// mode), ~markers (visualization_msgs/MarkerArray: cylinders, grasp approach arrows, blob centres
// back-projected with the depth), ~overlay (sensor_msgs/Image rgb8); and /diagnostics
// (diagnostic_msgs/DiagnosticArray).
class Publishers {
 public:
  explicit Publishers(const std::string& world_frame);
  ~Publishers();
  bool wants_overlay() const;  // someone subscribes to ~overlay
  void publish(const FrameResults& r);
  void diagnostics(const std::vector<StageDiagnostics>& stages,
                   const std::map<std::string, uint64_t>& totals);
  uint64_t grasps_published() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gf::ros1
