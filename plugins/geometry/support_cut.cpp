// support_cut node: mask, blobs, depth, camera -> the mask without the flat surfaces larger than any object
// (stages/geometry/support_cut.hpp).
#include "graspflow/stages/geometry/support_cut.hpp"

#include "common.hpp"

namespace gf {

class SupportCutNode final : public Stage {
 public:
  enum In { kMask, kBlobs, kDepth, kCamera };
  enum Out { kCut };
  static Contract contract() {
    Contract c{"support_cut",
               "Take the flat surfaces larger than any object out of a colour mask (a table, shelf, floor or "
               "wall of the object's colour), so an object standing or lying on one becomes its own region: "
               "in each blob longer than max_object_m, planes whose inliers span more than max_object_m lose "
               "their pixels (near the plane, normal along it); blobs no longer than that are untouched."};
    c.input("mask", "mask", "the colour mask");
    c.input("blobs", "blobs", "the mask's blobs");
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.output("mask", "mask", "the mask without the supports");
    c.param_double("max_object_m", 0.3, 0.01, 100, "m",
                   "no object is larger: a wider flat surface is a support");
    c.param_double("distance_threshold_m", 0.01, 0.0001, 1, "m",
                   "a support's pixels lie this near its plane...");
    c.param_double("distance_per_m2", 0.004, 0, 1, "", "... or within this x depth^2 (1/m; disparity steps)");
    c.param_double("normal_angle_deg", 60, 1, 90, "deg", "and their depth normal within this of the plane's");
    c.param_double("normal_step_m", 0.03, 0.001, 1, "m", "the normal's difference step on the surface");
    c.param_int("max_planes", 3, 1, 16, "", "planes fitted per blob (a table top and two of its sides)");
    c.param_double("min_width_m", 0.02, 0, 1, "m",
                   "what is left of a cut blob narrower than this is its edge");
    c.param_double("min_support_width_m", 0.1, 0, 10, "m",
                   "a support is this wide somewhere along max_object_m of it (a row of box tops joined by "
                   "the top strips of cans lying at their height is not)");
    c.param_int("min_keep_px", 150, 1, 100'000'000, "px",
                "pieces of a cut blob smaller than this are specks");
    c.param_int("stride_px", 2, 1, 64, "px", "the plane fit's sample (the cut visits every pixel)");
    return c;
  }
  explicit SupportCutNode(const Params& p) {
    cfg_.max_object_m = p.get_double("max_object_m");
    cfg_.distance_threshold_m = p.get_double("distance_threshold_m");
    cfg_.distance_per_m2 = p.get_double("distance_per_m2");
    cfg_.normal_angle_deg = p.get_double("normal_angle_deg");
    cfg_.normal_step_m = p.get_double("normal_step_m");
    cfg_.max_planes = int(p.get_int("max_planes"));
    cfg_.min_width_m = p.get_double("min_width_m");
    cfg_.min_support_width_m = p.get_double("min_support_width_m");
    cfg_.min_keep_px = int(p.get_int("min_keep_px"));
    cfg_.stride_px = int(p.get_int("stride_px"));
  }
  void process(Context& ctx) override {
    ctx.output(kCut,
               Mask{geometry::support_cut(ctx.input<Mask>(kMask).mat, ctx.input<Blobs>(kBlobs),
                                          ctx.input<DepthImage>(kDepth).mat, ctx.input<Camera>(kCamera), cfg_)
                        .mask});
  }

 private:
  geometry::SupportCutConfig cfg_;
};

void register_support_cut(Registry& r) {
  r.add<SupportCutNode>();
}

}  // namespace gf
