// BagReader, BagWriter and TfTree (see graspflow/ros/bag.hpp).
#include "graspflow/ros/bag.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "convert.hpp"
#include "graspflow/stages/io/tum_writer.hpp"

namespace gf::ros1 {

std::string strip_slash(const std::string& frame) {
  return !frame.empty() && frame[0] == '/' ? frame.substr(1) : frame;
}

// --- TfTree ---------------------------------------------------------------------------------------------

void TfTree::add(const std::string& parent, const std::string& child, const io::PoseEntry& T,
                 bool is_static) {
  Edge& e = edges_[strip_slash(child)];
  e.parent = strip_slash(parent);
  if (is_static) {
    e.is_static = true;
    e.samples = {T};
    return;
  }
  if (e.is_static) return;  // a static edge stays static
  if (e.samples.empty() || e.samples.back().ts_ns < T.ts_ns) {
    e.samples.push_back(T);
  } else {
    auto it = std::lower_bound(e.samples.begin(), e.samples.end(), T.ts_ns,
                               [](const io::PoseEntry& p, int64_t t) { return p.ts_ns < t; });
    if (it != e.samples.end() && it->ts_ns == T.ts_ns)
      *it = T;  // a repeated stamp: the later message wins
    else
      e.samples.insert(it, T);
  }
}

std::optional<Eigen::Isometry3d> TfTree::lookup(const std::string& root_in, const std::string& frame_in,
                                                int64_t ts, std::string* why) const {
  const std::string root = strip_slash(root_in);
  std::string f = strip_slash(frame_in);
  std::optional<Eigen::Isometry3d> T;  // T_f_frame, built from the frame upwards
  for (int depth = 0; f != root; ++depth) {
    auto it = edges_.find(f);
    if (it == edges_.end() || depth > 64) {
      if (why)
        *why = "no transform from " + root + " to " + strip_slash(frame_in) + " (" + f + " has no parent)";
      return std::nullopt;
    }
    const Edge& e = it->second;
    std::optional<Eigen::Isometry3d> edge;
    if (e.is_static) {
      edge = Eigen::Isometry3d::Identity();
      edge->linear() = e.samples[0].q.toRotationMatrix();
      edge->translation() = e.samples[0].t;
    } else {
      edge = io::interpolate_pose(e.samples, ts);
    }
    if (!edge) {
      if (why)
        *why = "stamp " + io::format_stamp(ts) + " outside the transforms " + e.parent + " -> " + f + " (" +
               io::format_stamp(e.samples.front().ts_ns) + " to " + io::format_stamp(e.samples.back().ts_ns) +
               ")";
      return std::nullopt;
    }
    T = T ? Eigen::Isometry3d(*edge * *T) : *edge;
    f = e.parent;
  }
  return T ? *T : Eigen::Isometry3d::Identity();
}

std::optional<int64_t> TfTree::chain_latest(const std::string& root_in, const std::string& frame) const {
  const std::string root = strip_slash(root_in);
  std::string f = strip_slash(frame);
  std::optional<int64_t> latest;
  for (int depth = 0; f != root && depth < 64; ++depth) {
    auto it = edges_.find(f);
    if (it == edges_.end()) return std::nullopt;
    if (!it->second.is_static) {
      const int64_t t = it->second.samples.back().ts_ns;
      latest = latest ? std::min(*latest, t) : t;
    }
    f = it->second.parent;
  }
  return latest ? latest : std::optional<int64_t>(INT64_MAX);
}

// --- BagReader ------------------------------------------------------------------------------------------

namespace {

// Why rosbag could not open a file, in words a user can act on. rosbag's own texts ("Error reading from
// file", "Bag unindexed") do not say that the file is cut short or that `rosbag reindex` repairs it.
std::string explain_open_failure(const std::string& path, const std::string& what, bool unindexed) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  std::string head;
  if (std::ifstream f{path, std::ios::binary}) {
    head.resize(13);
    f.read(head.data(), 13);
    head.resize(std::size_t(f.gcount()));
  }
  if (head != "#ROSBAG V2.0\n")
    return path + ": not a ROS 1 bag (no `#ROSBAG V2.0` line at the start; " + std::to_string(size) +
           " bytes)";
  // The file header record names where the index starts: past the end of the file means it was cut.
  std::string first(4096, '\0');
  if (std::ifstream f{path, std::ios::binary}) {
    f.read(first.data(), std::streamsize(first.size()));
    first.resize(std::size_t(f.gcount()));
  }
  uint64_t index_pos = 0;
  if (auto k = first.find("index_pos="); k != std::string::npos && k + 18 <= first.size())
    std::memcpy(&index_pos, first.data() + k + 10, 8);
  if (!unindexed && index_pos > size)
    return path + ": bag is truncated: the file ends at byte " + std::to_string(size) +
           ", its index was written at byte " + std::to_string(index_pos) +
           " (a copy cut short?); `rosbag reindex` can recover the messages before the cut";
  if (unindexed)
    return path + ": bag is unindexed (its recording was not closed, e.g. rosbag record was killed); " +
           "repair a copy with `rosbag reindex` (rosbag: " + what + ")";
  return path + ": bag is truncated or corrupt (" + std::to_string(size) +
         " bytes; its index, written at the end, cannot be read); a cut recording can be repaired with "
         "`rosbag reindex` (rosbag: " +
         what + ")";
}

struct Entry {
  bool is_rgb;
  int64_t ts_ns;
  std::size_t topic_index;  // position among the messages of its topic
  std::size_t msg;          // into Impl::messages (MessageInstance is not assignable, so not sortable)
};

struct Info {
  int64_t ts_ns;
  gf::Camera camera;
};

}  // namespace

