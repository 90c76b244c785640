// Plugin `ros`: ROS 1 bags (rosbag_source) and live ROS topics (ros_source, run by `graspflow ros`) as
// sources of rgb and depth events, paired by `sync` like every other recorded stream.
#include "graspflow/core/plugin.hpp"

namespace gf {
void register_rosbag_source(Registry& r);
void register_ros_source(Registry& r);
}  // namespace gf

static void register_ros(gf::Registry* r) {
  gf::register_rosbag_source(*r);
  gf::register_ros_source(*r);
}

GF_PLUGIN("ros", "0.1.0", register_ros)
