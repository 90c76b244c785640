#include "graspflow/stages/geometry/depth_grow.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Model {
  Eigen::Vector3d c, a;  // a point on the axis, the unit direction
  double r;
};

// The axial position of `p` and its radial residual (distance from the axis less the radius).
struct OnAxis {
  double t, e;
  Eigen::Vector3d out;  // unit radial direction
};
// Inline: called per depth pixel and per wall point each step, and a call costs as much as its body.
[[gnu::always_inline]] inline OnAxis on_axis(const Model& m, const Eigen::Vector3d& p) {
  const Eigen::Vector3d w = p - m.c;
  const double t = w.dot(m.a);
  const Eigen::Vector3d across = w - t * m.a;
  const double d = across.norm();
  return {t, d - m.r, d > 0 ? Eigen::Vector3d(across / d) : Eigen::Vector3d(m.a.unitOrthogonal())};
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Gauss-Newton with Huber weights on the radial residuals of `pts`, in the axis direction (2), the axis
// point across it (2) and the radius; relinearized about the current axis each step.
Model refit(Model m, const std::vector<Eigen::Vector3d>& pts, double sigma) {
  constexpr double kHuber = 1.5;
  for (int it = 0; it < 15; ++it) {
    const Eigen::Vector3d u1 = m.a.unitOrthogonal(), u2 = m.a.cross(u1);
    // H = sum w J J^T over J = -(o1, o2, t o1, t o2, 1), g = sum w e J; by hand, upper triangle (the
    // signs cancel in H): Eigen's rank update of a 5x5 per point costs more than the rest of the step.
    double h[5][5] = {}, gs[5] = {};
    for (const auto& p : pts) {
      const OnAxis q = on_axis(m, p);
      // d(e)/d(point shift along u) = -out.u; d(e)/d(axis tilt towards u, about c) = -t out.u.
      const double o1 = q.out.dot(u1), o2 = q.out.dot(u2);
      const double s = std::abs(q.e) / sigma;
      const double w = s <= kHuber ? 1 : kHuber / s;
      const double j[5] = {o1, o2, q.t * o1, q.t * o2, 1};
      for (int r = 0; r < 5; ++r) {
        const double wj = w * j[r];
        for (int c = r; c < 5; ++c) h[r][c] += wj * j[c];
        gs[r] -= wj * q.e;
      }
    }
    Eigen::Matrix<double, 5, 5> H;
    Eigen::Matrix<double, 5, 1> g;
    for (int r = 0; r < 5; ++r) {
      g(r) = gs[r];
      for (int c = r; c < 5; ++c) H(r, c) = H(c, r) = h[r][c];
    }
    const Eigen::Matrix<double, 5, 1> d = -H.ldlt().solve(g);
    if (!d.allFinite()) break;
    m.c += d(0) * u1 + d(1) * u2;
    m.a = (m.a + d(2) * u1 + d(3) * u2).normalized();
    m.r += d(4);
    // Converged when the step moves the axis point and the radius less than 1 um, the axis less than 1e-5.
    if (d.head<2>().norm() + std::abs(d(4)) < 1e-6 && d.segment<2>(2).norm() < 1e-5) break;
  }
  return m;
}

Cylinder grow(const Cylinder& cylinder, const cv::Mat& depth, const Camera& cam,
              const Eigen::Isometry3d& T_world_camera, const GrowConfig& cfg, GrowReport& rep) {
  if (!cylinder.valid) {
    rep.unchanged = "the input is not valid";
    return cylinder;
  }
  require_type(depth, CV_32FC1, "depth_grow: depth");
  const Model in{cylinder.center, cylinder.axis.normalized(), cylinder.radius_m};
  const double half = 0.5 * cylinder.length_m;
  const int rounds = std::max(1, cfg.rounds);
  // The image box of the solid at its longest (every round's reach).
  const double reach_all = rounds * cfg.reach_m, r_box = in.r + cfg.gate_m;
  const ImageBox ib = solid_image_box(in.c, in.a, half + reach_all, r_box, T_world_camera.inverse(), cam);
  const cv::Rect box = cv::Rect(cv::Point(int(std::floor(ib.u_min)), int(std::floor(ib.v_min))),
                                cv::Point(int(std::ceil(ib.u_max)) + 1, int(std::ceil(ib.v_max)) + 1)) &
                       cv::Rect(0, 0, depth.cols, depth.rows);
  if (box.area() <= 0) {
    rep.unchanged = "the cylinder lies off the image";
    return cylinder;
  }
  // The depth points of the box within the longest reach along the axis, once; a point's normal is
  // estimated the first time it lies near enough to the surface to need one.
  struct Pixel {
    Eigen::Vector3d p, n;
    int u, v;
    signed char has_normal;  // -1 not yet estimated, 0 none, 1 n holds it
  };
  std::vector<Pixel> px;
  const double t_max = half + reach_all, tan_turn = std::tan(cfg.max_turn_deg * kPi / 180);
  const int stride = std::max(1, cfg.stride_px);
  const int u0 = (box.x + stride - 1) / stride * stride, v0 = (box.y + stride - 1) / stride * stride;
  for (int v = v0; v < box.y + box.height; v += stride) {
    const float* zr = depth.ptr<float>(v);
    for (int u = u0; u < box.x + box.width; u += stride) {
      if (!(std::isfinite(zr[u]) && zr[u] > 0)) continue;
      const Eigen::Vector3d p = T_world_camera * pixel_to_camera(u, v, zr[u], cam);
      const OnAxis q = on_axis(in, p);
      // Near enough to the surface for an axis turned by up to max_turn_deg about the centre.
      if (std::abs(q.t) <= t_max &&
          std::abs(q.e) <= cfg.gate_m + std::max(0.25 * in.r, tan_turn * std::abs(q.t)))
        px.push_back({p, Eigen::Vector3d::Zero(), u, v, -1});
    }
  }
  NormalConfig nc;
  nc.normal_step_m = cfg.normal_step_m;
  const Eigen::Matrix3d R = T_world_camera.linear();
  auto normal_of = [&](Pixel& q) -> const Eigen::Vector3d* {
    if (q.has_normal < 0) {
      Eigen::Vector3f n;
      q.has_normal = depth_normal(depth, cam, q.u, q.v, nc, n) ? 1 : 0;
      if (q.has_normal) q.n = R * n.cast<double>();
    }
    return q.has_normal ? &q.n : nullptr;
  };

  const double cos_normal = std::cos(cfg.normal_angle_deg * kPi / 180);
  Model m = in;
  double lo = -half, hi = half, gate = cfg.gate_m;
  std::vector<Eigen::Vector3d> wall;
  std::vector<double> ts, res;
  std::vector<std::size_t> taken, taken_before;
  for (int round = 0; round < rounds; ++round) {
    wall.clear();
    taken.clear();
    for (std::size_t k = 0; k < px.size(); ++k) {
      const OnAxis q = on_axis(m, px[k].p);
      if (q.t < lo - cfg.reach_m || q.t > hi + cfg.reach_m || std::abs(q.e) > gate) continue;
      const Eigen::Vector3d* n = normal_of(px[k]);
      if (!n || n->dot(q.out) < cos_normal) continue;
      wall.push_back(px[k].p);
      taken.push_back(k);
    }
    rep.points = int(wall.size());
    if (int(wall.size()) < cfg.min_points) break;
    if (round > 0 && taken == taken_before) break;  // the same wall: the fit is the last round's
    std::swap(taken, taken_before);
    res.clear();
    for (const auto& p : wall) res.push_back(std::abs(on_axis(m, p).e));
    const double sigma = std::max(5e-4, 1.4826 * median_of(res));
    const Model next = refit(m, wall, sigma);
    // Where the input's band lies on the new axis, and how far the wall goes on from it without a gap.
    const double band_lo = (in.c - half * in.a - next.c).dot(next.a),
                 band_hi = (in.c + half * in.a - next.c).dot(next.a);
    ts.clear();
    for (const auto& p : wall) {
      const OnAxis q = on_axis(next, p);
      if (std::abs(q.e) <= gate) ts.push_back(q.t);
    }
    std::sort(ts.begin(), ts.end());
    double new_lo = std::min(band_lo, band_hi), new_hi = std::max(band_lo, band_hi);
    // Below the band: from the first point at or above its lower end, down while no gap opens.
    std::size_t i = std::size_t(std::lower_bound(ts.begin(), ts.end(), new_lo) - ts.begin());
    if (i < ts.size())
      for (; i > 0 && ts[i] - ts[i - 1] <= cfg.max_gap_m; --i) new_lo = std::min(new_lo, ts[i - 1]);
    // Above: from the last point at or below its upper end, up likewise.
    std::size_t j = std::size_t(std::upper_bound(ts.begin(), ts.end(), new_hi) - ts.begin());
    if (j > 0)
      for (; j < ts.size() && ts[j] - ts[j - 1] <= cfg.max_gap_m; ++j) new_hi = std::max(new_hi, ts[j]);
    m = next, lo = new_lo, hi = new_hi;
    gate = std::clamp(3 * sigma, std::min(0.002, cfg.gate_m), cfg.gate_m);
  }
  if (rep.points < cfg.min_points) {
    char buf[120];
    std::snprintf(buf, sizeof buf, "%d points on its wall < min_points %d", rep.points, cfg.min_points);
    rep.unchanged = buf;
    return cylinder;
  }
  rep.turn_deg = std::acos(std::min(1.0, std::abs(m.a.dot(in.a)))) * 180 / kPi;
  if (rep.turn_deg > cfg.max_turn_deg || std::abs(m.r - in.r) > cfg.max_radius_change * in.r) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the refit turns the axis %.1f deg and makes the radius %.1f mm (from %.1f)", rep.turn_deg,
                  1e3 * m.r, 1e3 * in.r);
    rep.unchanged = buf;
    return cylinder;
  }
  // The axis and the radius are the wall's; the band stays the colour's (the part of the object the
  // caller found, which later stages measure: outline_fit's limbs are sought in the colour mask over it).
  Cylinder out = cylinder;
  out.axis = m.a;
  out.center = m.c + (in.c - m.c).dot(m.a) * m.a;
  out.radius_m = m.r;
  out.yaw_deg = axis_yaw_deg(m.a);
  rep.wall_length_m = hi - lo;
  int n = 0;
  double ss = 0;
  for (const auto& p : wall) {
    const OnAxis q = on_axis(m, p);
    if (std::abs(q.e) > gate || q.t < lo || q.t > hi) continue;  // on the wall, within its length
    ++n, ss += q.e * q.e;
  }
  out.inliers = n;
  out.rms_m = n ? std::sqrt(ss / n) : cylinder.rms_m;
  return out;
}

}  // namespace