struct BagReader::Impl {
  std::string path;
  Topics topics;
  rosbag::Bag bag;
  std::vector<Entry> entries;
  std::vector<rosbag::MessageInstance> messages;
  std::vector<Info> infos;  // sorted by stamp
  std::vector<BagIssue> issues;
  TfTree tf;
  std::vector<io::PoseEntry> poses;  // from the pose topic
  std::string info_problem;          // the last bad CameraInfo, when none was good

  void index();
  void index_images();
  std::optional<Eigen::Isometry3d> pose_at(const std::string& frame, int64_t ts, std::string* why) const;
};

BagReader::BagReader(const std::string& path, const Topics& topics) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->topics = topics;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw BagError(path + ": no such file");
  try {
    impl_->bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagUnindexedException& e) {
    throw BagError(explain_open_failure(path, e.what(), true));
  } catch (const rosbag::BagException& e) {
    throw BagError(explain_open_failure(path, e.what(), false));
  }
  try {
    impl_->index();
  } catch (const rosbag::BagException& e) {
    throw BagError(explain_open_failure(path, e.what(), false));
  }
}

BagReader::~BagReader() = default;

void BagReader::Impl::index() {
  // Small messages first: every CameraInfo, transform and pose of the recording.
  std::vector<std::string> small{topics.camera_info, topics.tf, topics.tf_static};
  if (!topics.pose.empty()) small.push_back(topics.pose);
  rosbag::View view(bag, rosbag::TopicQuery(small));
  std::map<std::string, std::size_t> seen;
  for (const rosbag::MessageInstance& m : view) {
    const std::string& topic = m.getTopic();
    const std::size_t k = seen[topic]++;
    auto bad = [&](const std::string& why) {
      issues.push_back(
          {"unreadable message", path + ": " + topic + " message " + std::to_string(k) + ": " + why});
    };
    try {
      if (topic == topics.camera_info) {
        auto info = m.instantiate<sensor_msgs::CameraInfo>();
        if (!info) {
          bad("is a " + m.getDataType() + ", not a sensor_msgs/CameraInfo");
          continue;
        }
        gf::Camera cam;
        if (auto p = camera_from_info(*info, cam)) {
          info_problem = where(topic, k, to_ns(info->header.stamp)) + ": " + p->detail;
          continue;
        }
        infos.push_back({to_ns(info->header.stamp), cam});
      } else if (topic == topics.tf || topic == topics.tf_static) {
        auto tfm = m.instantiate<tf2_msgs::TFMessage>();
        if (!tfm) {
          bad("is a " + m.getDataType() + ", not a tf2_msgs/TFMessage");
          continue;
        }
        for (const auto& t : tfm->transforms)
          tf.add(t.header.frame_id, t.child_frame_id, pose_entry(to_ns(t.header.stamp), t.transform),
                 topic == topics.tf_static);
      } else if (topic == topics.pose) {
        auto p = m.instantiate<geometry_msgs::PoseStamped>();
        if (!p) {
          bad("is a " + m.getDataType() + ", not a geometry_msgs/PoseStamped");
          continue;
        }
        geometry_msgs::Transform t;
        t.translation.x = p->pose.position.x;
        t.translation.y = p->pose.position.y;
        t.translation.z = p->pose.position.z;
        t.rotation = p->pose.orientation;
        poses.push_back(pose_entry(to_ns(p->header.stamp), t));
      }
    } catch (const ros::Exception& e) {
      bad(std::string("cannot be decoded (") + e.what() + ")");
    }
  }
  std::stable_sort(infos.begin(), infos.end(),
                   [](const Info& a, const Info& b) { return a.ts_ns < b.ts_ns; });
  std::stable_sort(poses.begin(), poses.end(),
                   [](const io::PoseEntry& a, const io::PoseEntry& b) { return a.ts_ns < b.ts_ns; });
  index_images();
}

