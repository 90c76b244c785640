// The mission's occupancy map: an OctoMap (Hornung et al., "OctoMap: an efficient probabilistic 3D mapping
// framework based on octrees", Autonomous Robots 2013) built from the depth images the drone receives at
// every perception step, with the pose the pipeline sees (the odometry estimate, never the truth).
//
// Insertion: every `pixel_step`-th pixel of every `pixel_step`-th row is back-projected (pinhole, depth in
// metres along the optical axis, NaN = missing: skipped) and inserted as a ray from the camera centre:
// OctoMap clears the voxels the ray crosses and marks its end voxel occupied (log-odds, clamped). Depth
// beyond `max_range_m` clears the ray up to that range and marks nothing.
//
// Classification of a voxel for planning (blocked or not), cached in a dense grid over `bounds` that is
// updated with every voxel an insertion touches, so that a body check is array look-ups:
//   - occupied in the octree: blocked, except below `floor_z_m` (the floor, which the drone lands on);
//   - free in the octree: not blocked;
//   - unknown, at or above `unknown_below_z_m` (the scan layer): not blocked;
//   - unknown, below it: blocked, unless its column (x, y) was seen lower down (a ray crossed or ended in
//     a voxel of the column below it; the end points of every `column_step`-th pixel count too, and
//     those above the floor count as occupied for the rule) and nothing occupied was seen above it in
//     the column. This is the
//     one assumption about rooms: obstacles stand on the floor (boxes, shelves, tables seen from above), so
//     a ray that crossed a column low down proves the column open above; what lies under a surface (a
//     shelf's inside, the shadow under a top) and every column never seen stays blocked.
//   - outside `bounds`: blocked below `unknown_below_z_m`, free above.
// Where a blocked voxel lies: each column (x, y) keeps the horizontal extent of the surface points that
// ended in it above the floor (every `column_step`-th pixel and every ray), along x, y and the two
// diagonals. A blocked voxel of a column with such points, seen occupied or unknown under them, occupies
// only that octagon (the x-y rectangle with its corners cut by the diagonal extents), and the column's top
// voxel only up to the highest of them; any other blocked voxel occupies its whole cube. Each extent
// leaves out the outer `tail_share` of the column's points on each side (in 1 cm bins, never beyond the
// extreme points): the hits of the few frames whose pose estimate was off the most do not move a surface
// that the other frames agree on; the clearance covers the pose error at the body. Without this a
// surface would count up to a voxel (5 cm) nearer the body than it is, on top of the clearance (beside a
// shelf, and above a table top or a can standing on the floor); without the diagonals, a face at 45 deg
// to the grid up to 3.5 cm nearer (the rectangle's corner beyond the face).
// A down-looking camera never sees the space beside itself (its view cone is narrower than the body near
// the camera); the column rule is what lets the drone descend into space it has seen from above.
//
//   OccupancyMap map({.resolution_m = 0.05, .bounds_min = {-3, -3, -0.2}, .bounds_max = {3, 3, 2.5}});
//   map.insert_depth(depth, intrinsics, T_world_camera_estimate);
//   bool hit = map.box_blocked({centre, R, half_extents}, 0.10);  // nearer than 0.10 m to anything?
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace gf::mission {

struct OccupancyMapConfig {
  double resolution_m = 0.05;      // voxel edge
  double max_range_m = 3.5;        // depth beyond this clears the ray up to here, no hit
  int pixel_step = 16;             // downsampling of the depth image (each axis) for the octree's rays
  int column_step = 2;             // downsampling for the column rule's end points (cheap: no ray cast)
  double floor_z_m = 0.05;         // occupied voxels centred below this are the floor, not obstacles
  double unknown_below_z_m = 1.0;  // unknown space below this counts as blocked (see the column rule)
  double tail_share = 0.02;        // a column's extent leaves out this share of its points on each side
  bool diagonal_extents = true;    // cut a column's x-y extent by its extents along the diagonals
  Eigen::Vector3d bounds_min{-4, -4, -0.2};  // the dense classification grid (world frame)
  Eigen::Vector3d bounds_max{4, 4, 2.5};
};

// An oriented box in the world frame: centre, rotation (columns: the box axes), half extents.
struct OrientedBox {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& p) const {
    return ((R.transpose() * (p - c)).cwiseAbs() - h).maxCoeff() <= 0;
  }
};

// What a flight may start among: the blocked voxels whose centre lies inside `zone` (the body where the
// flight begins, grown by the clearance and a voxel: it is there, its box may graze a voxel seen since),
// each only while the body comes no nearer to it than `start` (that body, not grown) is. The drone may
// leave a tight pose; it may not move further into what it grazes. (Excusing the zone whatever the
// distance let a top grasp's step of 0.18 m take the body into a shelf's corner within the 8 cm of the
// start that the zone reaches: seed 21101, world 113.)
struct Excuse {
  OrientedBox zone, start;
};

struct PinholeIntrinsics {
  double fx = 525, fy = 525, cx = 319.5, cy = 239.5;
};

