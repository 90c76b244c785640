#include "graspflow/stages/geometry/concave_cut.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

ConcaveCut concave_cut(const cv::Mat& mask, const cv::Mat& depth, const Camera& cam,
                       const ConcaveCutConfig& cfg) {
  require_mask_and_depth(mask, depth, "concave_cut");
  ConcaveCut out;
  out.mask = mask;
  std::vector<cv::Point> on;
  mask_pixels(mask, on);
  if (on.empty()) return out;
  const cv::Rect box = cv::boundingRect(on);
  const int s = std::max(1, cfg.stride_px);
  // Point and normal of each mask pixel on the grid, computed once (`valid` says which hold one): only the
  // mask's pixels are visited, a few percent of the box.
  const int gw = (box.width + s - 1) / s, gh = (box.height + s - 1) / s;
  std::vector<uchar> valid(std::size_t(gw) * std::size_t(gh), 0);
  std::vector<Eigen::Vector3f> pts(valid.size()), nrm(valid.size());
  const auto at = [gw](int gx, int gy) { return std::size_t(gy) * std::size_t(gw) + std::size_t(gx); };
  std::vector<cv::Point> cells;
  NormalConfig ncfg;
  ncfg.normal_step_m = cfg.normal_step_m;
  for (const cv::Point& p : on) {
    const int u = p.x, v = p.y;
    if ((u - box.x) % s || (v - box.y) % s) continue;
    const float z = depth.ptr<float>(v)[u];
    if (!(std::isfinite(z) && z > 0)) continue;
    Eigen::Vector3f n;
    if (!depth_normal(depth, cam, u, v, ncfg, n)) continue;
    const int gx = (u - box.x) / s, gy = (v - box.y) / s;
    pts[at(gx, gy)] = pixel_to_camera(u, v, z, cam).cast<float>();
    nrm[at(gx, gy)] = n;
    valid[at(gx, gy)] = 1;
    cells.emplace_back(gx, gy);
  }
  const float limit = float(-2 * std::sin(cfg.crease_deg * 3.14159265358979323846 / 360));
  const int dirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  cv::Mat cut;
  for (const cv::Point& g : cells) {
    const int gx = g.x, gy = g.y;
    // gap_m on the surface, in grid cells at this depth (about gap / sqrt 2 along a diagonal).
    const double k_px = cfg.gap_m * cam.fx / pts[at(gx, gy)].z();
    bool crease = false;
    for (const auto& d : dirs) {
      const int k = std::max(1, round_px(k_px / (s * (d[0] && d[1] ? 1.4142 : 1.0))));
      const int x1 = gx - k * d[0], y1 = gy - k * d[1], x2 = gx + k * d[0], y2 = gy + k * d[1];
      if (x1 < 0 || x2 < 0 || y1 < 0 || y2 < 0 || x1 >= gw || x2 >= gw || y1 >= gh || y2 >= gh) continue;
      const std::size_t i1 = at(x1, y1), i2 = at(x2, y2);
      if (!valid[i1] || !valid[i2]) continue;
      const Eigen::Vector3f dP = pts[i1] - pts[i2];
      const float len = dP.norm();
      // Farther apart than a surface at gap_m either side can be: another surface behind.
      if (len > 3 * cfg.gap_m || len <= 0) continue;
      if ((nrm[i1] - nrm[i2]).dot(dP) < limit * len) {
        crease = true;
        break;
      }
    }
    if (!crease) continue;
    if (cut.empty()) cut = mask.clone();
    const cv::Rect cell =
        cv::Rect(box.x + gx * s, box.y + gy * s, s, s) & cv::Rect(0, 0, mask.cols, mask.rows);
    out.cleared_px += cv::countNonZero(cut(cell));
    cut(cell).setTo(0);
  }
  if (!cut.empty()) out.mask = cut;
  return out;
}

}  // namespace gf::geometry
