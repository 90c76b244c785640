#include "graspflow/stages/geometry/cylinder_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "graspflow/stages/geometry/plane_fit.hpp"
#include "msac.hpp"
#include "rng.hpp"

namespace gf::geometry {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Model {
  Eigen::Vector3d c;  // a point on the axis
  Eigen::Vector3d a;  // unit direction
  double r = 0;
};

// Any unit vector perpendicular to a unit vector.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& a) {
  const Eigen::Vector3d t = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return a.cross(t).normalized();
}

struct Tester {
  double thr, cos_angle;
  // Radial residual and whether the point is an inlier.
  bool test(const Model& m, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double& res) const {
    double t;
    return test(m, p, n, res, t);
  }
  // ... and the axial position t of the point.
  bool test(const Model& m, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double& res,
            double& t) const {
    const Eigen::Vector3d q = p - m.c;
    t = q.dot(m.a);
    const Eigen::Vector3d d = q - t * m.a;
    const double dist = d.norm();
    res = dist - m.r;
    // Unsigned: a real mug's inside, seen through its opening, is part of what PCL's reference fits
    // (radius 38.8-39.6 mm); the signed test (outer surface only) moved it to 41.3 mm.
    return std::abs(res) <= thr && std::abs(n.dot(d)) >= cos_angle * dist;
  }
};

// The scored sample, one array per coordinate of its points and normals, padded to an even count (the
// pad's weight is 0), so that hypotheses are scored two points at a time (GCC's and Clang's vector
// extension: SSE2 on x86-64, NEON on arm64). The same test as Tester's; per point the same arithmetic, in
// two lanes whose sums are added at the end.
using Pair = double __attribute__((vector_size(16)));
using PairMask = long long __attribute__((vector_size(16)));

struct SoaSample {
  std::vector<Pair> px, py, pz, nx, ny, nz, w;
  SoaSample(const std::vector<Eigen::Vector3d>& P, const std::vector<Eigen::Vector3d>& N,
            const std::vector<std::size_t>& idx) {
    const std::size_t pairs = (idx.size() + 1) / 2;
    for (auto* v : {&px, &py, &pz, &nx, &ny, &nz, &w}) v->resize(pairs);
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const Eigen::Vector3d &p = P[idx[i]], &n = N[idx[i]];
      const std::size_t k = i / 2, l = i % 2;
      px[k][l] = p.x(), py[k][l] = p.y(), pz[k][l] = p.z();
      nx[k][l] = n.x(), ny[k][l] = n.y(), nz[k][l] = n.z();
      w[k][l] = 1;
    }
    if (idx.size() % 2) {  // the pad: the last point again, weight 0
      const std::size_t k = pairs - 1;
      px[k][1] = px[k][0], py[k][1] = py[k][0], pz[k][1] = pz[k][0];
      nx[k][1] = nx[k][0], ny[k][1] = ny[k][0], nz[k][1] = nz[k][0];
      w[k][1] = 0;
    }
  }

  // detail::msac_score over the sample with Tester{thr, cos_angle}: stops once the cost reaches `bound`.
  detail::MsacScore score(const Model& m, double thr, double cos_angle, double bound) const {
    const double cx = m.c.x(), cy = m.c.y(), cz = m.c.z(), ax = m.a.x(), ay = m.a.y(), az = m.a.z();
    const double thr2 = thr * thr;
    Pair cost{}, inl{};
    const std::size_t n = px.size();
    for (std::size_t k = 0; k < n;) {
      for (const std::size_t end = std::min(n, k + 8); k < end; ++k) {
        const Pair qx = px[k] - cx, qy = py[k] - cy, qz = pz[k] - cz;
        const Pair t = qx * ax + qy * ay + qz * az;
        const Pair dx = qx - t * ax, dy = qy - t * ay, dz = qz - t * az;
        const Pair d2 = dx * dx + dy * dy + dz * dz;
        const Pair dist{std::sqrt(d2[0]), std::sqrt(d2[1])};
        const Pair res = dist - m.r, nd = nx[k] * dx + ny[k] * dy + nz[k] * dz;
        const PairMask in =
            (res <= thr) & (res >= -thr) & ((nd >= cos_angle * dist) | (-nd >= cos_angle * dist));
        cost += w[k] * (in ? res * res : Pair{thr2, thr2});
        inl += in ? w[k] : Pair{};
      }
      if (cost[0] + cost[1] >= bound) break;
    }
    return {cost[0] + cost[1], int(inl[0] + inl[1])};
  }
};

// Sphere hypothesis (centre, radius) from two points with normals: the normal lines meet (within `thr`)
// behind both points at the centre. False when degenerate.
bool sphere_from_two(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1, const Eigen::Vector3d& p2,
                     const Eigen::Vector3d& n2, double thr, Eigen::Vector3d& c, double& r) {
  // p1 - t n1 ~ p2 - s n2: least squares in (t, s).
  const double b = n1.dot(n2);
  const double den = 1 - b * b;
  if (den < 0.01) return false;  // normals nearly parallel
  const Eigen::Vector3d w = p1 - p2;
  const double d = n1.dot(w), e = n2.dot(w);
  const double t = (d - b * e) / den, s = (b * d - e) / den;
  const Eigen::Vector3d c1 = p1 - t * n1, c2 = p2 - s * n2;
  if (t <= 0 || s <= 0 || (c1 - c2).norm() > thr || std::abs(t - s) > 2 * thr) return false;
  c = 0.5 * (c1 + c2);
  r = 0.5 * (t + s);
  return true;
}

// The most sample points a sphere with a radius in [rmin, rmax] explains (same inlier test as the
// cylinder's, radial from the centre), over `iterations` hypotheses.
int best_sphere_inliers(const std::vector<Eigen::Vector3d>& P, const std::vector<Eigen::Vector3d>& N,
                        const std::vector<std::size_t>& sample, double thr, double cos_angle, double rmin,
                        double rmax, int iterations, Rng& rng) {
  int best = 0;
  for (int it = 0; it < iterations; ++it) {
    const std::size_t i = sample[rng.below(sample.size())], j = sample[rng.below(sample.size())];
    Eigen::Vector3d c;
    double r;
    if (i == j || !sphere_from_two(P[i], N[i], P[j], N[j], thr, c, r) || r < rmin || r > rmax) continue;
    int n = 0;
    for (std::size_t k : sample) {
      const Eigen::Vector3d d = P[k] - c;
      const double dist = d.norm();
      n += std::abs(dist - r) <= thr && N[k].dot(d) >= cos_angle * dist;
    }
    best = std::max(best, n);
  }
  return best;
}

// Axis point and radius from two points with normals, given the axis direction. False when degenerate.
bool circle_from_two(const Eigen::Vector3d& a, const Eigen::Vector3d& p1, const Eigen::Vector3d& n1,
                     const Eigen::Vector3d& p2, const Eigen::Vector3d& n2, double max_mismatch, Model& m) {
  const Eigen::Vector3d e1 = perpendicular(a), e2 = a.cross(e1);
  const Eigen::Vector2d q1(p1.dot(e1), p1.dot(e2)), q2(p2.dot(e1), p2.dot(e2));
  Eigen::Vector2d m1(n1.dot(e1), n1.dot(e2)), m2(n2.dot(e1), n2.dot(e2));
  if (m1.norm() < 0.5 || m2.norm() < 0.5) return false;  // normals far from perpendicular to the axis
  m1.normalize();
  m2.normalize();
  // q1 + t m1 = q2 + s m2
  const double det = m1.x() * (-m2.y()) - m1.y() * (-m2.x());
  if (std::abs(det) < 0.05) return false;
  const Eigen::Vector2d b = q2 - q1;
  const double t = (b.x() * (-m2.y()) - b.y() * (-m2.x())) / det;
  const double s = (m1.x() * b.y() - m1.y() * b.x()) / det;
  // Normals point out of the surface (towards the camera): the axis lies behind both points.
  if (t >= 0 || s >= 0 || std::abs(t - s) > max_mismatch) return false;
  const Eigen::Vector2d c2 = q1 + t * m1;
  m.a = a;
  m.c = c2.x() * e1 + c2.y() * e2;
  m.r = -0.5 * (t + s);
  return true;
}