void BagReader::Impl::index_images() {
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{topics.rgb, topics.depth}));
  std::size_t n_rgb = 0, n_depth = 0;
  std::vector<uint8_t> buf;
  for (const rosbag::MessageInstance& m : view) {
    const bool is_rgb = m.getTopic() == topics.rgb;
    const std::size_t k = is_rgb ? n_rgb++ : n_depth++;
    const std::string& topic = m.getTopic();
    if (m.getDataType() != "sensor_msgs/Image") {
      issues.push_back({"wrong message type", path + ": " + topic + " message " + std::to_string(k) +
                                                  " is a " + m.getDataType() + ", not a sensor_msgs/Image"});
      continue;
    }
    // The header stamp only: seq (u32), stamp (u32 sec, u32 nsec) lead the serialized Image.
    buf.resize(m.size());
    ros::serialization::OStream os(buf.data(), uint32_t(buf.size()));
    m.write(os);
    if (buf.size() < 12) {
      issues.push_back({"unreadable message", path + ": " + topic + " message " + std::to_string(k) + ": " +
                                                  std::to_string(buf.size()) + " bytes, no header"});
      continue;
    }
    uint32_t sec, nsec;
    std::memcpy(&sec, buf.data() + 4, 4);
    std::memcpy(&nsec, buf.data() + 8, 4);
    entries.push_back({is_rgb, int64_t(sec) * 1'000'000'000 + int64_t(nsec), k, messages.size()});
    messages.push_back(m);
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.ts_ns != b.ts_ns ? a.ts_ns < b.ts_ns : (a.is_rgb && !b.is_rgb);
  });
  auto list_topics = [&] {
    std::string s;
    rosbag::View all(bag);
    std::map<std::string, std::string> t;
    for (const auto* c : all.getConnections()) t[c->topic] = c->datatype;
    for (const auto& [name, type] : t) s += (s.empty() ? "" : ", ") + name + " (" + type + ")";
    return s.empty() ? std::string("none") : s;
  };
  if (n_rgb == 0 || n_depth == 0)
    issues.push_back({"", path + ": no message on " + (n_rgb == 0 ? topics.rgb : topics.depth) +
                              "; topics in the bag: " + list_topics()});
  if (infos.empty() && !entries.empty())
    issues.push_back(
        {"", path + ": no usable CameraInfo on " + topics.camera_info +
                 (info_problem.empty() ? "" : " (" + info_problem + ")") +
                 ": every image is skipped as `missing camera_info`; topics in the bag: " + list_topics()});
}

std::optional<Eigen::Isometry3d> BagReader::Impl::pose_at(const std::string& frame, int64_t ts,
                                                          std::string* why) const {
  if (!topics.pose.empty()) {
    auto T = io::interpolate_pose(poses, ts);
    if (!T && why)
      *why = poses.empty() ? "no message on " + topics.pose
                           : "stamp " + io::format_stamp(ts) + " outside the poses on " + topics.pose;
    return T;
  }
  if (tf.empty()) {
    if (why) *why = "no transform on " + topics.tf + " or " + topics.tf_static;
    return std::nullopt;
  }
  return tf.lookup(topics.world_frame, frame, ts, why);
}

std::size_t BagReader::size() const {
  return impl_->entries.size();
}
bool BagReader::is_rgb(std::size_t i) const {
  return impl_->entries.at(i).is_rgb;
}
int64_t BagReader::stamp_ns(std::size_t i) const {
  return impl_->entries.at(i).ts_ns;
}
const std::vector<BagIssue>& BagReader::issues() const {
  return impl_->issues;
}
const std::string& BagReader::path() const {
  return impl_->path;
}
bool BagReader::has_poses() const {
  return impl_->topics.pose.empty() ? !impl_->tf.empty() : !impl_->poses.empty();
}

