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
  column_ext_.resize(std::size_t(nx_) * ny_ * 2 * kDirs);
  column_zmax_.assign(std::size_t(nx_) * ny_, -std::numeric_limits<float>::infinity());
  sub_ = std::max(1, int(std::lround(r / 0.01)));
  dsub_ = int(std::ceil(sub_ * std::sqrt(2.0) - 1e-9));
  column_hist_.assign(std::size_t(nx_) * ny_ * hist_stride(), 0);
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

namespace {
// The directions a column's extent is kept along: x, y and the two diagonals. A face at an angle to the
// grid cuts a column's square obliquely; the x and y extents of its points then span a rectangle whose
// corner reaches up to 0.7 voxels beyond the face (3.5 cm at 5 cm voxels, at 45 degrees). The diagonal
// extents cut that corner off: the column's blocked part is an octagon around its points.
constexpr double kRs2 = 0.70710678118654752;
const Eigen::Vector2d kDir[4] = {{1, 0}, {0, 1}, {kRs2, kRs2}, {kRs2, -kRs2}};
}  // namespace

int OccupancyMap::bins(int a) const {
  return a < 2 ? sub_ : dsub_;
}
int OccupancyMap::hist_offset(int a) const {
  return a < 2 ? a * sub_ : 2 * sub_ + (a - 2) * dsub_;
}
std::size_t OccupancyMap::hist_stride() const {
  return std::size_t(2 * sub_ + 2 * dsub_);
}

void OccupancyMap::column_span(std::size_t col, int a, double& lo, double& width) const {
  const double r = cfg_.resolution_m;
  const Eigen::Vector2d corner =
      cfg_.bounds_min.head<2>() +
      r * Eigen::Vector2d(double(col % std::size_t(nx_)), double(col / std::size_t(nx_)));
  // The square's least coordinate along the direction, and its width there (r, or r sqrt 2 diagonally).
  lo = kDir[a].dot(corner) + (a == 3 ? -r * kRs2 : 0.0);
  width = a < 2 ? r : 2 * r * kRs2;
}

void OccupancyMap::note_hit(std::size_t col, const Eigen::Vector3d& p) {
  // Where in the column, in bins of about 1 cm per direction.
  uint32_t* h = &column_hist_[col * hist_stride()];
  float* e = &column_ext_[col * 2 * kDirs];
  for (int a = 0; a < kDirs; ++a) {
    double lo, w;
    column_span(col, a, lo, w);
    const double s = kDir[a].dot(p.head<2>());
    h[hist_offset(a) + std::clamp(int((s - lo) / w * bins(a)), 0, bins(a) - 1)]++;
    e[2 * a] = std::min(e[2 * a], float(s));
    e[2 * a + 1] = std::max(e[2 * a + 1], float(s));
  }
  column_zmax_[col] = std::max(column_zmax_[col], float(p.z()));
}

struct OccupancyMap::Part {
  Eigen::Vector3d c, h;                   // the box of the blocked part (world axes)
  double lo[2] = {0, 0}, hi[2] = {0, 0};  // along the diagonals kDir[2], kDir[3]
  bool cut = false;                       // do those cut a corner off the box?
};