// The cost (sum of squared radial residuals) of `pts` under a model and, in the same pass, the Gauss-Newton
// normal equations there in (x, y, alpha, beta, r): the axis point moves along e1, e2, the direction tilts
// towards e1, e2 (beta is not a parameter when constrained). The frame (e1, e2) is the one refine() uses at
// that model, so an accepted line-search step already holds the next iteration's equations.
struct Normal5 {
  double cost = 0;
  Eigen::Matrix<double, 5, 5> H;
  Eigen::Matrix<double, 5, 1> g;
};

Normal5 normal_equations(const std::vector<Eigen::Vector3d>& pts, const Model& m, const Eigen::Vector3d& e1,
                         const Eigen::Vector3d& e2, bool constrained) {
  // J = (-u1, -u2, -qa u1, -qa u2, -1) with (u1, u2) the unit radial direction in (e1, e2) and qa the axial
  // position; H = sum J J^T (upper triangle, by hand: the compiler keeps it in registers), g = sum J res.
  const double cx = m.c.x(), cy = m.c.y(), cz = m.c.z();
  const double ax = m.a.x(), ay = m.a.y(), az = m.a.z();
  const double bx = e1.x(), by = e1.y(), bz = e1.z(), dx = e2.x(), dy = e2.y(), dz = e2.z();
  Pair h00{}, h01{}, h02{}, h03{}, h11{}, h12{}, h13{}, h22{}, h23{}, h33{};
  Pair s0{}, s1{}, s2{}, s3{};  // the r column: J_i J_r = -J_i
  Pair g0{}, g1{}, g2{}, g3{}, g4{}, cost{}, used{};
  // (e1, e2, a) is orthonormal: the radial offset of q is x e1 + y e2, its length hypot(x, y). `w` is 1 per
  // point that counts (0 pads an odd count), `wj` also 0 on the axis where the direction is undefined.
  auto add = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& p2, Pair w) {
    const Pair qx = Pair{p.x(), p2.x()} - cx, qy = Pair{p.y(), p2.y()} - cy, qz = Pair{p.z(), p2.z()} - cz;
    const Pair qa = qx * ax + qy * ay + qz * az;
    const Pair x = qx * bx + qy * by + qz * bz, y = qx * dx + qy * dy + qz * dz;
    const Pair d2 = x * x + y * y;
    const Pair dist{std::sqrt(d2[0]), std::sqrt(d2[1])};
    const Pair res = dist - m.r;
    cost += w * res * res;
    const Pair wj = dist >= 1e-9 ? w : Pair{};
    const Pair inv = wj / (dist >= 1e-9 ? dist : Pair{1, 1}), u1 = x * inv, u2 = y * inv;
    const Pair j2 = qa * u1, j3 = qa * u2;  // the signs of J cancel in H; g and the r column carry them
    h00 += u1 * u1, h01 += u1 * u2, h02 += u1 * j2, h03 += u1 * j3;
    h11 += u2 * u2, h12 += u2 * j2, h13 += u2 * j3;
    h22 += j2 * j2, h23 += j2 * j3, h33 += j3 * j3;
    s0 += u1, s1 += u2, s2 += j2, s3 += j3;
    g0 += u1 * res, g1 += u2 * res, g2 += j2 * res, g3 += j3 * res, g4 += wj * res;
    used += wj;
  };
  const std::size_t n = pts.size();
  for (std::size_t i = 0; i + 1 < n; i += 2) add(pts[i], pts[i + 1], Pair{1, 1});
  if (n % 2) add(pts[n - 1], pts[n - 1], Pair{1, 0});
  auto sum = [](Pair v) { return v[0] + v[1]; };
  Normal5 out;
  out.cost = sum(cost);
  const double k3 = constrained ? 0 : 1;                                         // beta is not a parameter
  out.H << sum(h00), sum(h01), sum(h02), k3 * sum(h03), sum(s0),                 //
      sum(h01), sum(h11), sum(h12), k3 * sum(h13), sum(s1),                      //
      sum(h02), sum(h12), sum(h22), k3 * sum(h23), sum(s2),                      //
      k3 * sum(h03), k3 * sum(h13), k3 * sum(h23), k3 * sum(h33), k3 * sum(s3),  //
      sum(s0), sum(s1), sum(s2), k3 * sum(s3), sum(used);
  out.g << -sum(g0), -sum(g1), -sum(g2), -k3 * sum(g3), -sum(g4);
  return out;
}

// Gauss-Newton on the radial residuals of `pts`. Direction: 2 DOF, or the yaw about `u` only when u != 0.
// Converged when a full step moves the axis point, the direction and the radius (m, rad, m; summed) less
// than `tol`.
// Returns the cost and normal equations at the final model (in its frame).
Normal5 refine(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& u, Model& m, double tol) {
  const bool constrained = u.squaredNorm() > 0;
  auto frame = [&](const Model& mm, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
    if (constrained) {
      e1 = u.cross(mm.a).normalized();  // yaw direction, perpendicular to u and the axis
      e2 = mm.a.cross(e1);
    } else {
      e1 = perpendicular(mm.a);
      e2 = mm.a.cross(e1);
    }
  };
  Eigen::Vector3d e1, e2;
  frame(m, e1, e2);
  Normal5 cur = normal_equations(pts, m, e1, e2, constrained);
  for (int it = 0; it < 15; ++it) {
    Eigen::Matrix<double, 5, 5> H = cur.H;
    if (constrained) H(3, 3) = 1;  // beta is not a parameter
    H.diagonal() *= 1 + 1e-9;
    const Eigen::Matrix<double, 5, 1> delta = -H.ldlt().solve(cur.g);
    if (!delta.allFinite()) break;
    // Converged when even the full step moves the model less than tol (the test below, after a step), or
    // when the decrease it promises (-g.delta for Gauss-Newton) lies within the rounding of the cost's sum:
    // a line search there only compares costs that differ in their last bits.
    const Eigen::Vector3d full_a = (m.a + delta(2) * e1 + (constrained ? 0.0 : delta(3)) * e2).normalized();
    if ((delta(0) * e1 + delta(1) * e2).norm() + (full_a - m.a).norm() + std::abs(delta(4)) < tol ||
        std::abs(cur.g.dot(delta)) < 1e-12 * cur.cost)
      break;
    double step = 1;
    bool improved = false;
    Model trial;
    Eigen::Vector3d t1, t2;
    for (int h = 0; h < 6; ++h, step *= 0.5) {
      trial.c = m.c + step * (delta(0) * e1 + delta(1) * e2);
      trial.a = (m.a + step * (delta(2) * e1 + (constrained ? 0.0 : delta(3)) * e2)).normalized();
      if (constrained) trial.a = (trial.a - trial.a.dot(u) * u).normalized();
      trial.r = m.r + step * delta(4);
      frame(trial, t1, t2);
      Normal5 next = normal_equations(pts, trial, t1, t2, constrained);
      if (next.cost <= cur.cost) {
        improved = true;
        cur = next;
        break;
      }
    }
    if (!improved) break;
    const double change = (trial.c - m.c).norm() + (trial.a - m.a).norm() + std::abs(trial.r - m.r);
    m = trial;
    e1 = t1;
    e2 = t2;
    if (change < tol) break;
  }
  return cur;
}

// The standard error of a refined model's radius from the normal equations there (refine's result):
// sigma^2 (J^T J)^-1, sigma^2 the residuals' variance over n - 5 degrees of freedom (n - 4 when the
// direction is constrained). A narrow arc leaves the radius free to trade against the axis point's depth,
// and (J^T J)^-1 grows with it. Infinite when the equations are singular.
double radius_standard_error(Normal5 ne, std::size_t n, bool constrained) {
  const double dof = double(n) - (constrained ? 4 : 5);
  if (dof <= 0) return std::numeric_limits<double>::infinity();
  if (constrained) ne.H(3, 3) = 1;  // beta is not a parameter
  const Eigen::LDLT<Eigen::Matrix<double, 5, 5>> ldlt(ne.H);
  Eigen::Matrix<double, 5, 1> e = Eigen::Matrix<double, 5, 1>::Zero();
  e(4) = 1;
  const double hrr = ldlt.solve(e)(4);
  if (ldlt.info() != Eigen::Success || !std::isfinite(hrr) || hrr <= 0)
    return std::numeric_limits<double>::infinity();
  return std::sqrt(ne.cost / dof * hrr);
}

