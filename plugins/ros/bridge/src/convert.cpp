#include "convert.hpp"

#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>

#include "graspflow/stages/io/image_io.hpp"
#include "graspflow/stages/io/tum_writer.hpp"

namespace gf::ros1 {

ros::Time to_time(int64_t ns) {
  ros::Time t;
  t.fromNSec(uint64_t(std::max<int64_t>(ns, 0)));
  return t;
}
ros::Time to_bag_time(int64_t ns) {
  return to_time(std::max<int64_t>(ns, 1));
}

std::string where(const std::string& topic, std::size_t index, int64_t ts_ns) {
  return topic + " message " + std::to_string(index) + " (stamp " + io::format_stamp(ts_ns) + ")";
}

std::optional<Problem> decode_image(const sensor_msgs::Image& msg, bool is_rgb, cv::Mat& out) {
  namespace enc = sensor_msgs::image_encodings;
  const std::string& e = msg.encoding;
  int type = -1, code = -1;
  if (is_rgb) {
    if (e == enc::RGB8) type = CV_8UC3;
    if (e == enc::BGR8) type = CV_8UC3, code = cv::COLOR_BGR2RGB;
    if (e == enc::MONO8) type = CV_8UC1, code = cv::COLOR_GRAY2RGB;
    if (e == enc::RGBA8) type = CV_8UC4, code = cv::COLOR_RGBA2RGB;
    if (e == enc::BGRA8) type = CV_8UC4, code = cv::COLOR_BGRA2RGB;
    if (type < 0)
      return Problem{"wrong encoding",
                     "colour encoding `" + e + "` is not one of rgb8, bgr8, mono8, rgba8, bgra8"};
  } else {
    if (e == enc::TYPE_16UC1 || e == enc::MONO16) type = CV_16UC1;
    if (e == enc::TYPE_32FC1) type = CV_32FC1;
    if (type < 0)
      return Problem{"wrong encoding", "depth encoding `" + e + "` is not 16UC1 (mm) or 32FC1 (m)"};
    if (msg.is_bigendian) return Problem{"wrong encoding", "big-endian depth (" + e + ") is not supported"};
  }
  const std::size_t row = std::size_t(msg.width) * CV_ELEM_SIZE(type);
  if (msg.width == 0 || msg.height == 0)
    return Problem{"size mismatch",
                   "image is " + std::to_string(msg.width) + "x" + std::to_string(msg.height)};
  if (msg.step < row || std::size_t(msg.step) * msg.height != msg.data.size())
    return Problem{"size mismatch", "data holds " + std::to_string(msg.data.size()) + " bytes, but " +
                                        std::to_string(msg.width) + "x" + std::to_string(msg.height) + " " +
                                        e + " with step " + std::to_string(msg.step) + " needs " +
                                        std::to_string(std::size_t(msg.step) * msg.height)};
  const cv::Mat view(int(msg.height), int(msg.width), type, const_cast<uint8_t*>(msg.data.data()),
                     std::size_t(msg.step));
  if (is_rgb) {
    if (code < 0)
      out = view.clone();
    else
      cv::cvtColor(view, out, code);
  } else if (type == CV_16UC1) {
    out = io::depth_to_metres(view, 1000.0);
  } else {
    out = view.clone();
    for (int y = 0; y < out.rows; ++y) {
      float* p = out.ptr<float>(y);
      for (int x = 0; x < out.cols; ++x)
        if (!(p[x] > 0) || std::isinf(p[x])) p[x] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  return std::nullopt;
}

std::optional<Problem> camera_from_info(const sensor_msgs::CameraInfo& info, gf::Camera& out) {
  if (!(info.K[0] > 0) || !(info.K[4] > 0) || info.width == 0 || info.height == 0)
    return Problem{"bad camera_info", "K has fx " + std::to_string(info.K[0]) + ", fy " +
                                          std::to_string(info.K[4]) + " for " + std::to_string(info.width) +
                                          "x" + std::to_string(info.height)};
  out = gf::Camera{};
  out.width = int(info.width);
  out.height = int(info.height);
  out.fx = info.K[0];
  out.fy = info.K[4];
  out.cx = info.K[2];
  out.cy = info.K[5];
  out.depth_scale = 1000;  // only for writing PNGs back; depth arrives as metres or mm
  return std::nullopt;
}

std::optional<Problem> check_size(const cv::Mat& m, const gf::Camera& cam) {
  if (m.cols == cam.width && m.rows == cam.height) return std::nullopt;
  return Problem{"size mismatch", "image is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                      ", the camera_info is " + std::to_string(cam.width) + "x" +
                                      std::to_string(cam.height)};
}

namespace {
sensor_msgs::Image image_msg(int64_t ts_ns, const std::string& frame, const cv::Mat& m, const char* enc) {
  sensor_msgs::Image msg;
  msg.header.stamp = to_time(ts_ns);
  msg.header.frame_id = frame;
  msg.width = uint32_t(m.cols);
  msg.height = uint32_t(m.rows);
  msg.encoding = enc;
  msg.is_bigendian = 0;
  msg.step = uint32_t(m.cols * m.elemSize());
  msg.data.resize(std::size_t(msg.step) * msg.height);
  for (int y = 0; y < m.rows; ++y) std::memcpy(&msg.data[std::size_t(y) * msg.step], m.ptr(y), msg.step);
  return msg;
}
}  // namespace

sensor_msgs::Image rgb_msg(int64_t ts_ns, const std::string& frame, const cv::Mat& rgb) {
  return image_msg(ts_ns, frame, rgb, sensor_msgs::image_encodings::RGB8.c_str());
}
sensor_msgs::Image depth_msg(int64_t ts_ns, const std::string& frame, const cv::Mat& depth_m) {
  return image_msg(ts_ns, frame, depth_m, sensor_msgs::image_encodings::TYPE_32FC1.c_str());
}

sensor_msgs::CameraInfo info_msg(int64_t ts_ns, const std::string& frame, const gf::Camera& c) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = to_time(ts_ns);
  m.header.frame_id = frame;
  m.width = uint32_t(c.width);
  m.height = uint32_t(c.height);
  m.distortion_model = "plumb_bob";
  m.D = {0, 0, 0, 0, 0};
  m.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  m.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
  return m;
}

io::PoseEntry pose_entry(int64_t ts_ns, const geometry_msgs::Transform& t) {
  io::PoseEntry p;
  p.ts_ns = ts_ns;
  p.t = {t.translation.x, t.translation.y, t.translation.z};
  p.q = Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z);
  // Keep a quaternion that is unit to rounding as it is, so a TUM trajectory written to /tf and read back
  // interpolates to the same bits as groundtruth.txt does.
  if (std::abs(p.q.squaredNorm() - 1.0) > 1e-12) p.q.normalize();
  return p;
}

geometry_msgs::Transform transform_msg(const Eigen::Isometry3d& T) {
  geometry_msgs::Transform m;
  const Eigen::Quaterniond q(T.rotation());
  m.translation.x = T.translation().x();
  m.translation.y = T.translation().y();
  m.translation.z = T.translation().z();
  m.rotation.x = q.x();
  m.rotation.y = q.y();
  m.rotation.z = q.z();
  m.rotation.w = q.w();
  return m;
}

}  // namespace gf::ros1