ImageMsg BagReader::load(std::size_t i) const {
  const Entry& e = impl_->entries.at(i);
  const std::string& topic = e.is_rgb ? impl_->topics.rgb : impl_->topics.depth;
  ImageMsg out;
  out.is_rgb = e.is_rgb;
  out.ts_ns = e.ts_ns;
  auto fail = [&](const std::string& reason, const std::string& detail) {
    out.reason = reason;
    out.message = impl_->path + ": " + where(topic, e.topic_index, e.ts_ns) + ": " + detail;
    out.mat = cv::Mat();
    return out;
  };
  sensor_msgs::Image::ConstPtr msg;
  try {
    msg = impl_->messages[e.msg].instantiate<sensor_msgs::Image>();
  } catch (const std::exception& ex) {
    return fail("unreadable message", std::string("cannot be decoded (") + ex.what() + ")");
  }
  if (!msg) return fail("unreadable message", "cannot be decoded");
  out.frame_id = msg->header.frame_id;
  if (auto p = decode_image(*msg, e.is_rgb, out.mat)) return fail(p->reason, p->detail);
  const auto& infos = impl_->infos;
  if (infos.empty()) return fail("missing camera_info", "no CameraInfo on " + impl_->topics.camera_info);
  auto it = std::upper_bound(infos.begin(), infos.end(), e.ts_ns,
                             [](int64_t t, const Info& inf) { return t < inf.ts_ns; });
  out.camera = it == infos.begin() ? infos.front().camera : std::prev(it)->camera;
  if (auto p = check_size(out.mat, out.camera)) return fail(p->reason, p->detail);
  if (e.is_rgb) out.pose = impl_->pose_at(out.frame_id, e.ts_ns, &out.pose_why);
  return out;
}

// --- BagWriter ------------------------------------------------------------------------------------------

struct BagWriter::Impl {
  std::string path, tmp;
  Topics topics;
  std::string frame;
  rosbag::Bag bag;
  bool open = false;
};

BagWriter::BagWriter(const std::string& path, const Topics& topics, const std::string& camera_frame)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->tmp = path + ".tmp";
  impl_->topics = topics;
  impl_->frame = camera_frame;
  try {
    impl_->bag.open(impl_->tmp, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw BagError("cannot write " + path + ": " + e.what());
  }
  impl_->open = true;
}

BagWriter::~BagWriter() {
  if (impl_->open) {
    try {
      impl_->bag.close();
    } catch (...) {
    }
    std::remove(impl_->tmp.c_str());
  }
}

void BagWriter::write_rgb(int64_t ts, const cv::Mat& rgb) {
  impl_->bag.write(impl_->topics.rgb, to_bag_time(ts), rgb_msg(ts, impl_->frame, rgb));
  ++count_;
}
void BagWriter::write_depth(int64_t ts, const cv::Mat& depth_m) {
  impl_->bag.write(impl_->topics.depth, to_bag_time(ts), depth_msg(ts, impl_->frame, depth_m));
  ++count_;
}
void BagWriter::write_camera_info(int64_t ts, const gf::Camera& camera) {
  impl_->bag.write(impl_->topics.camera_info, to_bag_time(ts), info_msg(ts, impl_->frame, camera));
  ++count_;
}
void BagWriter::write_pose(int64_t ts, const Eigen::Isometry3d& T) {
  io::PoseEntry p;
  p.ts_ns = ts;
  p.t = T.translation();
  p.q = Eigen::Quaterniond(T.rotation());
  write_pose(p);
}
void BagWriter::write_pose(const io::PoseEntry& p) {
  tf2_msgs::TFMessage m;
  geometry_msgs::TransformStamped t;
  t.header.stamp = to_time(p.ts_ns);
  t.header.frame_id = strip_slash(impl_->topics.world_frame);
  t.child_frame_id = impl_->frame;
  t.transform.translation.x = p.t.x();
  t.transform.translation.y = p.t.y();
  t.transform.translation.z = p.t.z();
  t.transform.rotation.x = p.q.x();
  t.transform.rotation.y = p.q.y();
  t.transform.rotation.z = p.q.z();
  t.transform.rotation.w = p.q.w();
  m.transforms.push_back(t);
  impl_->bag.write(impl_->topics.tf, to_bag_time(p.ts_ns), m);
  ++count_;
}

void BagWriter::close() {
  if (!impl_->open) return;
  try {
    impl_->bag.close();
  } catch (const rosbag::BagException& e) {
    throw BagError("cannot write " + impl_->path + ": " + e.what());
  }
  impl_->open = false;
  std::error_code ec;
  std::filesystem::rename(impl_->tmp, impl_->path, ec);
  if (ec) {
    std::remove(impl_->tmp.c_str());
    throw BagError("cannot write " + impl_->path + ": " + ec.message());
  }
}

}  // namespace gf::ros1