// atan2(y, x) within 2.5e-7 rad (1.4e-5 deg) of std::atan2, for angles that only fall into 10-degree bins or
// enter differences of bin means: atan on [0, 1] as t P(t^2), P of degree 6 (a least-squares fit weighted
// towards minimax; the bound is its largest error over 200,001 points of [0, 1]), then the octant.
// 0 at the origin, like std::atan2(0, 0). On top_grasp's lying cylinder the final selection with the arc
// and turn tests took 142 us with std::atan2, 105 us with this.
double fast_atan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (hi == 0) return 0;
  const double t = lo / hi, z = t * t;
  double a =
      t *
      (0.9999961116919965 +
       z * (-0.3331736826067554 +
            z * (0.19807816452786692 +
                 z * (-0.1323334354196588 +
                      z * (0.07962367820823318 + z * (-0.033604214507590144 + z * 0.006811788887050876))))));
  if (ay > ax) a = 0.5 * kPi - a;
  if (x < 0) a = kPi - a;
  return y < 0 ? -a : a;
}

// x - y wrapped into [-pi, pi] for angles x, y in [-pi, pi]: std::remainder(x - y, 2 pi) at the cost of a
// comparison (the argument lies within one turn of the result).
double angle_diff(double x, double y) {
  const double d = x - y;
  return d > kPi ? d - 2 * kPi : d < -kPi ? d + 2 * kPi : d;
}

// Each inlier's position and normal as angles about the axis (radians), both measured from the inliers'
// mean radial direction, so that the angles of the visible arc never wrap. What the turn and two-faces
// tests read; `normal_angle` holds each inlier's normal angle, atan2(n.e2, n.e1) (fast_atan2).
struct ArcAngles {
  std::vector<double> position, normal;
};

ArcAngles arc_angles(const std::vector<Eigen::Vector3d>& P, const std::vector<std::size_t>& inliers,
                     const std::vector<double>& normal_angle, const Eigen::Vector3d& c,
                     const Eigen::Vector3d& a, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t k : inliers) {
    const Eigen::Vector3d q = P[k] - c;
    mean += (q - q.dot(a) * a).normalized();
  }
  const double ref = std::atan2(mean.dot(e2), mean.dot(e1));
  ArcAngles out;
  out.position.resize(inliers.size());
  out.normal.resize(inliers.size());
  for (std::size_t i = 0; i < inliers.size(); ++i) {
    const Eigen::Vector3d q = P[inliers[i]] - c;
    out.position[i] = angle_diff(fast_atan2(q.dot(e2), q.dot(e1)), ref);
    out.normal[i] = angle_diff(normal_angle[i], ref);
  }
  return out;
}

// How fast the inlier normals turn around the axis per unit turn of their positions: 1 on a cylinder (the
// normal is radial), 0 on a flat face (one normal across the face). Positions are binned by angle (10 deg,
// from the mean radial direction); per bin the mean of (normal angle - position angle); the rate is 1 + the
// median slope of that mean between adjacent bins holding >= 5 points and 1% of the inliers, so the noise
// of single normals averages out and the blended normals at the silhouettes weigh one bin each. 0 when
// fewer than three slopes exist: points spanning less than 40 degrees around the axis show no turn (a
// narrow strip of a flat face with noisy normals).
double normal_turn_rate(const ArcAngles& arc) {
  double sum[36] = {0};
  int cnt[36] = {0};
  for (std::size_t i = 0; i < arc.position.size(); ++i) {
    const double fp = arc.position[i];
    const int b = std::clamp(int((fp * 180 / kPi + 180) / 10), 0, 35);
    sum[b] += angle_diff(arc.normal[i], fp) * 180 / kPi;
    ++cnt[b];
  }
  const int need = std::max(5, int(0.01 * double(arc.position.size())));
  std::vector<double> slopes;
  for (int b = 0; b + 1 < 36; ++b)
    if (cnt[b] >= need && cnt[b + 1] >= need)
      slopes.push_back((sum[b + 1] / cnt[b + 1] - sum[b] / cnt[b]) / 10);
  if (slopes.size() < 3) return 0;
  const auto mid = slopes.begin() + std::ptrdiff_t(slopes.size() / 2);
  std::nth_element(slopes.begin(), mid, slopes.end());
  return 1 + *mid;
}

// Two flat faces meeting at an edge, as a model of the inlier normals: the best two-level step of the
// normal angle over the position angle around the axis (one normal per face, the edge anywhere), against
// the cylinder's model, normal angle = position angle + a constant. `ratio` is the step's squared error over
// the cylinder's; `angle_deg` the angle between its two levels. On a cylinder the step only adds its
// quantisation to the noise (ratio > 1: 75 deg^2 over a 60-degree arc), and its levels lie half the arc
// apart. Across a box's edge, rounded by the depth normals' step at a metre and more, the cylinder's model
// pays the spread of the positions across each face (ratio < 1) and the levels are the faces' normals,
// about 90 degrees apart. Outer-wall inliers only (a mug's inside faces the axis), in 2-degree bins of
// position angle; ratio infinity under 10 of them.
struct TwoFaces {
  double ratio = std::numeric_limits<double>::infinity();
  double angle_deg = 0;
};

TwoFaces two_faces(const ArcAngles& arc) {
  TwoFaces out;
  constexpr int kBins = 180;
  // Per bin of position angle (from 1), then prefix sums: count, sum and sum of squares of the normal angle.
  std::array<double, kBins + 1> cn{}, cy{}, cyy{};
  double sd = 0, sdd = 0, m = 0;  // of normal angle - position angle
  for (std::size_t i = 0; i < arc.position.size(); ++i) {
    const double fp = arc.position[i], fn = arc.normal[i], d = angle_diff(fn, fp);
    if (std::abs(d) > 0.5 * kPi) continue;
    const int b = std::clamp(int((fp + kPi) / (2 * kPi) * kBins), 0, kBins - 1) + 1;
    cn[b] += 1, cy[b] += fn, cyy[b] += fn * fn;
    sd += d, sdd += d * d, m += 1;
  }
  const double wall = sdd - sd * sd / std::max(1.0, m);
  if (m < 10 || wall <= 0) return out;
  for (int b = 1; b <= kBins; ++b) cn[b] += cn[b - 1], cy[b] += cy[b - 1], cyy[b] += cyy[b - 1];
  auto spread = [&](int i, int j) {  // squared error about the mean over bins (i, j]
    const double n = cn[j] - cn[i], y = cy[j] - cy[i];
    return n > 0 ? cyy[j] - cyy[i] - y * y / n : 0.0;
  };
  double step = spread(0, kBins);
  int edge = 0;
  for (int j = 1; j < kBins; ++j)
    if (const double e = spread(0, j) + spread(j, kBins); e < step) step = e, edge = j;
  out.ratio = step / wall;
  const double n1 = cn[edge], n2 = cn[kBins] - cn[edge];
  if (n1 > 0 && n2 > 0) out.angle_deg = std::abs((cy[kBins] - cy[edge]) / n2 - cy[edge] / n1) * 180 / kPi;
  return out;
}

// How much the radius changes along the axis: the range, over the inliers' axial extent less `trim` at
// either end (rims, lids), of a quadratic r(t) fitted by least squares to the median radial residual of
// each of 10 slices along the axis (slices holding >= 5 points and 2% of the inliers; medians, so that a
// strip of the support or a rim inside the distance threshold does not bend it). 0 on a can or a jar's
// wall; a bowl's wall bends (a ball's too, where the sphere test did not take it). `t` holds each inlier's
// axial position along the output axis, `res` its radial residual.
double radius_change_along_axis(const std::vector<double>& t, const std::vector<double>& res, double tmin,
                                double tmax, double trim) {
  trim = std::min(trim, 0.25 * (tmax - tmin));
  const double lo = tmin + trim, span = tmax - tmin - 2 * trim;
  if (span <= 0) return 0;
  constexpr int kSlices = 10;
  std::vector<double> slice[kSlices];
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double x = (t[i] - lo) / span;
    if (x >= 0 && x <= 1) slice[std::min(kSlices - 1, int(x * kSlices))].push_back(res[i]);
  }
  const std::size_t need = std::max<std::size_t>(5, std::size_t(0.02 * double(t.size())));
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int used = 0;
  double xs_lo = 1, xs_hi = -1;
  for (int k = 0; k < kSlices; ++k) {
    auto& v = slice[k];
    if (v.size() < need) continue;
    const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    const double x = 2 * (k + 0.5) / kSlices - 1;  // the slice's centre in [-1, 1]
    const Eigen::Vector3d row(1, x, x * x);
    A += row * row.transpose();
    b += row * *mid;
    ++used;
    xs_lo = std::min(xs_lo, x), xs_hi = std::max(xs_hi, x);
  }
  if (used < 4) return 0;  // too short a stretch to bend
  const Eigen::Vector3d q = A.ldlt().solve(b);
  if (!q.allFinite()) return 0;
  const double x0 = xs_lo, x1 = xs_hi;  // between the outer slices used: no extrapolation
  auto r = [&](double x) { return q(0) + x * (q(1) + x * q(2)); };
  double rlo = std::min(r(x0), r(x1)), rhi = std::max(r(x0), r(x1));
  if (q(2) != 0) {
    const double xv = -q(1) / (2 * q(2));  // the vertex, where it lies inside
    if (xv > x0 && xv < x1) rlo = std::min(rlo, r(xv)), rhi = std::max(rhi, r(xv));
  }
  return rhi - rlo;
}

