// The topic and frame params that rosbag_source and ros_source share, and the Topics they make.
#pragma once

#include "graspflow/core/contract.hpp"
#include "graspflow/ros/bag.hpp"

namespace gf::ros1 {

inline void declare_topic_params(Contract& c) {
  const Topics d;
  c.param_string("rgb_topic", d.rgb, "sensor_msgs/Image: rgb8, bgr8 or mono8 (rgba8, bgra8 too)");
  c.param_string("depth_topic", d.depth, "sensor_msgs/Image: 16UC1 (mm) or 32FC1 (m), registered to rgb");
  c.param_string("camera_info_topic", d.camera_info, "sensor_msgs/CameraInfo of the colour camera (K)");
  c.param_string("tf_topic", d.tf, "tf2_msgs/TFMessage: the camera pose, world_frame -> image frame_id");
  c.param_string("tf_static_topic", d.tf_static, "tf2_msgs/TFMessage: static transforms of the chain");
  c.param_string("pose_topic", d.pose,
                 "geometry_msgs/PoseStamped of the camera in the world, instead of tf (empty: use tf)");
  c.param_string("world_frame", d.world_frame, "the world frame of the pose (a leading / is ignored)");
}

inline Topics topics_from(const Params& p) {
  Topics t;
  t.rgb = p.get_string("rgb_topic");
  t.depth = p.get_string("depth_topic");
  t.camera_info = p.get_string("camera_info_topic");
  t.tf = p.get_string("tf_topic");
  t.tf_static = p.get_string("tf_static_topic");
  t.pose = p.get_string("pose_topic");
  t.world_frame = p.get_string("world_frame");
  return t;
}

}  // namespace gf::ros1
