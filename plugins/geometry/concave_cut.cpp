// concave_cut node: mask, depth, camera -> the mask without the concave creases where two objects meet
// (stages/geometry/concave_cut.hpp).
#include "graspflow/stages/geometry/concave_cut.hpp"

#include "common.hpp"

namespace gf {

class ConcaveCutNode final : public Stage {
 public:
  enum In { kMask, kDepth, kCamera };
  enum Out { kCut };
  static Contract contract() {
    Contract c{"concave_cut",
               "Take the concave creases out of a mask, where two objects meet (a can against a box, beside "
               "a can or on one): every surface of one object seen from outside is convex or flat, so where "
               "the depth normals either side of a pixel turn towards each other by more than crease_deg, "
               "its pixels go and the two become regions of their own."};
    c.input("mask", "mask", "the colour mask");
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.output("mask", "mask", "the mask without the creases");
    c.param_double("gap_m", 0.015, 0.001, 1, "m", "the normals compared lie this far either side");
    c.param_double("normal_step_m", 0.01, 0.001, 1, "m", "the depth normals' difference step");
    c.param_double("crease_deg", 40, 1, 179, "deg", "a valley sharper than this is cut");
    c.param_int("stride_px", 2, 1, 16, "px", "pixels tested; each clears its stride x stride cell");
    return c;
  }
  explicit ConcaveCutNode(const Params& p) {
    cfg_.gap_m = p.get_double("gap_m");
    cfg_.normal_step_m = p.get_double("normal_step_m");
    cfg_.crease_deg = p.get_double("crease_deg");
    cfg_.stride_px = int(p.get_int("stride_px"));
  }
  void process(Context& ctx) override {
    ctx.output(kCut, Mask{geometry::concave_cut(ctx.input<Mask>(kMask).mat, ctx.input<DepthImage>(kDepth).mat,
                                                ctx.input<Camera>(kCamera), cfg_)
                              .mask});
  }

 private:
  geometry::ConcaveCutConfig cfg_;
};

void register_concave_cut(Registry& r) {
  r.add<ConcaveCutNode>();
}

}  // namespace gf