// A surface of revolution about a line (point c, unit direction a) whose radius changes along it: rho(t)^2 =
// q0 + q1 t + q2 t^2 at axial position t (a spheroid, q2 < 0: fruit, a ball squashed or drawn out; a cone or
// a hyperboloid otherwise; the cylinder is q = (r^2, 0, 0)). Inliers as Tester's: radial distance within thr
// of the profile and the normal within the angle of the profile's normal, (rho_hat - rho'(t) a) for rho_hat
// the point's radial direction.
struct Profile {
  Eigen::Vector3d q{0, 0, 0};
  // The inliers among the points `among` of P (indices into P).
  void inliers(const std::vector<Eigen::Vector3d>& P, const std::vector<Eigen::Vector3d>& N,
               const std::vector<std::size_t>& among, const Eigen::Vector3d& c, const Eigen::Vector3d& a,
               double thr, double cos_angle, std::vector<std::size_t>& out) const {
    out.clear();
    for (std::size_t k : among) {
      const Eigen::Vector3d d = P[k] - c;
      const double t = d.dot(a);
      const Eigen::Vector3d radial = d - t * a;
      const double rho = radial.norm(), r2 = q(0) + t * (q(1) + t * q(2));
      if (r2 <= 0 || rho <= 0 || std::abs(rho - std::sqrt(r2)) > thr) continue;
      // Gradient of rho^2 - (q0 + q1 t + q2 t^2): 2 rho (radial / rho) - (q1 + 2 q2 t) a.
      const Eigen::Vector3d g = 2 * radial - (q(1) + 2 * q(2) * t) * a;
      if (std::abs(N[k].dot(g)) < cos_angle * g.norm()) continue;
      out.push_back(k);
    }
  }
  // Least squares of rho^2 over t on the points `idx`; false when they do not fix three coefficients.
  bool fit(const std::vector<Eigen::Vector3d>& P, const std::vector<std::size_t>& idx,
           const Eigen::Vector3d& c, const Eigen::Vector3d& a) {
    if (idx.size() < 10) return false;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (std::size_t k : idx) {
      const Eigen::Vector3d d = P[k] - c;
      const double t = d.dot(a);
      const Eigen::Vector3d row(1, t, t * t);
      A += row * row.transpose();
      b += row * (d - t * a).squaredNorm();
    }
    const Eigen::Vector3d x = A.ldlt().solve(b);
    if (!x.allFinite()) return false;
    q = x;
    return true;
  }
};

}  // namespace

double axis_yaw_deg(const Eigen::Vector3d& axis) {
  double y = std::atan2(axis.y(), axis.x()) * 180 / kPi;
  while (y > 90) y -= 180;
  while (y <= -90) y += 180;
  return y;
}

namespace {

// The inliers' extent along the axis (positions t, times sign): that of the run holding the most of them,
// runs parted where two bins of width `bin` in a row hold no inlier (a gap over 3 x bin always parts, one
// under 2 x bin never). A stray inlier far along the axis (a box's edge that crosses the cylinder's surface
// beyond its lid) then neither lengthens the cylinder nor moves its lid away from the lid's points.
std::pair<double, double> inlier_extent(const std::vector<double>& ts, double sign, double bin) {
  if (ts.empty()) return {0, 0};
  const auto [lo_it, hi_it] = std::minmax_element(ts.begin(), ts.end());
  const double lo = std::min(sign * *lo_it, sign * *hi_it), hi = std::max(sign * *lo_it, sign * *hi_it);
  constexpr std::size_t kMaxBins = 256;  // on the stack; wider bins only past 255 x bin
  const double w = std::max(bin, (hi - lo) / double(kMaxBins - 1));
  const std::size_t nb = std::min(kMaxBins, std::size_t((hi - lo) / w) + 1);
  auto bin_of = [&](double st) { return std::min(nb - 1, std::size_t((st - lo) / w)); };
  std::array<int, kMaxBins> count{};
  for (double t : ts) ++count[bin_of(sign * t)];
  std::size_t best_a = 0, best_b = nb - 1;  // the run [a, b] of bins with the most points
  int best_n = -1;
  for (std::size_t a = 0; a < nb;) {
    if (count[a] == 0) {
      ++a;
      continue;
    }
    std::size_t b = a, last = a;
    int n = 0;
    while (b < nb && b <= last + 2) {  // two empty bins in a row end the run
      if (count[b]) n += count[b], last = b;
      ++b;
    }
    if (n > best_n) best_n = n, best_a = a, best_b = last;
    a = last + 1;
  }
  if (best_a == 0 && best_b == nb - 1) return {lo, hi};
  double tmin = std::numeric_limits<double>::infinity(), tmax = -tmin;
  for (double t : ts) {
    const double st = sign * t;
    const std::size_t k = bin_of(st);
    if (k >= best_a && k <= best_b) tmin = std::min(tmin, st), tmax = std::max(tmax, st);
  }
  return {tmin, tmax};
}

void require_normals(const Points& cloud) {
  if (cloud.normals.size() != cloud.xyz.size())
    throw std::invalid_argument("cylinder fit needs a normal per point (" + std::to_string(cloud.xyz.size()) +
                                " points, " + std::to_string(cloud.normals.size()) + " normals)");
}

// One cylinder fit to the whole cloud: from the best RANSAC hypothesis, or from `start` when given (a
// model found on a larger cloud, refined and tested on this one).
Cylinder fit_one(const Points& cloud, const CylinderConfig& cfg, const Model* start = nullptr) {
  const auto& P = cloud.xyz;
  const auto& N = cloud.normals;
  require_normals(cloud);
  Cylinder out;
  out.candidates = int(P.size());
  if (int(P.size()) < std::max(cfg.min_points, 2)) {
    out.reason = "too few points for a cylinder fit: " + std::to_string(P.size()) + " < min_points " +
                 std::to_string(cfg.min_points) + (cloud.reason.empty() ? "" : " (" + cloud.reason + ")");
    return out;
  }
  Eigen::Vector3d u = cfg.axis_perpendicular_to;
  if (u.squaredNorm() > 0) u.normalize();
  const bool constrained = u.squaredNorm() > 0;
  const Tester tester{cfg.distance_threshold_m, std::cos(cfg.normal_angle_deg * kPi / 180)};
  const auto [rmin, rmax] = cfg.radius_range_m;

  Rng rng(cfg.seed);
  std::vector<std::size_t> sample;
  if (int(P.size()) <= cfg.score_points) {
    for (std::size_t i = 0; i < P.size(); ++i) sample.push_back(i);
  } else {
    for (int i = 0; i < cfg.score_points; ++i) sample.push_back(rng.below(P.size()));
  }

  const SoaSample scored(P, N, start ? std::vector<std::size_t>() : sample);  // `start`: no hypotheses
  // RANSAC (MSAC score) with adaptive stop.
  Model best;
  double best_cost = std::numeric_limits<double>::infinity();
  int best_inl = 0;
  long needed = cfg.max_iterations;
  int it = 0;
  if (start) best = *start, best_inl = 1, needed = 0;
  for (; it < cfg.max_iterations && it < needed; ++it) {
    const std::size_t i = rng.below(P.size()), j = rng.below(P.size());
    if (i == j) continue;
    Eigen::Vector3d a = N[i].cross(N[j]);
    if (a.norm() < 0.1) continue;  // normals too close to parallel
    if (constrained) a -= a.dot(u) * u;
    if (a.norm() < 1e-6) continue;
    a.normalize();
    Model m;
    if (!circle_from_two(a, P[i], N[i], P[j], N[j], 2 * cfg.distance_threshold_m, m)) continue;
    if (m.r < rmin || m.r > rmax) continue;
    const auto score = scored.score(m, tester.thr, tester.cos_angle, best_cost);
    if (score.cost < best_cost) {
      best_cost = score.cost;
      best = m;
      best_inl = score.inliers;
      needed = detail::ransac_iterations(double(score.inliers) / double(sample.size()), 2, cfg.confidence);
    }
  }
  if (best_inl == 0) {
    out.reason = "no cylinder hypothesis with a radius in [" + std::to_string(rmin) + ", " +
                 std::to_string(rmax) + "] m after " + std::to_string(it) + " iterations";
    return out;
  }

  // Least squares on the inliers, re-selected between rounds with a gate that tightens to the residuals'
  // robust sigma, without the points near either end (rims, lids). The rounds before the last only move
  // the gate and the model for the next selection: they fit a quarter of refine_points and stop at 1e-7
  // (0.1 um, 0.1 urad), far below any depth sensor's noise; the last round fits them all and converges to
  // 1e-10. On top_grasp's lying cylinder (2,568 points) the refinement took 332 us before, 210 us now.
  std::vector<std::size_t> inliers;
  std::vector<Eigen::Vector3d> fit_pts;
  std::vector<double> res, ts;  // of each inlier: radial residual, axial position
  // The inliers of a model: Tester::test over the whole cloud, unrolled into scalars. The buffers keep the
  // cloud's size through the rounds (written in place, no push_back, no refill); the first `n_in` count.
  inliers.resize(P.size());
  res.resize(P.size());
  ts.resize(P.size());
  std::size_t n_in = 0;
  auto select = [&](const Model& m, const Tester& t) {
    const double cx = m.c.x(), cy = m.c.y(), cz = m.c.z(), ax = m.a.x(), ay = m.a.y(), az = m.a.z();
    n_in = 0;
    for (std::size_t k = 0; k < P.size(); ++k) {
      const double qx = P[k].x() - cx, qy = P[k].y() - cy, qz = P[k].z() - cz;
      const double tk = qx * ax + qy * ay + qz * az;
      const double dx = qx - tk * ax, dy = qy - tk * ay, dz = qz - tk * az;
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz), r = dist - m.r;
      inliers[n_in] = k;
      res[n_in] = r;
      ts[n_in] = tk;
      n_in += std::abs(r) <= t.thr &&
              std::abs(N[k].x() * dx + N[k].y() * dy + N[k].z() * dz) >= t.cos_angle * dist;
    }
  };
  Tester gate = tester;
  double radius_sigma = 0;
  constexpr int kRounds = 4;
  for (int round = 0; round < kRounds; ++round) {
    const bool last = round == kRounds - 1;
    select(best, gate);
    if (n_in < 5) break;
    const auto [tlo, thi] = std::minmax_element(ts.begin(), ts.begin() + std::ptrdiff_t(n_in));
    const double trim = std::min(cfg.end_trim_m, 0.25 * (*thi - *tlo));
    const double lo = *tlo + trim, hi = *thi - trim;
    fit_pts.clear();
    const int budget = last ? cfg.refine_points : cfg.refine_points / 4;
    const double step = std::max(1.0, double(n_in) / std::max(budget, 5));
    for (double x = 0; x < double(n_in); x += step) {
      const std::size_t i = std::size_t(x);
      if (ts[i] >= lo && ts[i] <= hi) fit_pts.push_back(P[inliers[i]]);
    }
    if (fit_pts.size() < 5) break;
    const Normal5 at = refine(fit_pts, constrained ? u : Eigen::Vector3d::Zero(), best, last ? 1e-10 : 1e-7);
    if (last) {
      radius_sigma = radius_standard_error(at, fit_pts.size(), constrained);
      break;  // the gate only serves the next round's selection
    }
    for (std::size_t i = 0; i < n_in; ++i) res[i] = std::abs(res[i]);
    const auto mid = res.begin() + std::ptrdiff_t(n_in / 2);
    std::nth_element(res.begin(), mid, res.begin() + std::ptrdiff_t(n_in));
    const double sigma = 1.4826 * *mid;
    gate.thr = std::clamp(cfg.robust_sigma_k * sigma, cfg.min_distance_threshold_m, cfg.distance_threshold_m);
  }
  select(best, tester);
  inliers.resize(n_in);
  res.resize(n_in);
  ts.resize(n_in);

