#include "graspflow/stages/geometry/tangent_face.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The world point the depth image holds on the line of sight through world point `p`, if any.
struct DepthReader {
  const cv::Mat& depth;
  const Camera& cam;
  const Eigen::Isometry3d& T;     // world <- camera
  const Eigen::Isometry3d T_inv;  // camera <- world

  std::optional<Eigen::Vector3d> seen_at(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d c = T_inv * p;
    if (c.z() <= 1e-6) return std::nullopt;
    const double u = cam.fx * c.x() / c.z() + cam.cx, v = cam.fy * c.y() / c.z() + cam.cy;
    const int iu = round_px(u), iv = round_px(v);
    if (iu < 0 || iv < 0 || iu >= depth.cols || iv >= depth.rows) return std::nullopt;
    const float z = depth.at<float>(iv, iu);
    if (!std::isfinite(z) || z <= 0) return std::nullopt;
    return T * pixel_to_camera(iu, iv, z, cam);
  }
};

// Signed distance of `m` from the cylinder's surface (positive outside).
double radial(const Eigen::Vector3d& m, const Eigen::Vector3d& c, const Eigen::Vector3d& a, double r) {
  const Eigen::Vector3d q = m - c;
  return (q - q.dot(a) * a).norm() - r;
}

enum class End { kFarther, kNearer, kCannotTell, kAttached };

std::optional<cv::Point2d> project(const DepthReader& rd, const Eigen::Vector3d& p) {
  return camera_to_pixel(rd.T_inv * p, rd.cam);
}

// What the image shows beyond the arc end at angle `phi` on side `side` (+1: towards +e2), walking in the
// image away from the axis to a little past the cylinder's outline (past_outline_frac radii, 3 pixels at
// least: a fit's radius is that good): a depth step larger than the surface's slope allows is an outline,
// farther or nearer (a hole is bridged: the depth after it decides, as a structured-light shadow sits beside
// a step); depths that stay connected all the way are a surface attached to the curve.
End beyond(const DepthReader& rd, const Eigen::Vector3d& c, const Eigen::Vector3d& e1,
           const Eigen::Vector3d& e2, double r, double phi, int side, const TangentFaceConfig& cfg) {
  const Eigen::Vector3d p_end = c + r * (std::cos(phi) * e1 + std::sin(phi) * e2);
  const auto p0 = project(rd, p_end), pc = project(rd, c), ps = project(rd, c + side * r * e2);
  if (!p0 || !pc || !ps) return End::kCannotTell;
  cv::Point2d dir = *ps - *pc;
  const double px_per_r = std::hypot(dir.x, dir.y);
  if (px_per_r < 2) return End::kCannotTell;  // too small in the image to tell
  dir /= px_per_r;
  const double to_outline = (1 - side * std::sin(phi)) * px_per_r;
  const int steps = int(std::ceil(to_outline + std::max(3.0, cfg.past_outline_frac * px_per_r)));
  const int search = steps + 12;  // ended in a hole: the next depth beyond it decides
  const double z_c = (rd.T_inv * c).z(), footprint = z_c / rd.cam.fx;
  const auto depth_at = [&](int k) -> double {
    const cv::Point2d q = *p0 + k * dir;
    const int iu = round_px(q.x), iv = round_px(q.y);
    if (iu < 0 || iv < 0 || iu >= rd.depth.cols || iv >= rd.depth.rows) return -1;  // off the image
    const float z = rd.depth.at<float>(iv, iu);
    return std::isfinite(z) && z > 0 ? z : 0;  // 0: no depth here
  };
  int valid = 0, last = -1;
  double z_last = 0;
  for (int k = 0; k <= search; ++k) {
    if (k > steps && last == k - 1) break;  // the walk ended on a depth
    const double z = depth_at(k);
    if (z < 0) break;
    if (z == 0) continue;
    const double step_z = (z - z_last) / std::max(1, k - last);
    if (last >= 0 && std::abs(z - z_last) > cfg.tolerance_m + 2.5 * footprint * (k - last)) {
      // A step, unless the depth goes on rising (or falling) as fast: a face seen at a grazing angle.
      bool ramp = false;
      for (int k2 = k + 1; k2 <= k + 3 && !ramp; ++k2) {
        const double z2 = depth_at(k2);
        if (z2 <= 0) continue;
        ramp = (z2 - z) / (k2 - k) * step_z > 0 && std::abs(z2 - z) / (k2 - k) >= 0.5 * std::abs(step_z);
        break;
      }
      if (!ramp) return z > z_last ? End::kFarther : End::kNearer;
    }
    valid += k <= steps;
    last = k;
    z_last = z;
  }
  return last >= steps && valid >= std::min(cfg.min_depths, steps / 2) ? End::kAttached : End::kCannotTell;
}

}  // namespace

