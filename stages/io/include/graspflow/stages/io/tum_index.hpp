// TUM RGB-D index files: rgb.txt / depth.txt ("timestamp path") and groundtruth.txt
// ("timestamp tx ty tz qx qy qz qw"). Lines starting with '#' and blank lines are skipped.
//
// Parsing never throws on bad content: a bad line (wrong field count, a number that does not parse, a
// timestamp not greater than the previous entry's) is skipped and reported as an IndexIssue naming
// file:line, so a reader can warn, count the line as a skipped frame and go on with the rest.
// Timestamps are decimal seconds ("1341846092.023879"), converted to integer nanoseconds exactly (no
// floating point on the way; digits past the 9th decimal are rounded away).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gf::io {

struct IndexIssue {
  std::string file;
  int line = 0;         // 1-based
  std::string reason;   // short, for drop counters: "bad index line", "non-increasing timestamp"
  std::string message;  // full text: "rgb.txt:7: expected 2 fields (timestamp path), got 3"
};

struct IndexEntry {
  int64_t ts_ns = 0;
  std::string path;  // as written in the file (relative to the sequence folder)
  int line = 0;
};

struct TumIndex {
  std::vector<IndexEntry> entries;  // strictly increasing ts_ns
  std::vector<IndexIssue> issues;
  int comment_lines = 0;
};

struct PoseEntry {
  int64_t ts_ns = 0;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // normalised
  int line = 0;
};

struct TumTrajectory {
  std::vector<PoseEntry> poses;  // strictly increasing ts_ns
  std::vector<IndexIssue> issues;
};

// "1341846092.023879" -> 1341846092023879000. Accepts an optional sign, digits, an optional '.' and
// decimals; nothing else (no exponent, no spaces). nullopt when it does not parse or overflows.
std::optional<int64_t> parse_stamp_ns(std::string_view text);

// rgb.txt / depth.txt. `file` names the file in messages.
TumIndex parse_tum_index(std::string_view text, const std::string& file);
// groundtruth.txt. A quaternion of (near) zero norm is a bad line.
TumTrajectory parse_tum_trajectory(std::string_view text, const std::string& file);

// T_world_camera at `ts_ns`: linear interpolation of the translation and slerp of the rotation between the
// two bracketing poses. nullopt outside [first, last] stamp (no extrapolation) or when there are no poses.
std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<PoseEntry>& poses, int64_t ts_ns);

}  // namespace gf::io
