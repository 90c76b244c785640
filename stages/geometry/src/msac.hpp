// Shared by the RANSAC fits (cylinder_fit.cpp, plane_fit.cpp): MSAC scoring and the adaptive number of
// hypotheses.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace gf::geometry::detail {

struct MsacScore {
  double cost = 0;  // sum of squared residuals of the inliers + thr^2 per outlier (Torr & Zisserman)
  int inliers = 0;
};

// `is_inlier(k, residual)` tells whether sample point k fits the model and sets its residual.
template <class InlierTest>
MsacScore msac_score(const std::vector<std::size_t>& sample, double thr2, InlierTest&& is_inlier) {
  MsacScore s;
  for (std::size_t k : sample) {
    double res;
    if (is_inlier(k, res)) {
      s.cost += res * res;
      ++s.inliers;
    } else {
      s.cost += thr2;
    }
  }
  return s;
}

// Hypotheses needed so that, with probability `confidence`, at least one minimal sample of `k` points holds
// only inliers when a share `w` of the points are inliers; never fewer than `at_least`.
inline long ransac_iterations(double w, int k, double confidence, long at_least = 8) {
  const double miss = 1 - std::pow(w, k);
  const long n = miss <= 1e-12 ? 1 : long(std::ceil(std::log(1 - confidence) / std::log(miss)));
  return std::max(n, at_least);
}

}  // namespace gf::geometry::detail
