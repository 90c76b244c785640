#include "graspflow/mission/occupancy_map.hpp"

#include <octomap/octomap.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

namespace gf::mission {

struct OccupancyMap::Impl {
  explicit Impl(double res) : tree(res) {}
  mutable octomap::OcTree tree;
};

OccupancyMap::OccupancyMap(const OccupancyMapConfig& cfg) : cfg_(cfg) {
  if (!(cfg_.resolution_m > 0)) throw std::invalid_argument("occupancy map: resolution_m must be > 0");
  if (cfg_.pixel_step < 1) throw std::invalid_argument("occupancy map: pixel_step must be >= 1");
  if (!(cfg_.max_range_m > 0)) throw std::invalid_argument("occupancy map: max_range_m must be > 0");
  for (int i = 0; i < 3; ++i)
    if (!(cfg_.bounds_max(i) > cfg_.bounds_min(i)))
      throw std::invalid_argument("occupancy map: bounds_max must exceed bounds_min on every axis");
  impl_ = std::make_unique<Impl>(cfg_.resolution_m);
  const double r = cfg_.resolution_m;
  // The grid is aligned with OctoMap's voxels: voxel k spans [k r, (k+1) r).
  Eigen::Vector3d lo = (cfg_.bounds_min / r).array().floor() * r;
  cfg_.bounds_min = lo;
  nx_ = int(std::ceil((cfg_.bounds_max.x() - lo.x()) / r));
  ny_ = int(std::ceil((cfg_.bounds_max.y() - lo.y()) / r));
  nz_ = int(std::ceil((cfg_.bounds_max.z() - lo.z()) / r));
  grid_.assign(std::size_t(nx_) * ny_ * nz_, uint8_t(Cell::Unknown));
  column_top_.assign(std::size_t(nx_) * ny_, int16_t(-1));
  column_low_.assign(std::size_t(nx_) * ny_, int16_t(nz_));
  column_ext_.resize(std::size_t(nx_) * ny_ * 4);
  column_zmax_.assign(std::size_t(nx_) * ny_, -std::numeric_limits<float>::infinity());
  sub_ = std::max(1, int(std::lround(r / 0.01)));
  column_hist_.assign(std::size_t(nx_) * ny_ * 2 * std::size_t(sub_), 0);
  for (std::size_t i = 0; i < column_ext_.size(); i += 2) {
    column_ext_[i] = std::numeric_limits<float>::infinity();
    column_ext_[i + 1] = -std::numeric_limits<float>::infinity();
  }
  set_unknown_below_z(cfg_.unknown_below_z_m);
}

OccupancyMap::~OccupancyMap() = default;

void OccupancyMap::set_unknown_below_z(double z) {
  cfg_.unknown_below_z_m = z;
  const double r = cfg_.resolution_m, z0 = cfg_.bounds_min.z();
  // First voxel whose centre lies at or above the height.
  floor_iz_ = int(std::ceil((cfg_.floor_z_m - z0) / r - 0.5));
  unknown_iz_ = int(std::ceil((cfg_.unknown_below_z_m - z0) / r - 0.5));
}

bool OccupancyMap::grid_key(const Eigen::Vector3d& p, int& ix, int& iy, int& iz) const {
  const double r = cfg_.resolution_m;
  ix = int(std::floor((p.x() - cfg_.bounds_min.x()) / r));
  iy = int(std::floor((p.y() - cfg_.bounds_min.y()) / r));
  iz = int(std::floor((p.z() - cfg_.bounds_min.z()) / r));
  return ix >= 0 && iy >= 0 && iz >= 0 && ix < nx_ && iy < ny_ && iz < nz_;
}

void OccupancyMap::set_cell(const Eigen::Vector3d& p, Cell c) {
  int ix, iy, iz;
  if (grid_key(p, ix, iy, iz)) grid_[std::size_t(index(ix, iy, iz))] = uint8_t(c);
}

bool OccupancyMap::blocked_idx(int ix, int iy, int iz) const {
  if (ix < 0 || iy < 0 || iz < 0 || ix >= nx_ || iy >= ny_ || iz >= nz_) return iz < unknown_iz_;
  switch (Cell(grid_[std::size_t(index(ix, iy, iz))])) {
    case Cell::Occupied:
      return iz >= floor_iz_;
    case Cell::Free:
      return false;
    case Cell::Unknown:
      break;
  }
  if (iz >= unknown_iz_) return false;
  // Open when the column was seen lower down (a ray passed or ended there) and nothing occupied above.
  const std::size_t col = std::size_t(iy) * nx_ + ix;
  return !(column_low_[col] < iz && iz > column_top_[col]);
}

void OccupancyMap::note_hit(std::size_t col, const Eigen::Vector3d& p) {
  // Where in the column, in 1 cm bins per axis.
  const double r = cfg_.resolution_m;
  const Eigen::Vector2d corner =
      cfg_.bounds_min.head<2>() +
      r * Eigen::Vector2d(double(col % std::size_t(nx_)), double(col / std::size_t(nx_)));
  uint32_t* h = &column_hist_[col * 2 * std::size_t(sub_)];
  for (int a = 0; a < 2; ++a) h[a * sub_ + std::clamp(int((p(a) - corner(a)) / r * sub_), 0, sub_ - 1)]++;
  float* e = &column_ext_[col * 4];
  e[0] = std::min(e[0], float(p.x()));
  e[1] = std::max(e[1], float(p.x()));
  e[2] = std::min(e[2], float(p.y()));
  e[3] = std::max(e[3], float(p.y()));
  column_zmax_[col] = std::max(column_zmax_[col], float(p.z()));
}

void OccupancyMap::blocked_extent(int ix, int iy, int iz, Eigen::Vector3d& centre,
                                  Eigen::Vector3d& half) const {
  const double r = cfg_.resolution_m;
  centre = cfg_.bounds_min + r * Eigen::Vector3d(ix + 0.5, iy + 0.5, iz + 0.5);
  half = Eigen::Vector3d::Constant(r / 2);
  if (ix < 0 || iy < 0 || iz < 0 || ix >= nx_ || iy >= ny_ || iz >= nz_) return;
  const std::size_t col = std::size_t(iy) * nx_ + ix;
  const float* e = &column_ext_[col * 4];
  // Only below (or at) the highest surface of the column: what is blocked there is that surface or
  // what stands under it; a voxel above it is blocked for another reason (never seen).
  if (!(e[0] <= e[1]) || iz > column_top_[col]) return;
  // Per axis: from the extreme points inwards to the bin edges that leave out the outer tail_share of the
  // points on each side (hits of frames whose pose was off by the odometry error fall outside the
  // surface; the clearance covers that error once, at the body), never beyond the extreme points.
  const uint32_t* h = &column_hist_[col * 2 * std::size_t(sub_)];
  for (int a = 0; a < 2; ++a) {
    const uint32_t* ha = h + a * sub_;
    long n = 0;
    for (int k = 0; k < sub_; ++k) n += ha[k];
    const long tail = long(cfg_.tail_share * double(n));
    int lo = 0, hi = sub_ - 1;
    for (long c = 0; lo < sub_ - 1 && (c += ha[lo]) <= tail;) ++lo;
    for (long c = 0; hi > 0 && (c += ha[hi]) <= tail;) --hi;
    const double base = cfg_.bounds_min(a) + r * (a == 0 ? ix : iy);
    double mn = std::max(double(e[2 * a]), base + r * lo / sub_);
    double mx = std::min(double(e[2 * a + 1]), base + r * (hi + 1) / sub_);
    if (!(mn <= mx)) mn = double(e[2 * a]), mx = double(e[2 * a + 1]);
    centre(a) = 0.5 * (mn + mx);
    half(a) = 0.5 * (mx - mn);
  }
  // The column's top voxel ends where its highest surface point was seen (a table top 2 cm into a voxel
  // is 3 cm lower than the voxel's top).
  const double lo = centre.z() - r / 2, top = column_zmax_[col];
  if (iz == column_top_[col] && top >= lo && top < lo + r) {
    centre.z() = 0.5 * (lo + top);
    half.z() = 0.5 * (top - lo);
  }
}

int OccupancyMap::insert_depth(const cv::Mat& depth, const PinholeIntrinsics& k,
                               const Eigen::Isometry3d& T_world_camera) {
  if (depth.empty() || depth.type() != CV_32FC1)
    throw std::invalid_argument("occupancy map: depth frame must be a non-empty CV_32FC1 image (got " +
                                std::to_string(depth.cols) + "x" + std::to_string(depth.rows) + ", type " +
                                std::to_string(depth.type()) + ")");
  auto& tree = impl_->tree;
  const Eigen::Vector3d o = T_world_camera.translation();
  const Eigen::Matrix3d R = T_world_camera.linear();
  octomap::Pointcloud cloud;
  const int s = cfg_.pixel_step;
  for (int v = s / 2; v < depth.rows; v += s) {
    const float* row = depth.ptr<float>(v);
    for (int u = s / 2; u < depth.cols; u += s) {
      const float z = row[u];
      if (!(z > 0) || !std::isfinite(z)) continue;
      Eigen::Vector3d pc((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      Eigen::Vector3d pw = o + R * pc;
      cloud.push_back(float(pw.x()), float(pw.y()), float(pw.z()));
      int ix, iy, iz;
      if (pc.squaredNorm() <= cfg_.max_range_m * cfg_.max_range_m && grid_key(pw, ix, iy, iz) &&
          iz >= floor_iz_)
        note_hit(std::size_t(iy) * nx_ + ix, pw);
    }
  }
  // The column rule's evidence from every `column_step`-th pixel: the ray ends in its column at the
  // surface it hit, so the column is seen down to there and something stands up to there (the floor
  // excepted). The octree's rays are sparser than the voxels at range (16 px at 2 m is 6 cm); without
  // this, columns that no sparse ray ended in would stay unknown, hence blocked, far from any furniture.
  const int cs = std::max(1, cfg_.column_step);
  const double max_r2 = cfg_.max_range_m * cfg_.max_range_m;
  for (int v = cs / 2; v < depth.rows; v += cs) {
    const float* row = depth.ptr<float>(v);
    for (int u = cs / 2; u < depth.cols; u += cs) {
      const float z = row[u];
      if (!(z > 0) || !std::isfinite(z)) continue;
      const Eigen::Vector3d pc((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      if (pc.squaredNorm() > max_r2) continue;
      int ix, iy, iz;
      const Eigen::Vector3d pw = o + R * pc;
      if (!grid_key(pw, ix, iy, iz)) continue;
      const std::size_t col = std::size_t(iy) * nx_ + ix;
      column_low_[col] = int16_t(std::min(int(column_low_[col]), iz));
      if (iz >= floor_iz_) {
        column_top_[col] = int16_t(std::max(int(column_top_[col]), iz));
        note_hit(col, pw);
      }
    }
  }
  octomap::KeySet free_cells, occupied_cells;
  const octomap::point3d origin(float(o.x()), float(o.y()), float(o.z()));
  tree.computeDiscreteUpdate(cloud, origin, free_cells, occupied_cells, cfg_.max_range_m);
  auto apply = [&](const octomap::OcTreeKey& key, bool hit) {
    octomap::OcTreeNode* n = tree.updateNode(key, hit, true);
    const octomap::point3d c = tree.keyToCoord(key);
    int ix, iy, iz;
    if (!grid_key({c.x(), c.y(), c.z()}, ix, iy, iz)) return;
    const bool occ = tree.isNodeOccupied(n);
    grid_[std::size_t(index(ix, iy, iz))] = uint8_t(occ ? Cell::Occupied : Cell::Free);
    const std::size_t col = std::size_t(iy) * nx_ + ix;
    column_low_[col] = int16_t(std::min(int(column_low_[col]), iz));
    if (occ) column_top_[col] = int16_t(std::max(int(column_top_[col]), iz));
  };
  for (const auto& key : free_cells)
    if (!occupied_cells.count(key)) apply(key, false);
  for (const auto& key : occupied_cells) apply(key, true);
  ++frames_;
  rays_ += cloud.size();
  return int(cloud.size());
}

void OccupancyMap::assume_free(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  auto& tree = impl_->tree;
  const double r = cfg_.resolution_m;
  for (double x = std::floor(min.x() / r) * r + r / 2; x < max.x(); x += r)
    for (double y = std::floor(min.y() / r) * r + r / 2; y < max.y(); y += r)
      for (double z = std::floor(min.z() / r) * r + r / 2; z < max.z(); z += r) {
        tree.setNodeValue(octomap::point3d(float(x), float(y), float(z)), tree.getClampingThresMinLog(),
                          true);
        set_cell({x, y, z}, Cell::Free);
      }
}

OccupancyMap::Cell OccupancyMap::cell(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* n = impl_->tree.search(p.x(), p.y(), p.z());
  if (!n) return Cell::Unknown;
  return impl_->tree.isNodeOccupied(n) ? Cell::Occupied : Cell::Free;
}

bool OccupancyMap::blocked(const Eigen::Vector3d& p) const {
  int ix, iy, iz;
  grid_key(p, ix, iy, iz);
  return blocked_idx(ix, iy, iz);
}

std::string OccupancyMap::why_blocked(const Eigen::Vector3d& p) const {
  int ix, iy, iz;
  if (!grid_key(p, ix, iy, iz)) return "outside the map, below the scan layer";
  const double r = cfg_.resolution_m, z0 = cfg_.bounds_min.z();
  auto z_of = [&](int k) { return z0 + (k + 0.5) * r; };
  char buf[160];
  switch (Cell(grid_[std::size_t(index(ix, iy, iz))])) {
    case Cell::Occupied:
      return "seen occupied";
    case Cell::Free:
      return "seen free";
    case Cell::Unknown:
      break;
  }
  const std::size_t col = std::size_t(iy) * nx_ + ix;
  if (column_low_[col] >= nz_) return "unknown, its column never seen";
  if (column_top_[col] >= iz) {
    std::snprintf(buf, sizeof buf, "unknown, under something seen at z %.2f", z_of(column_top_[col]));
    return buf;
  }
  std::snprintf(buf, sizeof buf, "unknown, its column seen only from z %.2f up", z_of(column_low_[col]));
  return buf;
}

namespace {
// The cells a box (grown by `extra`) may touch, and the per-axis half width of a voxel projected on
// each box axis.
struct BoxScan {
  Eigen::Vector3d lo, hi, cube;
};
BoxScan box_scan(const Eigen::Matrix3d& R, const Eigen::Vector3d& c, const Eigen::Vector3d& h, double r,
                 double extra) {
  BoxScan b;
  const Eigen::Vector3d he = h.array() + extra;
  const Eigen::Vector3d aabb = R.cwiseAbs() * he;
  b.lo = c - aabb - Eigen::Vector3d::Constant(r / 2);
  b.hi = c + aabb + Eigen::Vector3d::Constant(r / 2);
  b.cube = (r / 2) * R.cwiseAbs().colwise().sum().transpose();  // cube of edge r projected on axis i
  return b;
}

// Distance from a point to an axis-aligned rectangle (centre a, half extents e) in the plane.
double point_rect(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& e) {
  return ((p - a).cwiseAbs() - e).cwiseMax(0.0).norm();
}

// Euclidean distance from the oriented box to the axis-aligned box (centre a, half extents e); 0 when
// they overlap. Exact when one of the box's axes is vertical (the body flies level in tricopter mode and
// upright in horizontal mode: both are prisms over a rectangle, so the distance is the footprints'
// distance and the height gap, in quadrature; the footprints' is the least of vertex-to-rectangle
// distances, since two convex polygons apart are nearest at a vertex of one). Otherwise (mid-roll) a
// lower bound: the axis-aligned box is replaced by its bounding box in the box's frame.
double box_aabb_distance(const OrientedBox& box, const Eigen::Vector3d& a, const Eigen::Vector3d& e) {
  const Eigen::Matrix3d& R = box.R;
  int up = -1;
  for (int i = 0; i < 3; ++i)
    if (std::abs(R(2, i)) > 1 - 1e-9) up = i;
  if (up < 0) {
    const Eigen::Matrix3d Rt = R.transpose();
    return ((Rt * (a - box.c)).cwiseAbs() - box.h - Rt.cwiseAbs() * e).cwiseMax(0.0).norm();
  }
  const int i = (up + 1) % 3, j = (up + 2) % 3;
  const Eigen::Vector2d u = R.col(i).head<2>().normalized(), v = R.col(j).head<2>().normalized();
  const double hu = box.h(i), hv = box.h(j);
  const Eigen::Vector2d c = box.c.head<2>(), a2 = a.head<2>(), e2 = e.head<2>();
  const double dz = std::max(0.0, std::abs(a.z() - box.c.z()) - box.h(up) - e.z());
  // Separated in the plane? (the four axes of the two rectangles)
  const Eigen::Vector2d d = a2 - c;
  const bool apart = std::abs(d.x()) > e2.x() + hu * std::abs(u.x()) + hv * std::abs(v.x()) ||
                     std::abs(d.y()) > e2.y() + hu * std::abs(u.y()) + hv * std::abs(v.y()) ||
                     std::abs(d.dot(u)) > hu + e2.x() * std::abs(u.x()) + e2.y() * std::abs(u.y()) ||
                     std::abs(d.dot(v)) > hv + e2.x() * std::abs(v.x()) + e2.y() * std::abs(v.y());
  if (!apart) return dz;
  double dxy = std::numeric_limits<double>::infinity();
  for (int su = -1; su <= 1; su += 2)
    for (int sv = -1; sv <= 1; sv += 2) {
      // A corner of the box against the rectangle, a corner of the rectangle against the box.
      dxy = std::min(dxy, point_rect(c + su * hu * u + sv * hv * v, a2, e2));
      const Eigen::Vector2d q = a2 + Eigen::Vector2d(su * e2.x(), sv * e2.y()) - c;
      dxy = std::min(dxy, point_rect({q.dot(u), q.dot(v)}, Eigen::Vector2d::Zero(), {hu, hv}));
    }
  return std::hypot(dxy, dz);
}
}  // namespace

bool OccupancyMap::box_blocked(const OrientedBox& box, double clearance, Eigen::Vector3d* where,
                               const Excuse* excuse) const {
  const Eigen::Vector3d& c = box.c;
  const Eigen::Matrix3d& R = box.R;
  const Eigen::Vector3d& h = box.h;
  const double r = cfg_.resolution_m;
  const BoxScan b = box_scan(R, c, h, r, clearance);
  const Eigen::Vector3d lim = h.array() + clearance + b.cube.array();
  const Eigen::Matrix3d Rt = R.transpose();
  int x0, y0, z0, x1, y1, z1;
  grid_key(b.lo, x0, y0, z0);
  grid_key(b.hi, x1, y1, z1);
  const Eigen::Vector3d o = cfg_.bounds_min + Eigen::Vector3d::Constant(r / 2);
  for (int iz = z0; iz <= z1; ++iz)
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const Eigen::Vector3d q = o + r * Eigen::Vector3d(ix, iy, iz);
        const Eigen::Vector3d l = Rt * (q - c);
        if (std::abs(l.x()) > lim.x() || std::abs(l.y()) > lim.y() || std::abs(l.z()) > lim.z()) continue;
        if (!blocked_idx(ix, iy, iz)) continue;
        // The blocked part of the voxel, nearer than the clearance to the box?
        Eigen::Vector3d a, e;
        blocked_extent(ix, iy, iz, a, e);
        const double d = box_aabb_distance(box, a, e);
        if (clearance > 0 ? d >= clearance : d > 0) continue;
        if (excuse && excuse->zone.contains(q) && d >= box_aabb_distance(excuse->start, a, e) - 1e-4)
          continue;  // grazed at the start, and no nearer now
        if (where) *where = q;
        return true;
      }
  return false;
}

double OccupancyMap::box_clearance(const OrientedBox& box, double search_m) const {
  const Eigen::Vector3d& c = box.c;
  const Eigen::Matrix3d& R = box.R;
  const Eigen::Vector3d& h = box.h;
  const double r = cfg_.resolution_m;
  const BoxScan b = box_scan(R, c, h, r, search_m);
  const Eigen::Vector3d lim = h + b.cube;
  const Eigen::Matrix3d Rt = R.transpose();
  int x0, y0, z0, x1, y1, z1;
  grid_key(b.lo, x0, y0, z0);
  grid_key(b.hi, x1, y1, z1);
  const Eigen::Vector3d o = cfg_.bounds_min + Eigen::Vector3d::Constant(r / 2);
  double best = search_m;
  for (int iz = z0; iz <= z1; ++iz)
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const Eigen::Vector3d q = o + r * Eigen::Vector3d(ix, iy, iz);
        const Eigen::Vector3d e = ((Rt * (q - c)).cwiseAbs() - lim).cwiseMax(0.0);
        if (e.norm() >= best || !blocked_idx(ix, iy, iz)) continue;
        Eigen::Vector3d a, ha;
        blocked_extent(ix, iy, iz, a, ha);
        const double d = box_aabb_distance(box, a, ha);
        if (d >= best) continue;
        best = d;
        if (best <= 0) return 0;
      }
  return best;
}

std::size_t OccupancyMap::occupied_voxels() const {
  auto& tree = impl_->tree;
  tree.updateInnerOccupancy();
  std::size_t n = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) ++n;
  return n;
}

void OccupancyMap::write_bt(const std::string& path) const {
  namespace fs = std::filesystem;
  auto& tree = impl_->tree;
  tree.updateInnerOccupancy();
  fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  fs::path tmp = p.parent_path() / (".tmp_" + p.filename().string());
  if (!tree.writeBinary(tmp.string()))
    throw std::runtime_error("occupancy map: cannot write `" + tmp.string() + "`");
  fs::rename(tmp, p);
}

}  // namespace gf::mission