  // Axis sign: mostly vertical points up, else yaw in (-90, 90].
  Eigen::Vector3d a = best.a;
  double sign = 1;
  if (std::abs(a.z()) > 0.9) {
    if (a.z() < 0) sign = -1;
  } else if (a.x() < 0 || (a.x() == 0 && a.y() < 0)) {
    sign = -1;
  }
  a *= sign;
  double ss = 0;
  for (std::size_t i = 0; i < inliers.size(); ++i) ss += res[i] * res[i];
  const auto [tmin, tmax] = inlier_extent(ts, sign, 1.5 * cfg.distance_threshold_m);
  out.axis = a;
  out.radius_m = best.r;
  out.radius_sigma_m = radius_sigma;
  out.inliers = int(inliers.size());
  if (!inliers.empty()) {
    out.length_m = tmax - tmin;
    out.center = best.c + 0.5 * (tmin + tmax) * a;
    out.rms_m = std::sqrt(ss / double(inliers.size()));
  } else {
    out.center = best.c;
  }
  out.yaw_deg = axis_yaw_deg(a);
  // Arc covered by the inliers' normals around the axis (a flat face has one normal), in 10-degree bins
  // holding at least 2% of the inliers (a box edge's blended normals fill the bins between its faces, but
  // thinly).
  int bins[36] = {0};
  const Eigen::Vector3d e1 = perpendicular(a), e2 = a.cross(e1);
  std::vector<double> normal_angle(inliers.size());
  for (std::size_t i = 0; i < inliers.size(); ++i) {
    const Eigen::Vector3d& n = N[inliers[i]];
    normal_angle[i] = fast_atan2(n.dot(e2), n.dot(e1));
    const double ang = normal_angle[i] * 180 / kPi + 180;  // [0, 360]
    ++bins[std::min(35, int(ang / 10))];
  }
  int covered = 0;
  for (int b = 0; b < 36; ++b) covered += bins[b] >= std::max(3.0, 0.02 * double(inliers.size()));
  const double arc_deg = 10.0 * covered;
  // The lids: points at either end of the inlier extent, inside the radius, normals along the axis. They
  // belong to the cylinder (a short can seen obliquely is half lid), so they count in the share.
  const double lid_tol = 2 * cfg.distance_threshold_m, r_out = best.r + cfg.distance_threshold_m;
  auto on_lid = [&](std::size_t k) {
    if (inliers.empty() || std::abs(N[k].dot(a)) < tester.cos_angle) return false;
    const Eigen::Vector3d q = P[k] - best.c;
    const double t = q.dot(a);
    return (std::abs(t - tmin) <= lid_tol || std::abs(t - tmax) <= lid_tol) && (q - t * a).norm() <= r_out;
  };
  int lid = 0;
  for (std::size_t k = 0; k < P.size(); ++k) lid += on_lid(k);
  const double share = double(inliers.size() + std::size_t(lid)) / double(P.size());
  const ArcAngles arc = arc_angles(P, inliers, normal_angle, best.c, a, e1, e2);
  const double turn = normal_turn_rate(arc);
  out.arc_deg = arc_deg;
  out.inlier_ratio = share;
  auto pct = [](double x) { return std::to_string(int(std::lround(100 * x))) + "%"; };
  // Sphere test on the scored sample: the cylinder's share there (its lids included, as in the inlier
  // share: a can seen from above is mostly lid, which a sphere's cap explains) against the best sphere's
  // (its radius near the cylinder's: a sphere that fits the circumference). Run only where its verdict
  // counts: after the flat-face tests, where the normals tilt (the random draws it takes come last).
  // The cylinder's points among the scored ones, lids included (-1 until counted, once, for the sphere
  // or the profile test), and its wall's among them.
  int cyl_sample = -1, sph_sample = 0;
  std::vector<std::size_t> sample_wall;
  auto count_cylinder_on_sample = [&] {
    if (cyl_sample >= 0) return;
    cyl_sample = 0;
    for (std::size_t k : sample) {
      double res;
      if (tester.test(best, P[k], N[k], res))
        sample_wall.push_back(k), ++cyl_sample;
      else
        cyl_sample += on_lid(k);
    }
  };
  // The longest band of the cylinder that a sphere of the radii tried (up to 1.4 r) holds within the
  // distance threshold: the sphere leaves it by R - sqrt(R^2 - h^2) ~ h^2 / 2R at half length h. On a band
  // shorter than this the points cannot tell a sphere from the cylinder (1.2-1.6 radii for cans of 25-45 mm).
  const double sphere_band = 2 * std::sqrt(2 * 1.4 * best.r * cfg.distance_threshold_m);
  auto sphere_explains_it = [&](double tilt) {
    count_cylinder_on_sample();
    sph_sample = best_sphere_inliers(P, N, sample, cfg.distance_threshold_m, tester.cos_angle, 0.7 * best.r,
                                     1.4 * best.r, 64, rng);
    return sph_sample > 0 && sph_sample >= cfg.sphere_ratio * cyl_sample &&
           (tilt >= 0.5 || sph_sample >= 1.2 * cfg.sphere_ratio * cyl_sample);
  };
  // A band of a cylinder no taller than its radius is explained by a sphere as well; what tells them
  // apart is the tilt of the normals along the axis: on a sphere n.a = t / R at height t, on a cylinder 0.
  // The rate is r x the least-squares slope of n.a over t (1 on a sphere of the cylinder's radius). A ball
  // whole in view tilts 0.5-1; one part-hidden (behind a can it touches) 0.2-0.5, as little as a can's
  // label band does (up to 0.25). Where the sphere explains 1.2 x the cylinder's points (a band: at most
  // 1.05 x), a tilt of 0.2 suffices; else it takes 0.5.
  // The tilt over the inliers whose axial position lies in [lo, hi]; 0 under `at_least` of them.
  auto tilt_over = [&](double lo, double hi, int at_least) {
    double st = 0, sn = 0, stt = 0, stn = 0, m = 0;
    for (std::size_t k : inliers) {
      const double t = (P[k] - best.c).dot(a), n = N[k].dot(a);
      if (t < lo || t > hi) continue;
      st += t, sn += n, stt += t * t, stn += t * n, m += 1;
    }
    const double var = stt - st * st / std::max(1.0, m);
    return m >= at_least && var > 0 ? best.r * (stn - st * sn / m) / var : 0.0;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const double tilt = tilt_over(-inf, inf, 3);
  // The same away from the wall's ends (end_trim_m), where the depth normals blend with a lid, a rim or
  // what the can stands on (a can's label band tilts up to 0.25 with its ends). A fruit lying, of radius r
  // across its axis and half-length c along it, tilts by r^2 / c^2 all along its band (0.15-0.56 on the
  // fruit that passed every other test on seeds 8801-8840 of MixedRedTabletops); a can by nothing but noise
  // (at most 0.16 on 1,793 simulated fits there, 0.19 on the real soup can of YCB-Video 0050). Only on a
  // band of 40 mm and 20 points or more: on a shorter one the slope is noise.
  auto wall_tilt = [&] {
    if (tmax - tmin < 2 * cfg.end_trim_m + 0.02) return 0.0;
    return tilt_over(tmin + cfg.end_trim_m, tmax - cfg.end_trim_m, 20);
  };
  double inner_tilt = 0;
  // A wall that curls towards the axis (or away from it) past what the cylinder holds: fruit, a ball
  // squashed or drawn out. On the scored sample, as the sphere test: the profile rho(t)^2 = q0 + q1 t + q2
  // t^2 starts from the cylinder's inliers there and takes the points it explains, three rounds; it must
  // explain profile_ratio x as many points as the cylinder with its lids does. On a can the curved profile
  // finds nothing the straight one misses (its lids are flat), so it explains no more.
  int prof_n = 0;
  auto curls = [&] {
    count_cylinder_on_sample();
    std::vector<std::size_t> idx = sample_wall;
    Profile prof;
    for (int round = 0; round < 3; ++round) {
      if (!prof.fit(P, idx, best.c, a)) return false;
      prof.inliers(P, N, sample, best.c, a, cfg.distance_threshold_m, tester.cos_angle, idx);
    }
    prof_n = int(idx.size());
    return prof_n >= cfg.profile_ratio * double(cyl_sample);
  };
  // The taper, on the outer wall only: axial position along the output axis and residual of each inlier
  // whose normal faces out of the axis (not the support under a lying can, nor a mug's inside). Measured
  // only where its verdict counts, after the tests before it.
  double taper = 0;
  auto tapers = [&] {
    std::vector<double> t_out, res_out;
    for (std::size_t i = 0; i < inliers.size(); ++i) {
      const Eigen::Vector3d q = P[inliers[i]] - best.c;
      if (N[inliers[i]].dot(q - q.dot(best.a) * best.a) <= 0) continue;
      t_out.push_back(sign * ts[i]);
      res_out.push_back(res[i]);
    }
    taper = radius_change_along_axis(t_out, res_out, tmin, tmax, cfg.end_trim_m);
    return taper > cfg.max_taper_m;
  };
  // Past either end of the wall (from 2 x distance_threshold_m, beyond a lid, to 40 mm), the region's points
  // within 30 mm of the wall's radius, against the wall's inliers per 40 mm of axis: a can ends in its lids,
  // or where something hides it; a handle or a barrel runs on into the rest of its object at both ends.
  int run_on[2] = {0, 0};
  double run_on_x[2] = {0, 0};
  auto runs_on = [&] {
    const double from = 2 * cfg.distance_threshold_m, to = 0.04, reach = best.r + 0.03;
    for (std::size_t k = 0; k < P.size(); ++k) {
      const Eigen::Vector3d q = P[k] - best.c;
      const double t = q.dot(a);
      if ((q - t * a).squaredNorm() > reach * reach) continue;
      if (t > tmax + from && t < tmax + to) ++run_on[1];
      if (t < tmin - from && t > tmin - to) ++run_on[0];
    }
    const double per = double(inliers.size()) * to / std::max(0.01, tmax - tmin);
    for (int e = 0; e < 2; ++e) run_on_x[e] = double(run_on[e]) / per;
    return std::min(run_on[0], run_on[1]) >= 5 && std::min(run_on_x[0], run_on_x[1]) >= cfg.run_on_ratio;
  };
  // Two faces at least this far apart (a box's meet at 90 degrees; the two halves of a cylinder's arc lie
  // half the arc apart, 30 degrees on the narrowest arc min_arc_deg admits).
  constexpr double kFacesMinAngleDeg = 45;
  TwoFaces faces;  // where its test runs
  if (arc_deg < cfg.min_arc_deg) {
    out.reason = "inlier normals cover " + std::to_string(int(arc_deg)) +
                 " deg around the axis < min_arc_deg " + std::to_string(int(cfg.min_arc_deg)) +
                 ": flat faces, not a cylinder";
  } else if (turn < cfg.min_normal_turn) {
    char buf[160];
    std::snprintf(
        buf, sizeof buf,
        "the inlier normals turn %.2f x as fast as their points around the axis < min_normal_turn %.2f "
        "(1 on a cylinder, 0 on a plane): flat faces, not a cylinder",
        turn, cfg.min_normal_turn);
    out.reason = buf;
  } else if (cfg.max_faces_ratio > 0 && (faces = two_faces(arc)).ratio <= cfg.max_faces_ratio &&
             faces.angle_deg >= kFacesMinAngleDeg) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "two faces %.0f deg apart meeting at an edge explain the inlier normals with %.2f x the "
                  "cylinder's squared error <= max_faces_ratio %.2f: flat faces, not a cylinder",
                  faces.angle_deg, faces.ratio, cfg.max_faces_ratio);
    out.reason = buf;
  } else if (cfg.sphere_ratio > 0 && tilt >= 0.2 && sphere_explains_it(tilt)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "a sphere explains %s of the points, the cylinder %s, and the normals tilt along the axis "
                  "%.2f x as fast as on a sphere of its radius: a sphere, not a cylinder",
                  pct(double(sph_sample) / double(sample.size())).c_str(),
                  pct(double(cyl_sample) / double(sample.size())).c_str(), tilt);
    out.reason = buf;
  } else if (cfg.profile_ratio > 0 && curls()) {
    char buf[240];
    std::snprintf(
        buf, sizeof buf,
        "a wall whose radius changes along the axis explains %s of the points, the cylinder with its "
        "lids %s (>= %.2f x): curved along its axis (fruit, a squashed or drawn-out ball), not a "
        "cylinder",
        pct(double(prof_n) / double(sample.size())).c_str(),
        pct(double(cyl_sample) / double(sample.size())).c_str(), cfg.profile_ratio);
    out.reason = buf;
  } else if (cfg.max_wall_tilt > 0 && (inner_tilt = wall_tilt()) >= cfg.max_wall_tilt) {
    char buf[240];
    std::snprintf(
        buf, sizeof buf,
        "away from its ends the wall's normals tilt along the axis %.2f x as fast as on a sphere of "
        "its radius >= max_wall_tilt %.2f (0 on a cylinder): curved along its axis (fruit, a "
        "bowl), not a cylinder",
        inner_tilt, cfg.max_wall_tilt);
    out.reason = buf;
  } else if (cfg.max_taper_m > 0 && tapers()) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the radius changes by %.1f mm along the axis > max_taper_m %.1f mm (a can's wall is "
                  "straight): a bowl or a ball, not a cylinder",
                  1e3 * taper, 1e3 * cfg.max_taper_m);
    out.reason = buf;
  } else if (cfg.run_on_ratio > 0 && runs_on()) {
    char buf[240];
    std::snprintf(
        buf, sizeof buf,
        "the surface runs on past both ends of the wall (%d and %d points within 30 mm of it, %.2f and "
        "%.2f x the wall's per 40 mm >= run_on_ratio %.2f): a part of a larger object (a handle, a "
        "barrel), not a can",
        run_on[0], run_on[1], run_on_x[0], run_on_x[1], cfg.run_on_ratio);
    out.reason = buf;
  } else if (share < cfg.min_inlier_ratio) {
    out.reason = "inlier share " + std::to_string(share) + " < min_inlier_ratio " +
                 std::to_string(cfg.min_inlier_ratio) + ": not a cylinder";
  } else if (best.r < rmin || best.r > rmax) {
    out.reason = "radius " + std::to_string(best.r) + " m outside radius_range_m [" + std::to_string(rmin) +
                 ", " + std::to_string(rmax) + "]: not the expected cylinder";
  } else {
    out.valid = true;
    // Held: if its band is too short to tell from a sphere, and the sphere explains it as well (its test
    // ran: the normals tilt), say so for a stage that sees past the colour.
    if (tilt >= 0.2 && tmax - tmin < sphere_band && sph_sample > 0 &&
        sph_sample >= cfg.sphere_ratio * cyl_sample)
      out.sphere_band_m = sphere_band;
  }
  return out;
}

