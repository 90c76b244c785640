// A TUM RGB-D sequence folder: rgb.txt, depth.txt, optional groundtruth.txt, optional camera.json.
//
// Real TUM sequences and graspflow's own recordings (TumWriter, `graspflow sim --out`) read the same way.
// Without camera.json the camera is TUM's generic one: 525/525/319.5/239.5, 640x480, 5000 units per metre.
// Without groundtruth.txt there is no pose. A missing rgb.txt or depth.txt is an empty stream for that
// camera (the other one may still be read). Bad index lines are skipped and listed in `issues`.
//
//   gf::io::TumSequence seq = gf::io::open_tum("rec/");
//   for (const auto& e : seq.merged()) { ... e.rgb ? load_rgb_png(seq.file(e)) : load_depth_png(...) }
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspflow/stages/io/image_io.hpp"
#include "graspflow/stages/io/tum_index.hpp"
#include "graspflow/stages/types.hpp"

namespace gf::io {

struct TumSequence {
  std::string dir;
  gf::Camera camera;
  bool camera_from_file = false;  // false: TUM generic intrinsics
  std::vector<IndexEntry> rgb, depth;
  std::vector<PoseEntry> poses;  // empty without groundtruth.txt
  bool has_groundtruth = false;
  std::vector<IndexIssue> issues;  // bad lines of every index file, in file order

  // One stream event: an rgb or a depth entry, in time order (rgb first on equal stamps).
  struct Event {
    bool is_rgb = true;
    std::size_t index = 0;  // into rgb or depth
    int64_t ts_ns = 0;
  };
  std::vector<Event> merged() const;
  std::string file(const IndexEntry& e) const;  // absolute path of an entry's image
  std::optional<Eigen::Isometry3d> pose_at(int64_t ts_ns) const { return interpolate_pose(poses, ts_ns); }
};

// Throws std::runtime_error naming the folder when it is not a folder, holds neither rgb.txt nor depth.txt,
// an index file cannot be read, or camera.json is not valid (with the JSON key at fault).
TumSequence open_tum(const std::string& dir);

// One frame's colour or depth image, checked against the camera: a size different from the camera's (which,
// without camera.json, is taken from the first colour image) is "size mismatch".
ImageLoad load_tum_rgb(const TumSequence& seq, std::size_t index);
ImageLoad load_tum_depth(const TumSequence& seq, std::size_t index);

}  // namespace gf::io
