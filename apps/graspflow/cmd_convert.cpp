// graspflow convert IN OUT: a TUM RGB-D folder into a ROS 1 bag, or a bag into a TUM RGB-D folder.
#include <filesystem>
#include <iostream>
#include <map>

#include "graspflow/cli.hpp"
#include "graspflow/ros/bag.hpp"
#include "graspflow/stages/io/tum_reader.hpp"
#include "graspflow/stages/io/tum_writer.hpp"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct Opts {
  std::string in, out;
  ros1::Topics topics;
  std::string camera_frame = "camera_rgb_optical_frame";
  double depth_scale = 5000;
};

std::string skipped_text(const std::map<std::string, int>& skipped) {
  std::string s;
  for (const auto& [r, n] : skipped) s += (s.empty() ? "" : ", ") + r + " " + std::to_string(n);
  return s.empty() ? "" : " (skipped: " + s + ")";
}

// Colour at its stamp with the CameraInfo, depth at its own, every groundtruth.txt line as /tf: the
// recording as the TUM RGB-D bags hold it. Messages go in stamp order, a pose before an image of the same
// stamp, so a player publishes the transform first.
int tum_to_bag(const Opts& o) {
  const io::TumSequence seq = io::open_tum(o.in);
  for (const auto& is : seq.issues) std::cerr << "warning: convert: " << is.message << "\n";
  ros1::BagWriter bag(o.out, o.topics, o.camera_frame);
  std::map<std::string, int> skipped;
  std::size_t pose = 0, n_rgb = 0, n_depth = 0;
  for (const auto& e : seq.merged()) {
    for (; pose < seq.poses.size() && seq.poses[pose].ts_ns <= e.ts_ns; ++pose)
      bag.write_pose(seq.poses[pose]);
    io::ImageLoad img = e.is_rgb ? io::load_tum_rgb(seq, e.index) : io::load_tum_depth(seq, e.index);
    if (!img.ok()) {
      std::cerr << "warning: convert: " << img.message << " (skipped)\n";
      ++skipped[img.reason];
      continue;
    }
    if (e.is_rgb) {
      bag.write_camera_info(e.ts_ns, seq.camera);
      bag.write_rgb(e.ts_ns, img.mat);
      ++n_rgb;
    } else {
      bag.write_depth(e.ts_ns, img.mat);
      ++n_depth;
    }
  }
  for (; pose < seq.poses.size(); ++pose) bag.write_pose(seq.poses[pose]);
  bag.close();
  std::cerr << "convert: wrote " << o.out << ": " << n_rgb << " colour and " << n_depth << " depth images, "
            << seq.poses.size() << " poses on " << o.topics.tf << skipped_text(skipped) << "\n";
  return kOk;
}

int bag_to_tum(const Opts& o) {
  const ros1::BagReader bag(o.in, o.topics);
  for (const auto& is : bag.issues()) std::cerr << "warning: convert: " << is.message << "\n";
  // The camera of the first usable image fixes camera.json.
  std::optional<gf::Camera> camera;
  for (std::size_t i = 0; i < bag.size() && !camera; ++i)
    if (ros1::ImageMsg m = bag.load(i); m.ok()) camera = m.camera;
  if (!camera) {
    std::cerr << "error: " << o.in << ": no usable image on " << o.topics.rgb << " or " << o.topics.depth
              << "\n";
    return kInvalidInput;
  }
  camera->depth_scale = o.depth_scale;
  io::TumWriter tum(o.out, *camera);
  std::map<std::string, int> skipped;
  std::size_t n_rgb = 0, n_depth = 0, n_pose = 0;
  for (std::size_t i = 0; i < bag.size(); ++i) {
    ros1::ImageMsg m = bag.load(i);
    if (!m.ok()) {
      std::cerr << "warning: convert: " << m.message << " (skipped)\n";
      ++skipped[m.reason];
      continue;
    }
    if (m.is_rgb) {
      tum.write_rgb(m.ts_ns, m.mat);
      ++n_rgb;
      if (m.pose) tum.write_pose(m.ts_ns, *m.pose), ++n_pose;
    } else {
      tum.write_depth(m.ts_ns, m.mat);
      ++n_depth;
    }
  }
  tum.close();
  std::cerr << "convert: wrote " << o.out << ": " << n_rgb << " colour and " << n_depth << " depth images, "
            << n_pose << " poses (at the colour stamps)" << skipped_text(skipped) << "\n";
  return kOk;
}

Registrar reg(
    "convert", "Convert a TUM RGB-D folder into a ROS 1 bag, or a bag into a TUM RGB-D folder",
    [](CLI::App& app) -> Action {
      auto o = std::make_shared<Opts>();
      app.add_option("in", o->in, "A TUM RGB-D folder, or a .bag")->required();
      app.add_option("out", o->out, "A .bag (from a folder), or a folder to create (from a bag)")->required();
      app.add_option("--rgb-topic", o->topics.rgb, "Colour image topic")->capture_default_str();
      app.add_option("--depth-topic", o->topics.depth, "Depth image topic")->capture_default_str();
      app.add_option("--camera-info-topic", o->topics.camera_info, "CameraInfo topic")->capture_default_str();
      app.add_option("--tf-topic", o->topics.tf, "Transforms topic")->capture_default_str();
      app.add_option("--world-frame", o->topics.world_frame, "Parent frame of the camera pose")
          ->capture_default_str();
      app.add_option("--camera-frame", o->camera_frame, "frame_id of the images written to a bag")
          ->capture_default_str();
      app.add_option("--depth-scale", o->depth_scale,
                     "Depth PNG units per metre when writing a TUM folder (TUM: 5000)")
          ->check(CLI::Range(1.0, 100000.0))
          ->capture_default_str();
      app.footer(
          "A bag holds the images (rgb8, 32FC1 metres: the depth values the TUM folder gives, "
          "bit for bit), a CameraInfo with each colour image, and every groundtruth.txt pose on "
          "/tf (world -> camera frame). camera.json's depth_scale and T_body_camera are not "
          "carried.\nExamples:\n"
          "  graspflow convert out/rec out/rec.bag\n"
          "  graspflow convert rgbd_dataset_freiburg1_xyz.bag out/fr1_xyz --world-frame /world");
      return [o]() -> int {
        std::error_code ec;
        const bool in_bag = fs::path(o->in).extension() == ".bag";
        const bool out_bag = fs::path(o->out).extension() == ".bag";
        if (!in_bag && out_bag && fs::is_directory(o->in, ec)) return tum_to_bag(*o);
        if (in_bag && !out_bag) return bag_to_tum(*o);
        std::cerr << "error: convert takes a TUM folder and a .bag to write, or a .bag and a "
                     "folder to write (got "
                  << o->in << " -> " << o->out << ")\n";
        return kUsage;
      };
    });

}  // namespace
}  // namespace gf::cli