// How far the normals of a plane's inliers turn across the patch, along either in-plane principal
// direction d of their positions: |slope of n.d over p.d| x the patch's extent along d (its 5-95 % range),
// the larger of the two. The tangent strip of a curved surface turns by its width / radius (2 sin(angle) for
// the strip a normal-angle test of `angle` admits on a cylinder), a flat face by nothing but noise. The
// slope is fitted over the points inside that range only: a few far points that happen to lie on the plane
// (another object's, with their own normals) would otherwise set it (13 such points made a can's strip of
// 938 read as flat, 0.03 instead of 0.45).
double normal_turn_across(const Points& cloud, const std::vector<std::size_t>& inl, const Plane& pl) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t k : inl) mean += cloud.xyz[k];
  mean /= double(inl.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t k : inl) {
    const Eigen::Vector3d q = cloud.xyz[k] - mean;
    cov += q * q.transpose();
  }
  const Eigen::Vector3d n = pl.normal;
  const Eigen::Matrix3d flat = (Eigen::Matrix3d::Identity() - n * n.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(flat * cov * flat);
  double turn = 0;
  std::vector<double> x(inl.size()), sorted(inl.size());
  for (int e = 1; e <= 2; ++e) {  // the two in-plane directions (the smallest eigenvalue is the normal's)
    const Eigen::Vector3d d = eig.eigenvectors().col(e);
    for (std::size_t i = 0; i < inl.size(); ++i) x[i] = (cloud.xyz[inl[i]] - mean).dot(d);
    const double m = double(inl.size());
    sorted = x;
    const auto lo = sorted.begin() + std::ptrdiff_t(0.05 * m),
               hi = sorted.begin() + std::ptrdiff_t(0.95 * (m - 1));
    std::nth_element(sorted.begin(), lo, sorted.end());
    const double x_lo = *lo;
    std::nth_element(sorted.begin(), hi, sorted.end());
    const double x_hi = *hi;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, k = 0;
    for (std::size_t i = 0; i < inl.size(); ++i) {
      if (x[i] < x_lo || x[i] > x_hi) continue;
      const double y = cloud.normals[inl[i]].dot(d);
      sx += x[i], sy += y, sxx += x[i] * x[i], sxy += x[i] * y, k += 1;
    }
    const double var = k > 1 ? sxx - sx * sx / k : 0;
    if (var <= 0) continue;
    const double slope = (sxy - sx * sy / k) / var;
    turn = std::max(turn, std::abs(slope) * (x_hi - x_lo));
  }
  return turn;
}

