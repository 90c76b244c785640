#include "graspflow/mission/scan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gf::mission {
namespace {

// Centres along [lo, hi] so that footprints of width f spaced at most s apart cover it.
std::vector<double> centres(double lo, double hi, double f, double s) {
  const double len = hi - lo;
  if (len <= f) return {(lo + hi) / 2};
  const int n = int(std::ceil((len - f) / s - 1e-9)) + 1;
  const double step = (len - f) / double(n - 1);
  std::vector<double> c;
  for (int i = 0; i < n; ++i) c.push_back(lo + f / 2 + step * i);
  return c;
}

}  // namespace

ScanPlan plan_lawnmower(const ScanConfig& cfg) {
  const auto& a = cfg.area;
  if (!(a[2] > a[0]) || !(a[3] > a[1]))
    throw std::invalid_argument(
        "scan: scan_area must be [xmin, ymin, xmax, ymax] with xmax > xmin, ymax > ymin");
  if (!(cfg.overlap >= 0 && cfg.overlap <= 0.9))
    throw std::invalid_argument("scan: overlap must lie in [0, 0.9]");
  const double h = cfg.altitude_m - cfg.coverage_height_m;
  if (!(h > 0)) throw std::invalid_argument("scan: scan_altitude_m must lie above the highest support");
  ScanPlan plan;
  plan.footprint_m = {cfg.height_px / cfg.fy * h, cfg.width_px / cfg.fx * h};
  plan.spacing_m = plan.footprint_m * (1 - cfg.overlap);
  auto xs = centres(a[0], a[2], plan.footprint_m.x(), plan.spacing_m.x());
  auto ys = centres(a[1], a[3], plan.footprint_m.y(), plan.spacing_m.y());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    for (std::size_t j = 0; j < ys.size(); ++j) {
      double y = (i % 2 == 0) ? ys[j] : ys[ys.size() - 1 - j];
      plan.windows.emplace_back(xs[i], y);
    }
  }
  return plan;
}

}  // namespace gf::mission
