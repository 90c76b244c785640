#include "graspflow/stages/geometry/cluster.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace gf::geometry {

namespace {

inline std::uint64_t cell_key(std::int64_t x, std::int64_t y, std::int64_t z) {
  // 21 bits per axis (+-1e6 cells), enough for any room-sized cloud at centimetre cells.
  const std::uint64_t m = (1u << 21) - 1;
  return ((std::uint64_t(x) & m) << 42) | ((std::uint64_t(y) & m) << 21) | (std::uint64_t(z) & m);
}

}  // namespace

Points largest_cluster(const Points& cloud, const Plane* plane, const ClusterConfig& cfg) {
  if (!(cfg.cluster_tolerance_m > 0)) throw std::invalid_argument("cluster_tolerance_m must be > 0");
  const bool has_normals = cloud.normals.size() == cloud.xyz.size();
  std::vector<std::uint32_t> keep;
  keep.reserve(cloud.xyz.size());
  const bool use_plane = plane && plane->valid;
  for (std::size_t i = 0; i < cloud.xyz.size(); ++i) {
    const auto& p = cloud.xyz[i];
    if (!p.allFinite()) continue;
    if (use_plane && plane->normal.dot(p) + plane->d < cfg.plane_distance_m) continue;
    keep.push_back(std::uint32_t(i));
  }
  Points out;
  if (keep.empty()) {
    out.reason = cloud.xyz.empty() ? (cloud.reason.empty() ? "empty cloud" : cloud.reason)
                                   : "no point above the support plane";
    return out;
  }
  const double tol = cfg.cluster_tolerance_m, tol2 = tol * tol;
  auto cell = [&](const Eigen::Vector3d& p, int axis) { return std::int64_t(std::floor(p[axis] / tol)); };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  grid.reserve(keep.size() / 4 + 16);
  for (std::uint32_t k = 0; k < keep.size(); ++k) {
    const auto& p = cloud.xyz[keep[k]];
    grid[cell_key(cell(p, 0), cell(p, 1), cell(p, 2))].push_back(k);
  }
  std::vector<int> label(keep.size(), -1);
  std::vector<std::uint32_t> queue;
  std::vector<std::uint32_t> best_members, members;
  int n_clusters = 0;
  for (std::uint32_t seed = 0; seed < keep.size(); ++seed) {
    if (label[seed] >= 0) continue;
    members.clear();
    queue.assign(1, seed);
    label[seed] = n_clusters;
    while (!queue.empty()) {
      const std::uint32_t k = queue.back();
      queue.pop_back();
      members.push_back(k);
      const auto& p = cloud.xyz[keep[k]];
      const std::int64_t cx = cell(p, 0), cy = cell(p, 1), cz = cell(p, 2);
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dz = -1; dz <= 1; ++dz) {
            auto it = grid.find(cell_key(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (std::uint32_t j : it->second) {
              if (label[j] >= 0) continue;
              if ((cloud.xyz[keep[j]] - p).squaredNorm() <= tol2) {
                label[j] = n_clusters;
                queue.push_back(j);
              }
            }
          }
    }
    ++n_clusters;
    if (members.size() > best_members.size()) best_members.swap(members);
  }
  if (int(best_members.size()) < cfg.min_cluster_points) {
    out.reason = "largest of " + std::to_string(n_clusters) + " cluster(s) has " +
                 std::to_string(best_members.size()) + " points < min_cluster_points " +
                 std::to_string(cfg.min_cluster_points);
    return out;
  }
  std::sort(best_members.begin(), best_members.end());  // keep the cloud's (image) order
  out.xyz.reserve(best_members.size());
  for (std::uint32_t k : best_members) {
    out.xyz.push_back(cloud.xyz[keep[k]]);
    if (has_normals) out.normals.push_back(cloud.normals[keep[k]]);
  }
  return out;
}

}  // namespace gf::geometry
