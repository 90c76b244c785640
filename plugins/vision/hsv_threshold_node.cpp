// hsv_threshold node: stages/vision/hsv_threshold.hpp.
#include "graspflow/stages/vision/hsv_threshold.hpp"

#include "graspflow/core/stage.hpp"
#include "graspflow/stages/types.hpp"
#include "nodes.hpp"

namespace gf::vision {
namespace {

class HsvThresholdNode final : public Stage {
 public:
  enum In { kImage };
  enum Out { kMask };
  static Contract contract() {
    Contract c{
        "hsv_threshold",
        "HSV box threshold, exactly cv::cvtColor(RGB2HSV) + cv::inRange; the hue range may wrap around "
        "180 (red: [170, 10])."};
    c.input("image", "rgb_image", "colour image, RGB order");
    c.output("mask", "mask", "255 where the pixel's HSV lies inside the box");
    c.param_int_range("hue", 170, 10, 0, 179, "", "hue range [lo, hi] in OpenCV units 0-179; lo > hi wraps",
                      false);
    c.param_int_range("saturation", 120, 255, 0, 255, "", "saturation range [lo, hi], 0-255");
    c.param_int_range("value", 70, 255, 0, 255, "", "value (brightness) range [lo, hi], 0-255");
    return c;
  }
  explicit HsvThresholdNode(const Params& p)
      : threshold_(
            HsvConfig{p.get_int_range("hue"), p.get_int_range("saturation"), p.get_int_range("value")}) {}
  void process(Context& ctx) override {
    ctx.output(kMask, Mask{threshold_.apply(ctx.input<RgbImage>(kImage).mat)});
  }

 private:
  HsvThreshold threshold_;
};

}  // namespace
void register_hsv_threshold(Registry& r) {
  r.add<HsvThresholdNode>();
}
}  // namespace gf::vision
