#include "graspflow/stages/geometry/outline_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {
namespace {

// The camera and the images, in the cylinder's frame.
struct View {
  const cv::Mat& mask;
  const cv::Mat& depth;
  const Camera& cam;
  const Eigen::Isometry3d& T;     // world <- camera
  const Eigen::Isometry3d T_inv;  // camera <- world

  std::optional<cv::Point2d> project(const Eigen::Vector3d& p) const {
    return camera_to_pixel(T_inv * p, cam);
  }
  double depth_of(const Eigen::Vector3d& p) const { return (T_inv * p).z(); }
  bool inside(int u, int v) const { return u >= 0 && v >= 0 && u < mask.cols && v < mask.rows; }
  // The world direction of the line of sight through pixel (u, v).
  Eigen::Vector3d ray(double u, double v) const {
    return (T.linear() * pixel_to_camera(u, v, 1, cam)).normalized();
  }
};

// A limb's line of sight in the plane across the axis (the input fit's axis point as origin, (u1, u2) as
// axes): through `o`, unit direction `d`; its noise in metres and the metres a pixel spans there.
struct Limb {
  Eigen::Vector2d o, d;
  double sigma_m;
  double m_per_px;
  int side = 0;  // -1 or +1: which limb of the cross-section
};

// The limb at `p` (on the cylinder of axis point `c`, direction `a`, radius `r`; outward normal `n`), if
// the colour outline shows it: the mask boundary nearest to p's projection along the projected normal,
// inside for 2 pixels and outside for 2, whose depth inside lies on the cylinder and whose depth beyond
// steps away (or is missing). Returns the boundary's pixel.
std::optional<cv::Point2d> find_limb(const View& vw, const Eigen::Vector3d& c, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& p, const Eigen::Vector3d& n, double r,
                                     const OutlineConfig& cfg) {
  const auto p0 = vw.project(p), p1 = vw.project(p + 0.25 * r * n);
  if (!p0 || !p1) return std::nullopt;
  cv::Point2d dir = *p1 - *p0;
  const double px_per_m = std::hypot(dir.x, dir.y) / (0.25 * r);
  if (px_per_m * r < 2) return std::nullopt;  // too small in the image to tell
  dir /= std::hypot(dir.x, dir.y);
  const double span = std::max(4.0, cfg.search_frac * r * px_per_m);
  const int half = int(std::ceil(2 * span));  // samples every half pixel, either way
  std::vector<signed char> in(std::size_t(2 * half + 1));
  for (int j = -half; j <= half; ++j) {
    const cv::Point2d q = *p0 + 0.5 * j * dir;
    const int iu = round_px(q.x), iv = round_px(q.y);
    if (!vw.inside(iu, iv)) return std::nullopt;  // the outline may lie off the image
    in[std::size_t(j + half)] = vw.mask.at<uchar>(iv, iu) != 0;
  }
  auto at = [&](int j) { return j < -half || j > half ? -1 : int(in[std::size_t(j + half)]); };
  std::optional<int> best;
  for (int j = -half; j < half; ++j) {
    if (at(j) != 1 || at(j + 1) != 0) continue;
    bool clean = true;
    for (int k = 1; k <= 3 && clean; ++k) clean = at(j - k) == 1 && at(j + 1 + k) == 0;
    if (clean && (!best || std::abs(2 * j + 1) < std::abs(2 * *best + 1))) best = j;
  }
  if (!best) return std::nullopt;
  const cv::Point2d edge = *p0 + 0.5 * (*best + 0.5) * dir;
  // Across the boundary, depth decides: from the last depth inside it to the first beyond, a limb steps
  // away (farther by more than a surface at 68 degrees to the line of sight rises, 2.5 pixel footprints per
  // pixel), or shows no depth beyond at all. Nearer beyond: something hides the cylinder (an occluding
  // edge); no step: the surface goes on out of the mask (a shaded part the colour test missed, a lid's rim).
  const double footprint = vw.depth_of(p) / vw.cam.fx;
  cv::Point2d q_in;
  auto depth_along = [&](int from, int to, int step, int& at) -> double {
    for (int k = from; k != to; k += step) {
      const cv::Point2d q = edge + (k - 0.5) * dir;  // pixel centres either side of the edge
      const int iu = round_px(q.x), iv = round_px(q.y);
      if (!vw.inside(iu, iv)) return 0;
      const float z = vw.depth.at<float>(iv, iu);
      if (std::isfinite(z) && z > 0) return at = std::abs(k), q_in = cv::Point2d(iu, iv), double(z);
    }
    return 0;
  };
  const int reach = int(span) + 6;
  int k_in = 0, k_out = 0;
  // The boundary is this cylinder's only when the depth just inside it lies on the cylinder (within a
  // quarter radius: the fit's radius may be that far off), not on another object of its colour whose
  // outline happens to lie near (the lid of a can in front).
  const double z_in = depth_along(0, -reach, -1, k_in);
  if (z_in <= 0) return std::nullopt;
  const Eigen::Vector3d p_in = vw.T * pixel_to_camera(q_in.x, q_in.y, z_in, vw.cam), w = p_in - c;
  if (std::abs((w - w.dot(a) * a).norm() - r) > cfg.point_tolerance_m + 0.25 * r) return std::nullopt;
  const double z_out = depth_along(1, reach, 1, k_out);
  if (z_out == 0) return edge;
  if (z_out - z_in > cfg.point_tolerance_m + 2.5 * footprint * (k_in + k_out)) return edge;
  return std::nullopt;
}

// The median (of an even count, the mean of the two middle values: of two limbs on a side, not the larger);
// 0 when empty.
double median(std::vector<double> v) {
  return v.empty() ? 0 : median_of(v);
}

}  // namespace

