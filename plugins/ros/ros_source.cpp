// ros_source: live ROS topics as a stream of rgb and depth events (what `graspflow ros GRAPH` runs).
#include <iostream>

#include "../io/warnings.hpp"
#include "graspflow/core/registry.hpp"
#include "graspflow/ros/node.hpp"
#include "topic_params.hpp"

namespace gf {
namespace {

class RosSourceNode final : public SourceStage {
 public:
  enum Out { kRgb, kDepth, kCamera, kPose };
  static Contract contract() {
    Contract c{
        "ros_source",
        "Subscribes to the colour, depth, CameraInfo and transform topics of a running ROS node (`graspflow "
        "ros GRAPH` starts it) and emits the events rosbag_source emits for the same messages: an event "
        "waits "
        "up to pose_wait_ms for its CameraInfo and pose. Events wait for the graph in a queue of queue_size; "
        "when the graph falls behind, the oldest is dropped and counted as `overflow`. The stream ends on "
        "Ctrl-C, after the queued events."};
    c.output("rgb", "rgb_image", "colour image, RGB order");
    c.output("depth", "depth_image", "depth in metres, NaN where missing");
    c.output("camera", "camera", "intrinsics from CameraInfo");
    c.output("pose", "pose", "T_world_camera at the rgb stamp");
    ros1::declare_topic_params(c);
    c.param_int("queue_size", 8, 1, 10000, "events",
                "events waiting for the graph; past it the oldest is dropped");
    c.param_double("pose_wait_ms", 200, 0, 10000, "ms",
                   "how long an image waits for its CameraInfo and transforms before it goes without");
    c.mark_source();
    return c;
  }
  explicit RosSourceNode(const Params& p)
      : in_(ros1::topics_from(p), std::size_t(p.get_int("queue_size")), p.get_double("pose_wait_ms") * 1e-3) {
  }

  bool produce(Context& ctx) override {
    std::optional<ros1::ImageMsg> m = in_.next();
    if (!m) return false;
    ctx.set_timestamp_ns(m->ts_ns);
    if (const uint64_t lost = in_.take_overflow()) {
      warn_.warn("overflow", std::to_string(lost) + " events dropped: the graph fell behind the topics");
      overflow_ += lost;
    }
    if (!m->ok()) {
      warn_.warn(m->reason, m->message);
      ctx.drop(m->reason);
      return true;
    }
    if (m->is_rgb) {
      ctx.output(kRgb, RgbImage{m->mat});
      if (m->pose)
        ctx.output(kPose, Pose{*m->pose});
      else
        warn_.warn("no pose", "no camera pose at " + m->frame_id + ": " + m->pose_why);
    } else {
      ctx.output(kDepth, DepthImage{m->mat});
    }
    ctx.output(kCamera, m->camera);
    if (overflow_) ctx.drop("overflow", std::exchange(overflow_, 0));
    return true;
  }

 private:
  ros1::LiveInput in_;
  uint64_t overflow_ = 0;
  io::Warnings warn_{"ros_source"};
};

}  // namespace

void register_ros_source(Registry& r) {
  r.add<RosSourceNode>();
}

}  // namespace gf