// The points (with their normals) for which `keep(k)` holds.
template <class Keep>
Points points_where(const Points& cloud, Keep keep) {
  Points out;
  for (std::size_t k = 0; k < cloud.xyz.size(); ++k)
    if (keep(k)) out.xyz.push_back(cloud.xyz[k]), out.normals.push_back(cloud.normals[k]);
  return out;
}

// Refused for its inlier share alone: it passed the shape tests (the share test comes after them).
bool refused_for_share(const Cylinder& c) {
  return !c.valid && c.reason.rfind("inlier share ", 0) == 0;
}

// Refused for flat faces, its share, or its radius (outside the window: a fit through a can and the box
// it touches together): the region may hold a cylinder and a box's faces.
bool refused_for_faces_or_share(const Cylinder& c) {
  if (c.valid) return false;
  return refused_for_share(c) || c.reason.find("flat faces") != std::string::npos ||
         c.reason.rfind("radius ", 0) == 0;
}

// fit_cylinder after fit_one gave `out`; with `off`, the faces are sought only among the points that
// cylinder does not explain (see fit_cylinders_in_region). A refusal's reason is out's, followed by what
// the faces left.
// What with_faces_out took out and left: the faces (outward normal, offset) and the fit of the rest.
struct FacesOut {
  std::vector<Eigen::Vector4d> faces;
  Points rest;
  Cylinder again;
};

// Why a fit of what a box's faces left is no cylinder, or "" (see with_faces_out).
std::string box_remnant(const Cylinder& fit, const std::vector<Eigen::Vector4d>& faces) {
  // What is left of a box once its faces are out is its rounded edges and corners, which a cylinder fits
  // from inside the box: behind every face and within half a radius of tangent to two of them (not counting
  // a face across the axis, as a standing can's lid is). A can against a box is in front of the face it
  // touches.
  int behind = 0, inscribed = 0;
  for (const auto& f : faces) {
    const double s = f.head<3>().dot(fit.center) + f.w();
    behind += s < 0;
    inscribed += s <= -0.5 * fit.radius_m && s >= -1.5 * fit.radius_m &&
                 std::abs(f.head<3>().dot(fit.axis)) < std::cos(kPi / 6);
  }
  char buf[200];
  // The second fit sees less of the region, and must show more of its cylinder: a band shorter than its
  // radius, at the edge of what a box's faces left, does not fix a radius.
  if (fit.length_m < fit.radius_m) {
    std::snprintf(
        buf, sizeof buf,
        "the fit (radius %.1f mm) is %.1f mm long, shorter than its radius: too little of a cylinder",
        1e3 * fit.radius_m, 1e3 * fit.length_m);
    return buf;
  }
  if (behind == int(faces.size()) && inscribed >= 2) {
    std::snprintf(buf, sizeof buf,
                  "the fit (radius %.1f mm) lies inside the faces, within half a radius of tangent to %d of "
                  "them: a box's rounded edge or corner, not a cylinder",
                  1e3 * fit.radius_m, inscribed);
    return buf;
  }
  return "";
}

