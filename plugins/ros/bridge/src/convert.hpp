// Between ROS messages and graspflow's plain values (C++17 only: includes ROS message headers). Shared by
// the bag reader/writer and the live node, so a bag and a live topic decode the same bytes the same way.
#pragma once

#include <geometry_msgs/Transform.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <optional>
#include <string>

#include "graspflow/ros/bag.hpp"

namespace gf::ros1 {

inline int64_t to_ns(const ros::Time& t) {
  return int64_t(t.sec) * 1'000'000'000 + int64_t(t.nsec);
}
// Header stamps may be 0 (a simulated clock starts there); bag times may not (rosbag refuses them).
ros::Time to_time(int64_t ns);
ros::Time to_bag_time(int64_t ns);

// What went wrong with one message, or nothing.
struct Problem {
  std::string reason, detail;
};

// Image message -> CV_8UC3 RGB (rgb8, bgr8, mono8, rgba8, bgra8) or CV_32FC1 metres (16UC1 mm, 32FC1 m).
// The mat does not alias the message's data.
std::optional<Problem> decode_image(const sensor_msgs::Image& msg, bool is_rgb, cv::Mat& out);
// CameraInfo -> intrinsics (K); a K with fx or fy <= 0 is a problem.
std::optional<Problem> camera_from_info(const sensor_msgs::CameraInfo& info, gf::Camera& out);
// A decoded image against its camera: the same width and height.
std::optional<Problem> check_size(const cv::Mat& m, const gf::Camera& cam);

sensor_msgs::Image rgb_msg(int64_t ts_ns, const std::string& frame, const cv::Mat& rgb);
sensor_msgs::Image depth_msg(int64_t ts_ns, const std::string& frame, const cv::Mat& depth_m);
sensor_msgs::CameraInfo info_msg(int64_t ts_ns, const std::string& frame, const gf::Camera& camera);

io::PoseEntry pose_entry(int64_t ts_ns, const geometry_msgs::Transform& t);
geometry_msgs::Transform transform_msg(const Eigen::Isometry3d& T);

// "/camera/rgb/image_color message 3 (stamp 1305031102.175304)"
std::string where(const std::string& topic, std::size_t index, int64_t ts_ns);

}  // namespace gf::ros1