class OccupancyMap {
 public:
  enum class Cell : uint8_t { Unknown = 0, Free = 1, Occupied = 2 };

  // Throws std::invalid_argument for a resolution <= 0, a pixel_step < 1 or empty bounds.
  explicit OccupancyMap(const OccupancyMapConfig& cfg);
  ~OccupancyMap();
  OccupancyMap(const OccupancyMap&) = delete;
  OccupancyMap& operator=(const OccupancyMap&) = delete;

  const OccupancyMapConfig& config() const { return cfg_; }
  double resolution() const { return cfg_.resolution_m; }
  // Unknown space below this height counts as blocked (the mission sets the bottom of its scan layer).
  void set_unknown_below_z(double z);

  // One depth frame (CV_32FC1 metres, NaN or <= 0 = missing) seen from T_world_camera (optical frame: z
  // forward, x right, y down). Throws std::invalid_argument naming the frame size/type when it is not one.
  // Returns the number of rays inserted.
  int insert_depth(const cv::Mat& depth, const PinholeIntrinsics& k, const Eigen::Isometry3d& T_world_camera);
  // Declare a box free (the drone's launch spot and the column above it, which the operator cleared).
  void assume_free(const Eigen::Vector3d& min, const Eigen::Vector3d& max);

  // The octree's state of the voxel containing p.
  Cell cell(const Eigen::Vector3d& p) const;
  // The planning classification (see the header comment).
  bool blocked(const Eigen::Vector3d& p) const;
  // Why the voxel containing p is blocked, in words ("seen occupied", "unknown, its column never seen",
  // "unknown, under something seen at z 0.62"); for refusal reasons.
  std::string why_blocked(const Eigen::Vector3d& p) const;
  // Does any blocked voxel overlap the box, or come nearer to it than `clearance` (Euclidean: the box
  // grown by a ball, so its corners are rounded, as an error of the body's position is)? The voxels that
  // `excuse` holds are ignored while the box is no nearer to them than its start. On a hit, `where`
  // receives the centre of the first blocked voxel found.
  bool box_blocked(const OrientedBox& box, double clearance = 0, Eigen::Vector3d* where = nullptr,
                   const Excuse* excuse = nullptr) const;
  // Distance from the box to the nearest blocked voxel, searched up to `search_m` beyond the box
  // (returns search_m when none is nearer; 0 when one overlaps).
  double box_clearance(const OrientedBox& box, double search_m) const;

  std::size_t occupied_voxels() const;  // leaves of the octree classified occupied
  std::size_t rays_inserted() const { return rays_; }
  std::size_t frames_inserted() const { return frames_; }
  // Write the octree (OctoMap's .bt, for octovis), through a temporary file.
  void write_bt(const std::string& path) const;

 private:
  struct Impl;
  int64_t index(int ix, int iy, int iz) const { return (int64_t(iz) * ny_ + iy) * nx_ + ix; }
  bool grid_key(const Eigen::Vector3d& p, int& ix, int& iy, int& iz) const;
  bool blocked_idx(int ix, int iy, int iz) const;
  void set_cell(const Eigen::Vector3d& p, Cell c);

  OccupancyMapConfig cfg_;
  std::unique_ptr<Impl> impl_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<uint8_t> grid_;        // Cell per voxel of the bounds
  std::vector<int16_t> column_top_;  // per (ix, iy): highest occupied iz; -1 = none
  std::vector<int16_t> column_low_;  // per (ix, iy): lowest iz seen (free or occupied); nz_ = none
  // The directions a column's extent is kept along: x, y, (x + y) / sqrt 2, (x - y) / sqrt 2.
  static constexpr int kDirs = 4;
  // per (ix, iy): min and max of the surface points above the floor along each direction (min > max:
  // none)
  std::vector<float> column_ext_;
  std::vector<float> column_zmax_;  // per (ix, iy): highest z of those points (-inf: none)
  // per (ix, iy): counts of those points in bins of about 1 cm across the column, per direction (sub_
  // bins along x and y, dsub_ along the diagonals)
  std::vector<uint32_t> column_hist_;
  int sub_ = 5, dsub_ = 8;
  int bins(int dir) const;
  int hist_offset(int dir) const;
  std::size_t hist_stride() const;
  // Column col's least coordinate along direction dir, and its width there.
  void column_span(std::size_t col, int dir, double& lo, double& width) const;
  void note_hit(std::size_t col, const Eigen::Vector3d& p);
  // The part of voxel (ix, iy, iz) that is blocked: a box (world axes), cut along the diagonals.
  struct Part;
  void blocked_part(int ix, int iy, int iz, Part& part) const;
  // Distance from the box to the part, never more than it is: for a box with a vertical axis, the
  // greater of the distance to the part's box and the footprints' gap along the edge normals (exact
  // unless the nearest points are corners of both); the box-to-box distance alone when that is at least
  // `enough` (the caller needs no more) or the box is not upright.
  static double part_distance(const OrientedBox& box, const Part& part, double enough);
  int floor_iz_ = 0, unknown_iz_ = 0;
  std::size_t rays_ = 0, frames_ = 0;
};

}  // namespace gf::mission
