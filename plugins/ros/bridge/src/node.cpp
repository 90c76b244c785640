// The ROS node's connection, live input and publishers (see graspflow/ros/node.hpp).
#include "graspflow/ros/node.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "convert.hpp"

namespace gf::ros1 {

// --- the node -------------------------------------------------------------------------------------------

namespace {
std::unique_ptr<ros::NodeHandle> g_nh;
std::unique_ptr<ros::AsyncSpinner> g_spinner;
std::atomic<bool> g_stop{false};
std::atomic<uint64_t> g_received{0}, g_waiting{0};  // see image_counts()
std::mutex g_frame_mu;
std::string g_image_frame;  // frame_id of the latest colour image, for the overlay's header
}  // namespace

void node_init(const std::string& name, std::vector<std::string>& args, double master_wait_s) {
  ros::M_string remaps;
  std::vector<std::string> rest;
  for (const auto& a : args) {
    const auto k = a.find(":=");
    if (k == std::string::npos || k == 0)
      rest.push_back(a);
    else
      remaps[a.substr(0, k)] = a.substr(k + 2);
  }
  args = rest;
  ros::init(remaps, name, ros::init_options::NoSigintHandler | ros::init_options::NoRosout);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(master_wait_s);
  while (!ros::master::check()) {
    if (std::chrono::steady_clock::now() >= until)
      throw std::runtime_error("cannot reach the ROS master at " + ros::master::getURI() + " (waited " +
                               std::to_string(int(master_wait_s)) +
                               " s; start `roscore` or set ROS_MASTER_URI)");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  g_nh = std::make_unique<ros::NodeHandle>();
  g_spinner = std::make_unique<ros::AsyncSpinner>(2);
  g_spinner->start();
}

bool node_running() {
  return g_nh && ros::ok();
}

void node_shutdown() {
  if (g_spinner) g_spinner->stop();
  g_spinner.reset();
  g_nh.reset();
  if (ros::isInitialized() && !ros::isShuttingDown()) ros::shutdown();
}

std::string node_name() {
  return ros::this_node::getName();
}

void request_stop() {
  g_stop = true;
}
bool stop_requested() {
  return g_stop;
}
ImageCounts image_counts() {
  return {g_received.load(), g_waiting.load()};
}

namespace {
nlohmann::json to_json(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return bool(v);
    case XmlRpc::XmlRpcValue::TypeInt:
      return int(v);
    case XmlRpc::XmlRpcValue::TypeDouble:
      return double(v);
    case XmlRpc::XmlRpcValue::TypeString:
      return std::string(v);
    case XmlRpc::XmlRpcValue::TypeArray: {
      nlohmann::json a = nlohmann::json::array();
      for (int i = 0; i < v.size(); ++i) a.push_back(to_json(v[i]));
      return a;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      nlohmann::json o = nlohmann::json::object();
      for (auto& [k, x] : v) o[k] = to_json(x);
      return o;
    }
    default:
      return nullptr;
  }
}
}  // namespace

std::vector<std::string> private_param_overrides() {
  std::vector<std::string> out, names;
  if (!ros::param::getParamNames(names)) return out;
  const std::string prefix = ros::this_node::getName() + "/";
  for (const auto& full : names) {
    if (full.rfind(prefix, 0) != 0) continue;
    const std::string key = full.substr(prefix.size());  // "red/hue", "outer/inner/param"
    const auto k = key.rfind('/');
    if (k == std::string::npos || k == 0) continue;
    XmlRpc::XmlRpcValue v;
    if (!ros::param::get(full, v)) continue;
    out.push_back(key.substr(0, k) + "." + key.substr(k + 1) + "=" + to_json(v).dump());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// --- LiveInput ------------------------------------------------------------------------------------------

struct LiveInput::Impl {
  using Clock = std::chrono::steady_clock;
  struct Pending {
    ImageMsg m;
    std::string topic;
    std::size_t index;
    Clock::time_point deadline;
  };
  struct Info {
    int64_t ts_ns;
    gf::Camera camera;
  };
  Topics topics;
  std::size_t capacity;
  std::chrono::duration<double> wait;
  std::mutex mu;  // guards everything below
  std::condition_variable cv;
  std::deque<Pending> rgb_wait, depth_wait;  // each in arrival order
  std::deque<ImageMsg> ready;
  std::vector<Info> infos;  // sorted by stamp, the last 64
  TfTree tf;
  std::vector<io::PoseEntry> poses;  // pose topic
  std::size_t n_rgb = 0, n_depth = 0;
  uint64_t overflow = 0;
  std::vector<ros::Subscriber> subs;

  void on_image(const sensor_msgs::Image::ConstPtr& msg, bool is_rgb) {
    Pending p;
    p.m.is_rgb = is_rgb;
    p.m.ts_ns = to_ns(msg->header.stamp);
    p.m.frame_id = msg->header.frame_id;
    p.topic = is_rgb ? topics.rgb : topics.depth;
    p.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(wait);
    if (auto prob = decode_image(*msg, is_rgb, p.m.mat)) {
      p.m.reason = prob->reason;
      p.m.message = prob->detail;
      p.m.mat = cv::Mat();
    }
    if (is_rgb) {
      std::lock_guard<std::mutex> lock(g_frame_mu);
      g_image_frame = msg->header.frame_id;
    }
    std::lock_guard<std::mutex> lock(mu);
    p.index = is_rgb ? n_rgb++ : n_depth++;
    (is_rgb ? rgb_wait : depth_wait).push_back(std::move(p));
    ++g_received;
    ++g_waiting;
    release();
  }
  void on_info(const sensor_msgs::CameraInfo::ConstPtr& msg) {
    gf::Camera cam;
    if (camera_from_info(*msg, cam)) return;
    std::lock_guard<std::mutex> lock(mu);
    const int64_t ts = to_ns(msg->header.stamp);
    auto it = std::upper_bound(infos.begin(), infos.end(), ts,
                               [](int64_t t, const Info& i) { return t < i.ts_ns; });
    infos.insert(it, {ts, cam});
    if (infos.size() > 64) infos.erase(infos.begin());
    release();
  }
  void on_tf(const tf2_msgs::TFMessage::ConstPtr& msg, bool is_static) {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& t : msg->transforms)
      tf.add(t.header.frame_id, t.child_frame_id, pose_entry(to_ns(t.header.stamp), t.transform), is_static);
    release();
  }
  void on_pose(const geometry_msgs::PoseStamped::ConstPtr& msg) {
    geometry_msgs::Transform t;
    t.translation.x = msg->pose.position.x;
    t.translation.y = msg->pose.position.y;
    t.translation.z = msg->pose.position.z;
    t.rotation = msg->pose.orientation;
    std::lock_guard<std::mutex> lock(mu);
    io::PoseEntry p = pose_entry(to_ns(msg->header.stamp), t);
    if (poses.empty() || poses.back().ts_ns < p.ts_ns) poses.push_back(p);
    release();
  }

  // assumes mu is locked
  bool is_ready(const Pending& p, Clock::time_point now) const {
    if (!p.m.ok() || now >= p.deadline || g_stop) return true;
    if (infos.empty() || infos.back().ts_ns < p.m.ts_ns) return false;
    if (!p.m.is_rgb) return true;
    if (!topics.pose.empty()) return !poses.empty() && poses.back().ts_ns >= p.m.ts_ns;
    const auto latest = tf.chain_latest(topics.world_frame, p.m.frame_id);
    return latest && *latest >= p.m.ts_ns;
  }
  // assumes mu is locked: camera, size check and pose, as BagReader::load decides them
  void finalize(Pending& p) {
    ImageMsg& m = p.m;
    auto fail = [&](const std::string& reason, const std::string& detail) {
      m.reason = reason;
      m.message = where(p.topic, p.index, m.ts_ns) + ": " + detail;
      m.mat = cv::Mat();
    };
    if (!m.ok()) return fail(m.reason, m.message);
    if (infos.empty()) return fail("missing camera_info", "no CameraInfo on " + topics.camera_info);
    auto it = std::upper_bound(infos.begin(), infos.end(), m.ts_ns,
                               [](int64_t t, const Info& inf) { return t < inf.ts_ns; });
    m.camera = it == infos.begin() ? infos.front().camera : std::prev(it)->camera;
    if (auto prob = check_size(m.mat, m.camera)) return fail(prob->reason, prob->detail);
    if (!m.is_rgb) return;
    if (!topics.pose.empty()) {
      m.pose = io::interpolate_pose(poses, m.ts_ns);
      if (!m.pose) m.pose_why = "no pose on " + topics.pose + " at the stamp";
    } else {
      m.pose = tf.lookup(topics.world_frame, m.frame_id, m.ts_ns, &m.pose_why);
    }
  }
  // assumes mu is locked
  void release() {
    const auto now = Clock::now();
    bool any = false;
    for (auto* q : {&rgb_wait, &depth_wait})
      while (!q->empty() && is_ready(q->front(), now)) {
        finalize(q->front());
        if (ready.size() >= capacity) {
          ready.pop_front();  // the oldest goes: a live node keeps up with the newest frames
          ++overflow;
        }
        ready.push_back(std::move(q->front().m));
        q->pop_front();
        --g_waiting;
        any = true;
      }
    if (any) cv.notify_all();
  }
};

LiveInput::LiveInput(const Topics& topics, std::size_t queue_size, double pose_wait_s)
    : impl_(std::make_unique<Impl>()) {
  if (!node_running())
    throw std::runtime_error("ros_source needs a running ROS node: run the graph with `graspflow ros GRAPH`");
  Impl& I = *impl_;
  I.topics = topics;
  I.capacity = std::max<std::size_t>(queue_size, 1);
  I.wait = std::chrono::duration<double>(pose_wait_s);
  ros::NodeHandle nh;
  // Subscriber queues are deep enough that ROS itself never drops here: dropping is LiveInput's, counted.
  I.subs.push_back(nh.subscribe<sensor_msgs::Image>(
      topics.rgb, 100, [&I](const sensor_msgs::Image::ConstPtr& m) { I.on_image(m, true); }));
  I.subs.push_back(nh.subscribe<sensor_msgs::Image>(
      topics.depth, 100, [&I](const sensor_msgs::Image::ConstPtr& m) { I.on_image(m, false); }));
  I.subs.push_back(nh.subscribe<sensor_msgs::CameraInfo>(
      topics.camera_info, 100, [&I](const sensor_msgs::CameraInfo::ConstPtr& m) { I.on_info(m); }));
  if (topics.pose.empty()) {
    I.subs.push_back(nh.subscribe<tf2_msgs::TFMessage>(
        topics.tf, 1000, [&I](const tf2_msgs::TFMessage::ConstPtr& m) { I.on_tf(m, false); }));
    I.subs.push_back(nh.subscribe<tf2_msgs::TFMessage>(
        topics.tf_static, 100, [&I](const tf2_msgs::TFMessage::ConstPtr& m) { I.on_tf(m, true); }));
  } else {
    I.subs.push_back(nh.subscribe<geometry_msgs::PoseStamped>(
        topics.pose, 1000, [&I](const geometry_msgs::PoseStamped::ConstPtr& m) { I.on_pose(m); }));
  }
}

LiveInput::~LiveInput() {
  for (auto& s : impl_->subs) s.shutdown();
}

std::optional<ImageMsg> LiveInput::next() {
  std::unique_lock<std::mutex> lock(impl_->mu);
  for (;;) {
    impl_->release();
    if (!impl_->ready.empty()) {
      ImageMsg m = std::move(impl_->ready.front());
      impl_->ready.pop_front();
      return m;
    }
    if ((g_stop || !ros::ok()) && impl_->rgb_wait.empty() && impl_->depth_wait.empty()) return std::nullopt;
    impl_->cv.wait_for(lock, std::chrono::milliseconds(10));
  }
}

uint64_t LiveInput::take_overflow() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return std::exchange(impl_->overflow, 0);
}

// --- Publishers -----------------------------------------------------------------------------------------

struct Publishers::Impl {
  std::string world;
  ros::Publisher grasp, markers, overlay, diag;
  std::atomic<uint64_t> grasps{0};
};

Publishers::Publishers(const std::string& world_frame) : impl_(std::make_unique<Impl>()) {
  impl_->world = strip_slash(world_frame);
  ros::NodeHandle pnh("~"), nh;
  impl_->grasp = pnh.advertise<geometry_msgs::PoseStamped>("grasp", 100);
  impl_->markers = pnh.advertise<visualization_msgs::MarkerArray>("markers", 10);
  impl_->overlay = pnh.advertise<sensor_msgs::Image>("overlay", 2);
  impl_->diag = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
}

Publishers::~Publishers() = default;

bool Publishers::wants_overlay() const {
  return impl_->overlay.getNumSubscribers() > 0;
}
uint64_t Publishers::grasps_published() const {
  return impl_->grasps;
}

namespace {
geometry_msgs::Pose pose_msg(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  geometry_msgs::Pose m;
  m.position.x = p.x();
  m.position.y = p.y();
  m.position.z = p.z();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}
visualization_msgs::Marker marker(const std::string& world, const ros::Time& t, const char* ns, int id,
                                  int type, float r, float g, float b) {
  visualization_msgs::Marker m;
  m.header.stamp = t;
  m.header.frame_id = world;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.color.r = r;
  m.color.g = g;
  m.color.b = b;
  m.color.a = 0.8f;
  m.pose.orientation.w = 1;
  return m;
}
}  // namespace

void Publishers::publish(const FrameResults& r) {
  const ros::Time t = to_time(r.ts_ns);
  for (const gf::Grasp* g : r.grasps) {
    if (g->mode == gf::Grasp::None) continue;
    geometry_msgs::PoseStamped ps;
    ps.header.stamp = t;
    ps.header.frame_id = impl_->world;
    ps.pose = pose_msg(g->point, Eigen::Quaterniond(g->approach.rotation()));
    impl_->grasp.publish(ps);
    ++impl_->grasps;
  }
  if (impl_->markers.getNumSubscribers() > 0) {
    visualization_msgs::MarkerArray a;
    visualization_msgs::Marker clear;
    clear.header.stamp = t;
    clear.header.frame_id = impl_->world;
    clear.action = 3;  // DELETEALL (not in the Debian header's constants)
    a.markers.push_back(clear);
    int id = 0;
    for (const gf::Cylinder* c : r.cylinders) {
      if (!c->valid) continue;
      auto m =
          marker(impl_->world, t, "cylinders", id++, visualization_msgs::Marker::CYLINDER, 0.9f, 0.1f, 0.1f);
      m.pose = pose_msg(c->center, Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), c->axis));
      m.scale.x = m.scale.y = 2 * c->radius_m;
      m.scale.z = std::max(c->length_m, 0.01);
      a.markers.push_back(m);
    }
    for (const gf::Grasp* g : r.grasps) {
      if (g->mode == gf::Grasp::None) continue;
      auto m = marker(impl_->world, t, "grasps", id++, visualization_msgs::Marker::ARROW, 0.1f, 0.9f, 0.1f);
      m.pose = pose_msg(g->point, Eigen::Quaterniond(g->approach.rotation()));
      m.scale.x = 0.15;
      m.scale.y = m.scale.z = 0.015;
      a.markers.push_back(m);
    }
    // Blob centres back-projected with the depth at the centre pixel.
    if (r.camera && r.depth && r.pose)
      for (const gf::Blobs* bs : r.blobs)
        for (const auto& b : bs->items) {
          const int u = int(std::lround(b.center.x)), v = int(std::lround(b.center.y));
          if (u < 0 || v < 0 || u >= r.depth->mat.cols || v >= r.depth->mat.rows) continue;
          const float d = r.depth->mat.at<float>(v, u);
          if (!std::isfinite(d)) continue;
          const Eigen::Vector3d pc((u - r.camera->cx) / r.camera->fx * d,
                                   (v - r.camera->cy) / r.camera->fy * d, d);
          auto m =
              marker(impl_->world, t, "blobs", id++, visualization_msgs::Marker::SPHERE, 0.2f, 0.4f, 1.0f);
          m.pose = pose_msg(r.pose->T_world_camera * pc, Eigen::Quaterniond::Identity());
          m.scale.x = m.scale.y = m.scale.z = 0.03;
          a.markers.push_back(m);
        }
    impl_->markers.publish(a);
  }
  if (!r.overlay.empty()) {
    std::lock_guard<std::mutex> lock(g_frame_mu);
    impl_->overlay.publish(rgb_msg(r.ts_ns, g_image_frame, r.overlay));
  }
}