void OccupancyMap::blocked_part(int ix, int iy, int iz, Part& part) const {
  const double r = cfg_.resolution_m;
  Eigen::Vector3d& centre = part.c;
  Eigen::Vector3d& half = part.h;
  part.cut = false;
  centre = cfg_.bounds_min + r * Eigen::Vector3d(ix + 0.5, iy + 0.5, iz + 0.5);
  half = Eigen::Vector3d::Constant(r / 2);
  if (ix < 0 || iy < 0 || iz < 0 || ix >= nx_ || iy >= ny_ || iz >= nz_) return;
  const std::size_t col = std::size_t(iy) * nx_ + ix;
  const float* e = &column_ext_[col * 2 * kDirs];
  // Only below (or at) the highest surface of the column: what is blocked there is that surface or
  // what stands under it; a voxel above it is blocked for another reason (never seen).
  if (!(e[0] <= e[1]) || iz > column_top_[col]) return;
  // Per direction: from the extreme points inwards to the bin edges that leave out the outer tail_share
  // of the points on each side (hits of frames whose pose was off by the odometry error fall outside the
  // surface; the clearance covers that error once, at the body), never beyond the extreme points.
  const uint32_t* h = &column_hist_[col * hist_stride()];
  double mn[kDirs], mx[kDirs];
  for (int a = 0; a < kDirs; ++a) {
    const uint32_t* ha = h + hist_offset(a);
    const int nb = bins(a);
    long n = 0;
    for (int k = 0; k < nb; ++k) n += ha[k];
    const long tail = long(cfg_.tail_share * double(n));
    int lo = 0, hi = nb - 1;
    for (long c = 0; lo < nb - 1 && (c += ha[lo]) <= tail;) ++lo;
    for (long c = 0; hi > 0 && (c += ha[hi]) <= tail;) --hi;
    double base, w;
    column_span(col, a, base, w);
    mn[a] = std::max(double(e[2 * a]), base + w * lo / nb);
    mx[a] = std::min(double(e[2 * a + 1]), base + w * (hi + 1) / nb);
    if (!(mn[a] <= mx[a])) mn[a] = double(e[2 * a]), mx[a] = double(e[2 * a + 1]);
  }
  for (int a = 0; a < 2; ++a) {
    centre(a) = 0.5 * (mn[a] + mx[a]);
    half(a) = 0.5 * (mx[a] - mn[a]);
  }
  // The diagonals, where they cut a corner off the box by more than a millimetre.
  for (int a = 2; a < kDirs && cfg_.diagonal_extents; ++a) {
    const double reach = kRs2 * (half.x() + half.y()), mid = kDir[a].dot(centre.head<2>());
    part.lo[a - 2] = mn[a];
    part.hi[a - 2] = mx[a];
    part.cut = part.cut || mn[a] > mid - reach + 1e-3 || mx[a] < mid + reach - 1e-3;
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

// The box axis that is vertical, or -1.
int vertical_axis(const Eigen::Matrix3d& R) {
  for (int i = 0; i < 3; ++i)
    if (std::abs(R(2, i)) > 1 - 1e-9) return i;
  return -1;
}

// Euclidean distance from the oriented box to the axis-aligned box (centre a, half extents e); 0 when
// they overlap. Exact when one of the box's axes is vertical (the body flies level in tricopter mode and
// upright in horizontal mode: both are prisms over a rectangle, so the distance is the footprints'
// distance and the height gap, in quadrature; the footprints' is the least of vertex-to-rectangle
// distances, since two convex polygons apart are nearest at a vertex of one). Otherwise (mid-roll) a
// lower bound: the axis-aligned box is replaced by its bounding box in the box's frame.
double box_aabb_distance(const OrientedBox& box, const Eigen::Vector3d& a, const Eigen::Vector3d& e) {
  const Eigen::Matrix3d& R = box.R;
  const int up = vertical_axis(R);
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

// A convex polygon in the plane: a rectangle with up to four corners cut off.
struct Poly {
  Eigen::Vector2d v[8];
  int n = 0;
};

// Keep the part of P where d . p >= c.
void clip(Poly& P, const Eigen::Vector2d& d, double c) {
  Poly out;
  for (int i = 0; i < P.n && out.n < 8; ++i) {
    const Eigen::Vector2d &a = P.v[i], &b = P.v[(i + 1) % P.n];
    const double sa = d.dot(a) - c, sb = d.dot(b) - c;
    if (sa >= 0) out.v[out.n++] = a;
    if ((sa >= 0) != (sb >= 0) && out.n < 8) out.v[out.n++] = a + (b - a) * (sa / (sa - sb));
  }
  P = out;
}

}  // namespace

double OccupancyMap::part_distance(const OrientedBox& box, const Part& part, double enough) {
  const double d = box_aabb_distance(box, part.c, part.h);
  const int up = vertical_axis(box.R);
  // The box alone bounds the distance from below; the octagon only matters when it may reach `enough`.
  if (!part.cut || up < 0 || d >= enough) return d;
  Poly oct;
  const Eigen::Vector2d a = part.c.head<2>(), e = part.h.head<2>();
  oct.n = 4;
  oct.v[0] = a + Eigen::Vector2d(e.x(), e.y());
  oct.v[1] = a + Eigen::Vector2d(-e.x(), e.y());
  oct.v[2] = a + Eigen::Vector2d(-e.x(), -e.y());
  oct.v[3] = a + Eigen::Vector2d(e.x(), -e.y());
  for (int k = 0; k < 2; ++k) {
    clip(oct, kDir[2 + k], part.lo[k]);
    clip(oct, -kDir[2 + k], -part.hi[k]);
  }
  if (oct.n < 3) return d;  // the trimmed extents disagree (few points): the box alone
  // The footprints' gap along the edge normals of both (the body's two axes, the octagon's diagonals; its
  // x and y edges are the box's, already in d): the distance of two convex polygons where the nearest
  // pair is a vertex and an edge, a lower bound where it is two vertices.
  const int i = (up + 1) % 3, j = (up + 2) % 3;
  const Eigen::Vector2d u = box.R.col(i).head<2>().normalized(), v = box.R.col(j).head<2>().normalized();
  const Eigen::Vector2d c = box.c.head<2>();
  double gap = 0;
  for (const Eigen::Vector2d& n : {u, v, kDir[2], kDir[3]}) {
    const double m = n.dot(c), rho = box.h(i) * std::abs(n.dot(u)) + box.h(j) * std::abs(n.dot(v));
    double lo = 1e300, hi = -1e300;
    for (int k = 0; k < oct.n; ++k) lo = std::min(lo, n.dot(oct.v[k])), hi = std::max(hi, n.dot(oct.v[k]));
    gap = std::max({gap, lo - (m + rho), (m - rho) - hi});
  }
  const double dz = std::max(0.0, std::abs(part.c.z() - box.c.z()) - box.h(up) - part.h.z());
  return std::max(d, std::hypot(gap, dz));
}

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
        Part part;
        blocked_part(ix, iy, iz, part);
        const double need = clearance > 0 ? clearance : 1e-12;
        const double d = part_distance(box, part, need);
        if (d >= need) continue;
        if (excuse && excuse->zone.contains(q) &&
            d >= part_distance(excuse->start, part, std::numeric_limits<double>::infinity()) - 1e-4)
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
        Part part;
        blocked_part(ix, iy, iz, part);
        const double d = part_distance(box, part, best);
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
