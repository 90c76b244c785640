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
  cv::findNonZero(mask, on);
  if (on.empty()) return out;
  const cv::Rect box = cv::boundingRect(on);
  const int s = std::max(1, cfg.stride_px);
  // Point and normal of each mask pixel on the grid, computed once: NaN where it has none.
  const int gw = (box.width + s - 1) / s, gh = (box.height + s - 1) / s;
  cv::Mat pts(gh, gw, CV_32FC3, cv::Scalar::all(std::nanf(""))), nrm(gh, gw, CV_32FC3);
  NormalConfig ncfg;
  ncfg.normal_step_m = cfg.normal_step_m;
  const float ifx = float(1 / cam.fx), ify = float(1 / cam.fy);
  for (int gy = 0; gy < gh; ++gy) {
    const int v = box.y + gy * s;
    const uchar* m = mask.ptr<uchar>(v);
    const float* z = depth.ptr<float>(v);
    for (int gx = 0; gx < gw; ++gx) {
      const int u = box.x + gx * s;
      if (!m[u] || !(std::isfinite(z[u]) && z[u] > 0)) continue;
      Eigen::Vector3f n;
      if (!depth_normal(depth, cam, u, v, ncfg, n)) continue;
      pts.at<cv::Vec3f>(gy, gx) = {(float(u) - float(cam.cx)) * ifx * z[u],
                                   (float(v) - float(cam.cy)) * ify * z[u], z[u]};
      nrm.at<cv::Vec3f>(gy, gx) = {n.x(), n.y(), n.z()};
    }
  }
  const float limit = float(-2 * std::sin(cfg.crease_deg * 3.14159265358979323846 / 360));
  const int dirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  cv::Mat cut;
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const cv::Vec3f pc = pts.at<cv::Vec3f>(gy, gx);
      if (!std::isfinite(pc[2])) continue;
      // gap_m on the surface, in grid cells at this depth (about gap / sqrt 2 along a diagonal).
      const double k_px = cfg.gap_m * cam.fx / pc[2];
      bool crease = false;
      for (const auto& d : dirs) {
        const int k = std::max(1, int(std::lround(k_px / (s * (d[0] && d[1] ? 1.4142 : 1.0)))));
        const int x1 = gx - k * d[0], y1 = gy - k * d[1], x2 = gx + k * d[0], y2 = gy + k * d[1];
        if (x1 < 0 || x2 < 0 || y1 < 0 || y2 < 0 || x1 >= gw || x2 >= gw || y1 >= gh || y2 >= gh) continue;
        const cv::Vec3f a = pts.at<cv::Vec3f>(y1, x1), b = pts.at<cv::Vec3f>(y2, x2);
        if (!std::isfinite(a[2]) || !std::isfinite(b[2])) continue;
        const Eigen::Vector3f P1(a[0], a[1], a[2]), P2(b[0], b[1], b[2]);
        const Eigen::Vector3f dP = P1 - P2;
        const float len = dP.norm();
        // Farther apart than a surface at gap_m either side can be: another surface behind.
        if (len > 3 * cfg.gap_m || len <= 0) continue;
        const cv::Vec3f na = nrm.at<cv::Vec3f>(y1, x1), nb = nrm.at<cv::Vec3f>(y2, x2);
        const Eigen::Vector3f n1(na[0], na[1], na[2]), n2(nb[0], nb[1], nb[2]);
        if ((n1 - n2).dot(dP) < limit * len) {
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