Cylinder with_faces_out(const Points& cloud, Cylinder out, const CylinderConfig& cfg, const Cylinder* off,
                        FacesOut* left = nullptr) {
  if (cfg.max_faces <= 0 || !refused_for_faces_or_share(out)) return out;
  // Refused for flat faces, a low share or its radius: the region may hold a cylinder and the faces of a box
  // of its colour (a can against a red box). Take out up to max_faces planes whose normals do not turn across
  // them (found with inlier normals within face_normal_angle_deg of the plane's, taken out within twice that,
  // so that the face's noisier normals go with it), then fit what remains once.
  const double face_angle = cfg.face_normal_angle_deg * kPi / 180;
  const double cos_take = std::cos(std::min(2 * face_angle, 0.5 * kPi));
  Points rest;
  rest.xyz = cloud.xyz;
  rest.normals = cloud.normals;
  std::vector<Eigen::Vector4d> faces;  // outward normal (towards the points' normals), offset
  // The largest plane left may be the cylinder's own tangent strip, which ends the search for faces: a
  // strip is not a face. With `off`, that cylinder's inliers stay in the cloud but out of the search.
  const Tester tester{cfg.distance_threshold_m, std::cos(cfg.normal_angle_deg * kPi / 180)};
  const Model m_off = off ? Model{off->center, off->axis.normalized(), off->radius_m} : Model{};
  Points off_fit;
  while (int(faces.size()) < cfg.max_faces) {
    double res;
    if (off)
      off_fit = points_where(
          rest, [&](std::size_t k) { return !tester.test(m_off, rest.xyz[k], rest.normals[k], res); });
    const Points& search = off ? off_fit : rest;
    PlaneConfig pc;
    pc.distance_threshold_m = cfg.distance_threshold_m;
    pc.normal_angle_deg = cfg.face_normal_angle_deg;
    pc.min_inliers = cfg.min_points;
    pc.seed = cfg.seed + faces.size();
    pc.point_normal_hypotheses = true;
    pc.score_points = cfg.score_points;
    std::vector<std::size_t> inl;
    const Plane pl = fit_plane(search, pc, &inl);
    if (!pl.valid || int(inl.size()) < cfg.min_points ||
        normal_turn_across(search, inl, pl) >= std::sin(face_angle))
      break;
    Eigen::Vector3d mean_n = Eigen::Vector3d::Zero();
    for (std::size_t k : inl) mean_n += search.normals[k];
    const double sign = mean_n.dot(pl.normal) < 0 ? -1 : 1;
    faces.emplace_back(sign * pl.normal.x(), sign * pl.normal.y(), sign * pl.normal.z(), sign * pl.d);
    rest = points_where(rest, [&](std::size_t k) {
      return std::abs(pl.normal.dot(rest.xyz[k]) + pl.d) > cfg.distance_threshold_m ||
             std::abs(pl.normal.dot(rest.normals[k])) < cos_take;  // not on the face
    });
  }
  if (faces.empty()) return out;
  const int n = int(faces.size());
  const std::string taken =
      "; with " + std::to_string(n) + " flat face" + (n > 1 ? "s" : "") + " taken out: ";
  Cylinder again = fit_one(rest, cfg);
  // The first fit was refused for its share alone (it passed the shape tests): it may be the can, which
  // the box's points outnumbered, while the refit took what the faces left of the box. Refine it on what
  // remains too, and take it where the refit is refused.
  if (!again.valid && refused_for_share(out)) {
    const Model first{out.center, out.axis, out.radius_m};
    Cylinder from_first = fit_one(rest, cfg, &first);
    if (from_first.valid) again = std::move(from_first);
  }
  if (left) *left = {faces, rest, again};
  if (!again.valid) {
    out.reason += taken + again.reason;
    return out;
  }
  if (const std::string why = box_remnant(again, faces); !why.empty()) {
    out.reason += taken + why;
    return out;
  }
  return again;
}

// Two cylinders side by side in `cloud`, each holding less than min_inlier_ratio of it: `first`, a fit
// refused for its share alone (it passed the shape tests), is taken as it is and what it leaves is fitted;
// if that holds, and what this second fit leaves holds too (the first, fitted again on its own points: a
// box's corner that passed the shape tests beside a can does not, fitted alone it is flat faces), and the
// two together explain min_inlier_ratio of the cloud, both are cylinders.
std::optional<std::pair<Cylinder, Cylinder>> side_by_side(const Points& cloud, Cylinder first,
                                                          const CylinderConfig& cfg,
                                                          double min_second_share) {
  first.valid = true;
  Cylinder second = fit_second_cylinder(cloud, first, cfg, min_second_share);
  if (!second.valid) return std::nullopt;
  Cylinder back = fit_second_cylinder(cloud, second, cfg, min_second_share);
  if (!back.valid) return std::nullopt;
  const double n = double(std::max<std::size_t>(cloud.xyz.size(), 1));
  const double joint =
      (back.inlier_ratio * double(back.candidates) + second.inlier_ratio * double(second.candidates)) / n;
  if (joint < cfg.min_inlier_ratio) return std::nullopt;
  return std::pair{back, second};
}

}  // namespace

Cylinder fit_cylinder(const Points& cloud, const CylinderConfig& cfg) {
  return with_faces_out(cloud, fit_one(cloud, cfg), cfg, nullptr);
}

Cylinder fit_second_cylinder(const Points& cloud, const Cylinder& first, const CylinderConfig& cfg,
                             double min_share) {
  Cylinder out;
  out.candidates = int(cloud.xyz.size());
  if (!first.valid) {
    out.reason = "no second cylinder: the first fit is refused";
    return out;
  }
  const double thr = cfg.distance_threshold_m, r_out = first.radius_m + 1.5 * thr;
  const double half = 0.5 * first.length_m + 2 * thr;
  require_normals(cloud);
  const Points rest = points_where(cloud, [&](std::size_t k) {
    const Eigen::Vector3d q = cloud.xyz[k] - first.center;
    const double t = q.dot(first.axis);
    return std::abs(t) > half || (q - t * first.axis).norm() > r_out;  // outside the first's solid
  });
  const std::size_t need =
      std::max(std::size_t(std::max(cfg.min_points, 2)), std::size_t(min_share * double(cloud.xyz.size())));
  if (rest.xyz.size() < need) {
    out.reason = "no second cylinder: the first leaves " + std::to_string(rest.xyz.size()) + " of " +
                 std::to_string(cloud.xyz.size()) + " points (< " + std::to_string(need) + ")";
    return out;
  }
  Cylinder second = fit_cylinder(rest, cfg);
  if (!second.valid) second.reason = "no second cylinder: " + second.reason;
  return second;
}

std::pair<Cylinder, Cylinder> fit_cylinders_in_region(const Points& cloud, const CylinderConfig& cfg,
                                                      double min_second_share) {
  const Cylinder plain = fit_one(cloud, cfg);
  FacesOut left;
  Cylinder first = with_faces_out(cloud, plain, cfg, nullptr, &left);
  if (first.valid) return {first, fit_second_cylinder(cloud, first, cfg, min_second_share)};
  Cylinder none;
  none.candidates = int(cloud.xyz.size());
  none.reason = "no second cylinder: the first fit is refused";
  // Nothing else explains the region, and the first fit passed the shape tests: the box's faces may each
  // be smaller than the cylinder's tangent strip, where the search for faces stopped (a mug behind a red
  // brick). Seek them again among the points that fit does not explain. Last, because a standing can's lid
  // is a face too: two cans side by side are two cylinders, not one can and the other's lid.
  auto faces_off_the_fit = [&]() -> std::pair<Cylinder, Cylinder> {
    Cylinder dug = with_faces_out(cloud, plain, cfg, &first);
    if (dug.valid) return {dug, fit_second_cylinder(cloud, dug, cfg, min_second_share)};
    // dug's reason is plain's, then what the faces found off the fit left (nothing more: none found).
    if (dug.reason.size() > plain.reason.size())
      first.reason += "; faces sought off that fit: " + dug.reason.substr(plain.reason.size() + 2);
    return {first, none};
  };
  // Refused for its share alone: two cans side by side (see side_by_side).
  if (refused_for_share(first)) {
    if (auto pair = side_by_side(cloud, first, cfg, min_second_share)) return *pair;
    return faces_off_the_fit();
  }
  // Refused for flat faces, and what the faces left for its share alone: two cans side by side again,
  // whose lids the search took out as one face (two cans of one height standing together). Each must also
  // pass the test the fit of what the faces left passes (not a box's remnant).
  if (refused_for_share(left.again))
    if (auto pair = side_by_side(left.rest, left.again, cfg, min_second_share);
        pair && box_remnant(pair->first, left.faces).empty() && box_remnant(pair->second, left.faces).empty())
      return *pair;
  return {first, none};
}

}  // namespace gf::geometry