Cylinder refine_with_outline(const Cylinder& cylinder, const cv::Mat& mask, const cv::Mat& depth,
                             const Camera& cam, const Eigen::Isometry3d& T_world_camera,
                             const OutlineConfig& cfg, OutlineReport* report) {
  OutlineReport local;
  OutlineReport& rep = report ? *report : local;
  rep = {};
  rep.radius_in_m = cylinder.radius_m;
  if (!cylinder.valid) return cylinder;
  require_mask_and_depth(mask, depth, "outline_fit");
  const View vw{mask, depth, cam, T_world_camera, T_world_camera.inverse()};
  const Eigen::Vector3d a = cylinder.axis.normalized(), origin = cylinder.center;
  const Eigen::Vector3d u1 = a.unitOrthogonal(), u2 = a.cross(u1);
  const Eigen::Vector3d eye = T_world_camera.translation();
  auto flat = [&](const Eigen::Vector3d& v) { return Eigen::Vector2d(v.dot(u1), v.dot(u2)); };
  const double half_len = 0.5 * cylinder.length_m;
  Eigen::Vector3d x(0, 0, cylinder.radius_m);  // axis point (in u1, u2) and radius
  auto axis_point = [&](const Eigen::Vector3d& m) { return origin + m.x() * u1 + m.y() * u2; };

  std::vector<Eigen::Vector2d> pts;
  std::vector<Limb> limbs;
  // The depth points' gate: 3 x the fit's residual sigma (its rms at first), within [2 mm, tolerance]:
  // what touches the cylinder (a ball, a box) has points near its surface too, and a wide gate lets them
  // pull it out round after round.
  const auto gate_of = [&](double sigma) {
    return std::clamp(3 * sigma, std::min(0.002, cfg.point_tolerance_m), cfg.point_tolerance_m);
  };
  double gate = cylinder.rms_m > 0 ? gate_of(cylinder.rms_m) : cfg.point_tolerance_m;
  // The depth points the rounds choose from, once: the mask's pixels (every stride_px) inside the fit's
  // projected box (grown by half a radius: the fit may move that far; each round keeps those inside its
  // own), within the fitted length less end_trim_m at either end, in the plane across the axis. The axis
  // point moves only across the axis, so a point's axial position does not change.
  // The image box of the solid of radius r around the axis through c, over the fitted length.
  auto image_box = [&](const Eigen::Vector3d& c, double r) {
    return solid_image_box(c, a, half_len, r, vw.T_inv, cam);
  };
  struct Candidate {
    Eigen::Vector2d q;
    int u, v;
  };
  std::vector<Candidate> candidates;
  {
    const ImageBox b = image_box(origin, 1.5 * cylinder.radius_m);
    const int u_lo = std::max(0, int(b.u_min) - 2), v_lo = std::max(0, int(b.v_min) - 2);
    const int u_hi = std::min(mask.cols - 1, int(b.u_max) + 2),
              v_hi = std::min(mask.rows - 1, int(b.v_max) + 2);
    const int stride = std::max(1, cfg.stride_px);
    const double t_max = half_len - cfg.end_trim_m;
    const Eigen::Matrix3d R = T_world_camera.linear();
    const Eigen::Vector3d t0 = T_world_camera.translation() - origin;
    for (int v = v_lo; v <= v_hi; v += stride) {
      const uchar* mr = mask.ptr<uchar>(v);
      const float* zr = depth.ptr<float>(v);
      for (int u = u_lo; u <= u_hi; u += stride) {
        if (!mr[u] || !std::isfinite(zr[u]) || zr[u] <= 0) continue;
        const Eigen::Vector3d q = R * pixel_to_camera(u, v, zr[u], cam) + t0;
        if (std::abs(q.dot(a)) > t_max) continue;
        candidates.push_back({flat(q), u, v});
      }
    }
  }
  // The limbs and the depth points around model m.
  auto gather = [&](const Eigen::Vector3d& m) {
    const Eigen::Vector3d c = axis_point(m);
    const double r = m.z();
    limbs.clear();
    const int n_st = std::max(1, cfg.stations);
    for (int k = 0; k < n_st; ++k) {
      const double f = n_st == 1 ? 0.0 : -0.35 + 0.7 * k / (n_st - 1);
      const Eigen::Vector3d ck = c + f * cylinder.length_m * a;
      Eigen::Vector3d w = eye - ck;
      w -= w.dot(a) * a;
      const double d = w.norm();
      if (d <= 1.05 * r) continue;  // the camera at the surface: no limb
      const Eigen::Vector3d e1 = w / d, e2 = a.cross(e1);
      const double phi = std::acos(r / d);
      for (int side : {-1, 1}) {
        const Eigen::Vector3d n = std::cos(phi) * e1 + side * std::sin(phi) * e2;
        const auto edge = find_limb(vw, ck, a, ck + r * n, n, r, cfg);
        if (!edge) continue;
        const Eigen::Vector3d ray = vw.ray(edge->x, edge->y);
        Eigen::Vector2d d2 = flat(ray);
        if (d2.norm() < 0.3) continue;  // a line of sight nearly along the axis
        const double m_per_px = vw.depth_of(ck + r * n) / cam.fx;
        limbs.push_back({flat(eye - origin), d2.normalized(), cfg.pixel_sigma_px * m_per_px, m_per_px, side});
      }
    }
    // Depth points: those near the surface, inside the fit's projected box (not a neighbour's).
    pts.clear();
    const ImageBox b = image_box(c, r);
    for (const Candidate& p : candidates)
      if (p.u >= b.u_min - 2 && p.u <= b.u_max + 2 && p.v >= b.v_min - 2 && p.v <= b.v_max + 2 &&
          std::abs((p.q - m.head<2>()).norm() - r) <= gate)
        pts.push_back(p.q);
  };
  // Signed distance of a limb's line from the axis point, and its derivative by the axis point.
  auto limb_distance = [](const Limb& l, const Eigen::Vector3d& m, Eigen::Vector2d* grad) {
    const Eigen::Vector2d nrm(-l.d.y(), l.d.x());
    const double s = nrm.dot(m.head<2>() - l.o);
    if (grad) *grad = (s >= 0 ? 1.0 : -1.0) * nrm;
    return std::abs(s);
  };
  auto limb_px = [&](const Eigen::Vector3d& m) {
    std::vector<double> e;
    for (const Limb& l : limbs) e.push_back(std::abs(limb_distance(l, m, nullptr) - m.z()) / l.m_per_px);
    return median(e);
  };
  double sigma_r = cylinder.radius_sigma_m;
  for (int round = 0; round < std::max(1, cfg.rounds); ++round) {
    gather(x);
    rep.limbs = int(limbs.size());
    rep.points = int(pts.size());
    if (round == 0) rep.limb_px_in = limb_px(x);
    if (int(limbs.size()) < cfg.min_limbs || pts.size() < 5) break;
    std::vector<double> res;
    for (const auto& p : pts) res.push_back(std::abs((p - x.head<2>()).norm() - x.z()));
    const double sigma_p = std::max(5e-4, 1.4826 * median(res));
    // Points: Huber (k = 1.5 sigma), so that the few near the surface that are not on it weigh less.
    constexpr double kHuber = 1.5;
    auto huber = [](double e) {
      return std::abs(e) <= kHuber ? e * e : 2 * kHuber * std::abs(e) - kHuber * kHuber;
    };
    auto cost = [&](const Eigen::Vector3d& m) {
      double c = 0;
      for (const auto& p : pts) c += huber(((p - m.head<2>()).norm() - m.z()) / sigma_p);
      for (const Limb& l : limbs) c += std::pow((limb_distance(l, m, nullptr) - m.z()) / l.sigma_m, 2);
      return c;
    };
    double cur = cost(x);
    Eigen::Matrix3d H;
    for (int it = 0; it < 20; ++it) {
      H.setZero();
      Eigen::Vector3d g = Eigen::Vector3d::Zero();
      for (const auto& p : pts) {
        const Eigen::Vector2d v = p - x.head<2>();
        const double dist = std::max(1e-9, v.norm());
        const Eigen::Vector3d J(-v.x() / dist, -v.y() / dist, -1);
        const double e = std::abs(dist - x.z()) / sigma_p;
        const double w = (e <= kHuber ? 1 : kHuber / e) / (sigma_p * sigma_p);
        H += w * J * J.transpose();
        g += w * J * (dist - x.z());
      }
      for (const Limb& l : limbs) {
        Eigen::Vector2d grad;
        const double dist = limb_distance(l, x, &grad);
        const Eigen::Vector3d J(grad.x(), grad.y(), -1);
        const double w = 1 / (l.sigma_m * l.sigma_m);
        H += w * J * J.transpose();
        g += w * J * (dist - x.z());
      }
      const Eigen::Vector3d delta = -H.ldlt().solve(g);
      // Converged when the full step moves the axis point and the radius less than 0.1 um together.
      if (!delta.allFinite() || delta.norm() < 1e-7) break;
      bool improved = false;
      for (double step = 1; step > 0.01 && !improved; step *= 0.5) {
        const Eigen::Vector3d trial = x + step * delta;
        const double c = cost(trial);
        if (c <= cur) x = trial, cur = c, improved = true;
      }
      if (!improved) break;
    }
    gate = gate_of(sigma_p);
    const Eigen::Matrix3d cov = H.inverse();
    if (cov.allFinite() && cov(2, 2) > 0) sigma_r = std::sqrt(cov(2, 2));
  }
  if (int(limbs.size()) < cfg.min_limbs || pts.size() < 5) return cylinder;
  rep.limb_px_out = limb_px(x);
  // How far the limbs sit out (+) or in (-) of the joint fit, in a way that an offset between the colour
  // and the depth image does not move: the median signed offset of each side seen, averaged over the
  // sides (an image offset moves one side out and the other in by as much; real RGB-D cameras register
  // their images to 1-3 px).
  std::vector<double> side_px[2];
  for (const Limb& l : limbs)
    side_px[l.side > 0].push_back((limb_distance(l, x, nullptr) - x.z()) / l.m_per_px);
  int sides = 0;
  for (const auto& v : side_px)
    if (!v.empty()) rep.disagreement_px += median(v), ++sides;
  rep.disagreement_px /= std::max(1, sides);
  Cylinder out = cylinder;
  char buf[260];
  if (std::abs(rep.disagreement_px) > cfg.max_limb_px || x.z() <= 0) {
    out.valid = false;
    std::snprintf(buf, sizeof buf,
                  "the colour outline and the depth disagree: %d limbs on %d side%s sit %.1f px %s the best "
                  "cylinder through both (median per side) > max_limb_px %.1f (radius %.1f mm from depth "
                  "alone)",
                  rep.limbs, sides, sides > 1 ? "s" : "", std::abs(rep.disagreement_px),
                  rep.disagreement_px > 0 ? "outside" : "inside", cfg.max_limb_px, 1e3 * cylinder.radius_m);
    out.reason = buf;
    return out;
  }
  out.center = axis_point(x);
  out.radius_m = x.z();
  out.radius_sigma_m = sigma_r;
  return out;
}

}  // namespace gf::geometry