void Publishers::diagnostics(const std::vector<StageDiagnostics>& stages,
                             const std::map<std::string, uint64_t>& totals) {
  diagnostic_msgs::DiagnosticArray a;
  a.header.stamp = ros::Time::now();
  auto kv = [](const std::string& k, const std::string& v) {
    diagnostic_msgs::KeyValue x;
    x.key = k;
    x.value = v;
    return x;
  };
  diagnostic_msgs::DiagnosticStatus node;
  node.name = ros::this_node::getName();
  node.hardware_id = "graspflow";
  uint64_t dropped = 0;
  for (const auto& [k, v] : totals) {
    node.values.push_back(kv(k, std::to_string(v)));
    if (k.rfind("dropped", 0) == 0) dropped += v;
  }
  node.level = dropped ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK;
  node.message = dropped ? std::to_string(dropped) + " frames dropped" : "running";
  a.status.push_back(node);
  for (const auto& s : stages) {
    diagnostic_msgs::DiagnosticStatus st;
    st.name = ros::this_node::getName() + "/" + s.node;
    st.hardware_id = "graspflow";
    char buf[128];
    std::snprintf(buf, sizeof buf, "%s: mean %.3f ms, p99 %.3f ms", s.stage.c_str(), s.mean_ms, s.p99_ms);
    st.message = buf;
    st.values.push_back(kv("calls", std::to_string(s.calls)));
    st.values.push_back(kv("mean_ms", std::to_string(s.mean_ms)));
    st.values.push_back(kv("p99_ms", std::to_string(s.p99_ms)));
    uint64_t d = 0;
    for (const auto& [reason, n] : s.dropped) {
      st.values.push_back(kv("dropped " + reason, std::to_string(n)));
      d += n;
    }
    st.level = d ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK;
    a.status.push_back(st);
  }
  impl_->diag.publish(a);
}

}  // namespace gf::ros1
