// median_depth: the median of the valid depth pixels inside a centred region of interest.
// A complete stage plugin in one file: the algorithm (a plain function), the adapter, the entry point.
#include <algorithm>
#include <cmath>
#include <vector>

#include "graspflow/core/graspflow.hpp"
#include "graspflow/plugins/types.hpp"

namespace custom {

// The algorithm: plain data in, plain data out. NaN when the region holds no valid depth.
double median_depth(const cv::Mat& depth_m, double roi_frac) {
  const int w = std::max(1, int(depth_m.cols * roi_frac)), h = std::max(1, int(depth_m.rows * roi_frac));
  const cv::Rect roi((depth_m.cols - w) / 2, (depth_m.rows - h) / 2, w, h);
  std::vector<float> v;
  v.reserve(std::size_t(w) * std::size_t(h));
  for (int r = roi.y; r < roi.y + roi.height; ++r)
    for (int c = roi.x; c < roi.x + roi.width; ++c)
      if (float z = depth_m.at<float>(r, c); std::isfinite(z) && z > 0) v.push_back(z);
  if (v.empty()) return std::nan("");
  auto mid = v.begin() + long(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The adapter: ports, params, and a call.
class MedianDepth final : public gf::Stage {
 public:
  enum In { kDepth };
  enum Out { kMedian };
  static gf::Contract contract() {
    gf::Contract c{"median_depth",
                   "Median of the valid depth pixels in a centred region (metres; NaN if none)"};
    c.input("depth", "depth_image", "depth in metres, NaN = missing");
    c.output("median_m", "double", "median depth of the region");
    c.param_double("roi_frac", 1.0, 0.01, 1.0, "",
                   "side of the centred region as a fraction of the image side");
    return c;
  }
  explicit MedianDepth(const gf::Params& p) : roi_frac_(p.get_double("roi_frac")) {}
  void process(gf::Context& ctx) override {
    ctx.output(kMedian, median_depth(ctx.input<gf::DepthImage>(kDepth).mat, roi_frac_));
  }

 private:
  double roi_frac_;
};

void register_stages(gf::Registry* r) {
  r->add<MedianDepth>();
}

}  // namespace custom

GF_PLUGIN("custom", "1.0.0", custom::register_stages)
