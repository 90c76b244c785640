// Shared by the RANSAC fits (cylinder_fit.cpp, plane_fit.cpp): MSAC scoring and the adaptive number of
// hypotheses.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace gf::geometry::detail {

struct MsacScore {
  double cost = 0;  // sum of squared residuals of the inliers + thr^2 per outlier (Torr & Zisserman)
  int inliers = 0;
};

// `is_inlier(k, residual)` tells whether sample point k fits the model and sets its residual. The cost only
// grows point by point, so once it reaches `bound` (the best hypothesis's, which a new one must be below)
// the hypothesis has lost: scoring stops there, and the partial score returned is not below the bound.
// The points are summed in the same order either way, so a hypothesis scored to the end gets the same cost.
template <class InlierTest>
MsacScore msac_score(const std::vector<std::size_t>& sample, double thr2, InlierTest&& is_inlier,
                     double bound = std::numeric_limits<double>::infinity()) {
  MsacScore s;
  const std::size_t n = sample.size();
  for (std::size_t i = 0; i < n;) {
    // 16 points between looks at the bound: the test itself costs more than the comparison, but a branch
    // per point would break the loop's flow for the rare early stop.
    for (const std::size_t end = std::min(n, i + 16); i < end; ++i) {
      double res;
      if (is_inlier(sample[i], res)) {
        s.cost += res * res;
        ++s.inliers;
      } else {
        s.cost += thr2;
      }
    }
    if (s.cost >= bound) break;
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
