#include "graspflow/stages/geometry/plane_fit.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Dense>

#include "msac.hpp"
#include "rng.hpp"

namespace gf::geometry {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct PlaneModel {
  Eigen::Vector3d n;
  double d;
};

}  // namespace

Plane fit_plane(const Points& cloud, const PlaneConfig& cfg, std::vector<std::size_t>* inliers_out) {
  const auto& P = cloud.xyz;
  const bool use_normals = cfg.normal_angle_deg > 0 && cloud.normals.size() == P.size();
  const double cos_n = std::cos(cfg.normal_angle_deg * kPi / 180);
  Eigen::Vector3d expected = cfg.expected_normal;
  const bool check_tilt = expected.squaredNorm() > 0 && cfg.max_tilt_deg < 90;
  if (check_tilt) expected.normalize();
  const double cos_tilt = std::cos(cfg.max_tilt_deg * kPi / 180);
  const double thr = cfg.distance_threshold_m, thr2 = thr * thr;
  Plane out;
  if (int(P.size()) < std::max(3, cfg.min_inliers)) {
    out.reason = "too few points for a plane: " + std::to_string(P.size()) + " < min_inliers " +
                 std::to_string(cfg.min_inliers) + (cloud.reason.empty() ? "" : " (" + cloud.reason + ")");
    return out;
  }
  auto is_inlier = [&](const PlaneModel& m, std::size_t k, double& res) {
    res = m.n.dot(P[k]) + m.d;
    return std::abs(res) <= thr && (!use_normals || std::abs(m.n.dot(cloud.normals[k])) >= cos_n);
  };

  Rng rng(cfg.seed);
  std::vector<std::size_t> sample;
  if (int(P.size()) <= cfg.score_points)
    for (std::size_t i = 0; i < P.size(); ++i) sample.push_back(i);
  else
    for (int i = 0; i < cfg.score_points; ++i) sample.push_back(rng.below(P.size()));

  // With an expected normal and point normals, hypotheses are drawn only from points whose normal already
  // agrees: a floor that fills 10% of the view is then found as easily as one that fills 90%.
  std::vector<std::size_t> pool;
  if (check_tilt && cloud.normals.size() == P.size()) {
    for (std::size_t i = 0; i < P.size(); ++i)
      if (std::abs(cloud.normals[i].dot(expected)) >= cos_tilt) pool.push_back(i);
    if (pool.size() < 3) {
      out.reason = "no point with a normal within max_tilt_deg of the expected normal";
      return out;
    }
  }
  auto draw_index = [&]() { return pool.empty() ? rng.below(P.size()) : pool[rng.below(pool.size())]; };
  auto draw = [&]() -> const Eigen::Vector3d& { return P[draw_index()]; };
  const bool one_point = cfg.point_normal_hypotheses && cloud.normals.size() == P.size();

  PlaneModel best{Eigen::Vector3d::UnitZ(), 0};
  double best_cost = std::numeric_limits<double>::infinity();
  int best_inl = 0;
  long needed = cfg.max_iterations;
  for (int it = 0; it < cfg.max_iterations && it < needed; ++it) {
    Eigen::Vector3d n, a;
    if (one_point) {  // the plane through a point, across its normal
      const std::size_t i = draw_index();
      a = P[i];
      n = cloud.normals[i];
    } else {
      a = draw();
      const auto& b = draw();
      const auto& c = draw();
      n = (b - a).cross(c - a);
    }
    const double len = n.norm();
    if (len < 1e-9) continue;
    n /= len;
    if (check_tilt && std::abs(n.dot(expected)) < cos_tilt) continue;
    const PlaneModel m{n, -n.dot(a)};
    const auto score = detail::msac_score(
        sample, thr2, [&](std::size_t k, double& res) { return is_inlier(m, k, res); }, best_cost);
    if (score.cost < best_cost) {
      best_cost = score.cost;
      best = m;
      best_inl = score.inliers;
      needed = detail::ransac_iterations(double(score.inliers) / double(sample.size()), one_point ? 1 : 3,
                                         cfg.confidence);
    }
  }
  if (best_inl == 0) {
    out.reason = check_tilt ? "no plane within max_tilt_deg of the expected normal" : "no plane hypothesis";
    return out;
  }

  std::vector<std::size_t> inl;
  for (int round = 0; round < 2; ++round) {
    inl.clear();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < P.size(); ++k) {
      double res;
      if (is_inlier(best, k, res)) {
        inl.push_back(k);
        mean += P[k];
      }
    }
    if (inl.size() < 3) break;
    mean /= double(inl.size());
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (std::size_t k : inl) {
      const Eigen::Vector3d q = P[k] - mean;
      C.noalias() += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    Eigen::Vector3d n = es.eigenvectors().col(0);
    if (n.dot(best.n) < 0) n = -n;
    best = {n, -n.dot(mean)};
  }
  inl.clear();
  for (std::size_t k = 0; k < P.size(); ++k) {
    double res;
    if (is_inlier(best, k, res)) inl.push_back(k);
  }
  // Orientation: up, or towards the viewpoint.
  const bool flip = cfg.orient_up ? best.n.z() < 0 : best.n.dot(cfg.viewpoint) + best.d < 0;
  if (flip) best = {-best.n, -best.d};
  out.normal = best.n;
  out.d = best.d;
  out.inliers = int(inl.size());
  if (check_tilt && std::abs(best.n.dot(expected)) < cos_tilt) {
    out.reason = "refined plane tilted more than max_tilt_deg from the expected normal";
  } else if (out.inliers < cfg.min_inliers) {
    out.reason = "plane has " + std::to_string(out.inliers) + " inliers < min_inliers " +
                 std::to_string(cfg.min_inliers);
  } else {
    out.valid = true;
  }
  if (inliers_out) *inliers_out = std::move(inl);
  return out;
}

}  // namespace gf::geometry
