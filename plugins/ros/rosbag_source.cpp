// rosbag_source: a ROS 1 bag as a stream of rgb and depth events in header-stamp order (pair them with
// `sync`, which `graspflow run --stream file.bag` puts in front of the graph).
#include <iostream>

#include "../io/warnings.hpp"
#include "graspflow/core/registry.hpp"
#include "topic_params.hpp"

namespace gf {
namespace {

class RosbagSourceNode final : public SourceStage {
 public:
  enum Out { kRgb, kDepth, kCamera, kPose };
  static Contract contract() {
    Contract c{
        "rosbag_source",
        "Reads a ROS 1 bag (.bag): the colour and depth image topics, one event per message in header-stamp "
        "order (bag times are ignored). An rgb event emits rgb + camera + pose at the image stamp, a depth "
        "event depth + camera; intrinsics from the latest CameraInfo, the pose from /tf and /tf_static "
        "(world_frame -> the image's frame_id, interpolated at the stamp) or from pose_topic. A message "
        "with a wrong encoding, a data size that does not fit, or no CameraInfo is warned about, skipped "
        "and counted; a truncated or unindexed bag is an error naming the file."};
    c.output("rgb", "rgb_image", "colour image, RGB order");
    c.output("depth", "depth_image", "depth in metres (16UC1 / 1000, 32FC1 as is), NaN where missing");
    c.output("camera", "camera", "intrinsics from CameraInfo (K, width, height)");
    c.output("pose", "pose", "T_world_camera at the rgb stamp (absent when the bag has none there)");
    c.param_path("path", PathRole::Read, "the .bag file");
    ros1::declare_topic_params(c);
    c.mark_source();
    return c;
  }
  explicit RosbagSourceNode(const Params& p) : bag_(p.get_string("path"), ros1::topics_from(p)) {
    for (const auto& is : bag_.issues()) {
      if (is.reason.empty()) {
        std::cerr << "warning: rosbag_source: " << is.message << "\n";
        continue;
      }
      warn_.warn(is.reason, is.message);
      pending_.add(is.reason);
    }
    if (bag_.size() == 0) std::cerr << "warning: rosbag_source: " << bag_.path() << ": empty stream\n";
    if (bag_.size() > 0 && !bag_.has_poses())
      std::cerr << "warning: rosbag_source: " << bag_.path() << ": no camera pose in the bag (nothing on "
                << p.get_string("tf_topic") << " or " << p.get_string("tf_static_topic")
                << (p.get_string("pose_topic").empty() ? "" : " or " + p.get_string("pose_topic"))
                << "): frames carry no pose\n";
  }
  int64_t frame_count() const override { return int64_t(bag_.size()); }

  bool produce(Context& ctx) override {
    if (next_ >= bag_.size()) {
      if (pending_.empty()) return false;
      pending_.report_one(ctx);
      return true;
    }
    const std::size_t i = next_++;
    ctx.set_timestamp_ns(bag_.stamp_ns(i));
    ros1::ImageMsg m = bag_.load(i);
    if (!m.ok()) {
      warn_.warn(m.reason, m.message);
      ctx.drop(m.reason);
      return true;
    }
    if (m.is_rgb) {
      ctx.output(kRgb, RgbImage{m.mat});
      if (m.pose)
        ctx.output(kPose, Pose{*m.pose});
      else if (bag_.has_poses())
        warn_.warn("no pose", bag_.path() + ": no camera pose at " + m.frame_id + " stamp: " + m.pose_why);
    } else {
      ctx.output(kDepth, DepthImage{m.mat});
    }
    ctx.output(kCamera, m.camera);
    pending_.report_one(ctx);
    return true;
  }

 private:
  ros1::BagReader bag_;
  std::size_t next_ = 0;
  io::PendingDrops pending_;  // messages that could not be indexed, by reason
  io::Warnings warn_{"rosbag_source"};
};

}  // namespace

void register_rosbag_source(Registry& r) {
  r.add<RosbagSourceNode>();
}

}  // namespace gf