Cylinder grow_on_depth(const Cylinder& cylinder, const cv::Mat& depth, const Camera& cam,
                       const Eigen::Isometry3d& T_world_camera, const GrowConfig& cfg, GrowReport* report) {
  GrowReport local;
  GrowReport& rep = report ? *report : local;
  rep = {};
  Cylinder out = grow(cylinder, depth, cam, T_world_camera, cfg, rep);
  // A band too short to tell from a sphere, which a sphere explains as well (Cylinder::sphere_band_m): a
  // can's wall goes on in depth past its colour; a ball's surface curls away from the band.
  if (out.valid && cylinder.sphere_band_m > 0 &&
      (!rep.unchanged.empty() || rep.wall_length_m < cylinder.sphere_band_m)) {
    char wall[64];
    std::snprintf(wall, sizeof wall, "its wall in depth goes on only %.1f mm", 1e3 * rep.wall_length_m);
    const std::string why = rep.unchanged.empty()
                                ? std::string(wall)
                                : "no wall in depth goes on past it (" + rep.unchanged + ")";
    char buf[320];
    std::snprintf(
        buf, sizeof buf,
        "a band %.1f mm long that a sphere explains as well (a sphere holds up to %.1f mm of it), and "
        "%s: a ball's cap, not a cylinder",
        1e3 * cylinder.length_m, 1e3 * cylinder.sphere_band_m, why.c_str());
    out = cylinder;
    out.valid = false;
    out.reason = buf;
  }
  return out;
}

}  // namespace gf::geometry
