// ROS 1 bags of RGB-D streams, read and written without any ROS type in this header.
//
// The ROS message headers compile only as C++17, so everything that includes them lives in the C++17
// library graspflow_ros_bridge (plugins/ros/bridge); the C++20 rest of graspflow (the `ros` plugin's stage
// adapters, `graspflow convert`, `graspflow ros`) sees only this header and node.hpp.
//
// Reading: the colour and depth image topics become one event each, in header-stamp order (colour first
// on equal stamps, as tum_source merges); bag times are used for nothing. Each image is checked when it is
// loaded: encodings rgb8, bgr8, mono8 (colour), 16UC1 (millimetres) and 32FC1 (metres) (depth); the data
// size against width x height x step; the intrinsics from the latest CameraInfo stamped at or before the
// image (or the first one), whose size must match. The camera pose is T_world_frame_id from /tf and
// /tf_static (the chain from the image's frame_id up to `world_frame`, each edge interpolated at the image
// stamp, like groundtruth.txt in a TUM folder), or from a PoseStamped topic. A bad message is a value with a
// reason ("wrong encoding", "size mismatch", "missing camera_info", "unreadable message"), never a throw.
// A bag that cannot be opened (truncated, unindexed, not a bag) throws BagError naming the file and what
// to do.
//
//   gf::ros1::BagReader bag("rec.bag", {});
//   for (std::size_t i = 0; i < bag.size(); ++i) { gf::ros1::ImageMsg m = bag.load(i); if (m.ok()) ... }
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspflow/stages/io/tum_index.hpp"
#include "graspflow/stages/types.hpp"

namespace gf::ros1 {

// The topics of the TUM RGB-D bags by default; every one is a param of rosbag_source and ros_source.
struct Topics {
  std::string rgb = "/camera/rgb/image_color";
  std::string depth = "/camera/depth/image";
  std::string camera_info = "/camera/rgb/camera_info";
  std::string tf = "/tf";
  std::string tf_static = "/tf_static";
  std::string pose;                   // geometry_msgs/PoseStamped of the camera in the world; "" = use tf
  std::string world_frame = "world";  // a leading '/' (TUM bags: "/world") is ignored everywhere
};

// Thrown when a bag cannot be read at all; the message names the file and the cause.
class BagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The tf tree of a recording: each edge parent -> child a time series (or one static transform). The pose
// of a frame at a stamp is the chain of edges up to the wanted root, each interpolated at that stamp
// (translation linearly, rotation by slerp; no extrapolation), as tf2 does.
class TfTree {
 public:
  void add(const std::string& parent, const std::string& child, const io::PoseEntry& T_parent_child,
           bool is_static);
  // T_root_frame at ts_ns; nullopt with `why` set ("no transform from world to camera_optical", "stamp
  // 12.5 s outside the transforms of world -> kinect (10.0 to 12.0 s)").
  std::optional<Eigen::Isometry3d> lookup(const std::string& root, const std::string& frame, int64_t ts_ns,
                                          std::string* why) const;
  bool empty() const { return edges_.empty(); }
  // Latest stamp of any dynamic edge on the chain (for a live node: has the chain caught up with ts?).
  std::optional<int64_t> chain_latest(const std::string& root, const std::string& frame) const;

 private:
  struct Edge {
    std::string parent;
    std::vector<io::PoseEntry> samples;  // sorted by stamp
    bool is_static = false;
  };
  std::map<std::string, Edge> edges_;  // by child frame
};

std::string strip_slash(const std::string& frame);

// One decoded image message.
struct ImageMsg {
  bool is_rgb = true;
  int64_t ts_ns = 0;
  std::string frame_id;
  cv::Mat mat;  // rgb: CV_8UC3 RGB order; depth: CV_32FC1 metres, NaN = missing
  gf::Camera camera;
  std::optional<Eigen::Isometry3d> pose;  // rgb only: T_world_camera at ts_ns, when the bag has it
  std::string pose_why;                   // why there is no pose
  std::string reason;                     // "" = usable; else the drop reason
  std::string message;                    // the whole warning line (file, topic, message index)
  bool ok() const { return reason.empty(); }
};

struct BagIssue {
  std::string reason, message;
};

class BagReader {
 public:
  // Opens and indexes the bag (headers of the image messages; every CameraInfo, tf and pose message).
  // Throws BagError when it cannot be read.
  BagReader(const std::string& path, const Topics& topics);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  std::size_t size() const;  // image events
  bool is_rgb(std::size_t i) const;
  int64_t stamp_ns(std::size_t i) const;
  ImageMsg load(std::size_t i) const;
  // Messages that could not even be indexed (unreadable headers), and "no camera_info" / "no image on the
  // topic" notes, in bag order.
  const std::vector<BagIssue>& issues() const;
  const std::string& path() const;
  // False when the bag has no transform (and no pose topic message) at all: no frame can have a pose.
  bool has_poses() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes a bag (to PATH.tmp, renamed to PATH on close(), so a reader never sees half a bag): images as
// rgb8 / 32FC1 with frame_id `camera_frame`, CameraInfo, and the camera pose as /tf world -> camera_frame.
// Bag times are the header stamps (at least 1 ns: rosbag refuses time 0).
class BagWriter {
 public:
  BagWriter(const std::string& path, const Topics& topics,
            const std::string& camera_frame = "camera_rgb_optical_frame");
  ~BagWriter();  // an unclosed writer removes its temporary
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  void write_rgb(int64_t ts_ns, const cv::Mat& rgb);        // CV_8UC3 RGB order
  void write_depth(int64_t ts_ns, const cv::Mat& depth_m);  // CV_32FC1 metres, NaN = missing
  void write_camera_info(int64_t ts_ns, const gf::Camera& camera);
  void write_pose(int64_t ts_ns, const Eigen::Isometry3d& T_world_camera);
  void write_pose(const io::PoseEntry& T_world_camera);  // a groundtruth.txt line, bit for bit
  void close();
  std::size_t messages() const { return count_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t count_ = 0;
};

}  // namespace gf::ros1
