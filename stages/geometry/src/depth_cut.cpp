#include "graspflow/stages/geometry/depth_cut.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspflow/stages/geometry/pinhole.hpp"

namespace gf::geometry {

cv::Mat depth_cut(const cv::Mat& mask, const cv::Mat& depth, const DepthCutConfig& cfg) {
  if (mask.type() != CV_8UC1 || depth.type() != CV_32FC1 || mask.size() != depth.size())
    throw std::invalid_argument(
        "depth_cut: needs a CV_8UC1 mask and a CV_32FC1 depth image of one size (mask " +
        std::to_string(mask.cols) + "x" + std::to_string(mask.rows) + " type " + std::to_string(mask.type()) +
        ", depth " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) + " type " +
        std::to_string(depth.type()) + ")");
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  const int W = mask.cols, H = mask.rows;
  // Only the mask's pixels (a few percent of the image).
  std::vector<cv::Point> on;
  mask_pixels(mask, on);
  for (const cv::Point& p : on) {
    const int u = p.x, v = p.y;
    const float zc = depth.ptr<float>(v)[u];
    if (!std::isfinite(zc)) continue;
    const double thr = cfg.max_jump_m + cfg.jump_per_m * zc;
    auto jump = [&](int du, int dv) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= W || vv >= H || !mask.ptr<uchar>(vv)[uu]) return false;
      const float n = depth.ptr<float>(vv)[uu];
      return std::isfinite(n) && std::abs(n - zc) > thr;
    };
    if (!jump(-1, 0) && !jump(1, 0) && !jump(0, -1) && !jump(0, 1)) out.ptr<uchar>(v)[u] = 255;
  }
  return out;
}

}  // namespace gf::geometry