Cylinder check_tangent_faces(const Cylinder& cylinder, const cv::Mat& depth, const Camera& cam,
                             const Eigen::Isometry3d& T_world_camera, const TangentFaceConfig& cfg,
                             TangentFaceReport* report) {
  TangentFaceReport local;
  TangentFaceReport& rep = report ? *report : local;
  rep = {};
  if (!cylinder.valid) return cylinder;
  require_type(depth, CV_32FC1, "tangent_face: depth");
  const DepthReader rd{depth, cam, T_world_camera, T_world_camera.inverse()};
  const Eigen::Vector3d a = cylinder.axis.normalized();
  const Eigen::Vector3d eye = T_world_camera.translation();
  const double r = cylinder.radius_m;
  const double step = 2 * kPi / 180;
  const int n_st = std::max(1, cfg.stations);
  char buf[200];
  for (int k = 0; k < n_st; ++k) {
    const double f = n_st == 1 ? 0.0 : -0.35 + 0.7 * k / (n_st - 1);
    const Eigen::Vector3d c = cylinder.center + f * cylinder.length_m * a;
    Eigen::Vector3d w = eye - c;
    w -= w.dot(a) * a;
    const double d = w.norm();
    if (d <= 1.05 * r) continue;  // the camera inside or at the surface: nothing to tell
    const Eigen::Vector3d e1 = w / d, e2 = a.cross(e1);
    const double limb = std::acos(r / d);
    // The samples of the visible arc on the cylinder, and its longest run (gaps of 2 samples bridged).
    const int n = int(2 * limb / step) + 1;
    int best_lo = 0, best_hi = -1, lo = -1, last_on = -1;
    for (int i = 0; i < n; ++i) {
      const double phi = -limb + i * step;
      const auto m = rd.seen_at(c + r * (std::cos(phi) * e1 + std::sin(phi) * e2));
      if (!m || std::abs(radial(*m, c, a, r)) > cfg.tolerance_m) continue;
      if (lo < 0 || i - last_on > 3) lo = i;
      last_on = i;
      if (i - lo > best_hi - best_lo) best_lo = lo, best_hi = i;
    }
    if (best_hi - best_lo < 2) continue;  // too little of the cylinder in the depth to tell its ends
    const double phi_lo = -limb + best_lo * step, phi_hi = -limb + best_hi * step;
    const End lo_end = beyond(rd, c, e1, e2, r, phi_lo, -1, cfg);
    const End hi_end = beyond(rd, c, e1, e2, r, phi_hi, +1, cfg);
    // An outline (farther) on either side: a cylinder's; attached on one side and the other attached or
    // hidden by something nearer: part of a larger solid; otherwise this station cannot tell.
    const bool outline = lo_end == End::kFarther || hi_end == End::kFarther;
    const bool attached = lo_end == End::kAttached || hi_end == End::kAttached;
    if (!outline && !attached) continue;
    ++rep.stations_deciding;
    const bool face = attached && !outline && lo_end != End::kCannotTell && hi_end != End::kCannotTell;
    rep.stations_face += face;
    if (report) {  // the note only for a caller that asks
      std::snprintf(buf, sizeof buf, "station %+.2f: arc %.0f..%.0f deg of +-%.0f, ends %d/%d%s\n", f,
                    phi_lo * 180 / kPi, phi_hi * 180 / kPi, limb * 180 / kPi, int(lo_end), int(hi_end),
                    face ? " (face)" : "");
      rep.note += buf;
    }
  }
  if (rep.stations_face < 2 || 2 * rep.stations_face <= rep.stations_deciding) return cylinder;
  Cylinder out = cylinder;
  out.valid = false;
  std::snprintf(buf, sizeof buf,
                "the surface goes on past the curve with no outline at %d of %d cross-sections: the "
                "rounded edge of a box, not a cylinder",
                rep.stations_face, rep.stations_deciding);
  out.reason = buf;
  return out;
}

}  // namespace gf::geometry
