// outline_fit node: cylinder, colour mask, depth, camera, pose -> the cylinder with its axis point and
// radius fitted to its depth and its colour outline (stages/geometry/outline_fit.hpp).
#include "graspflow/stages/geometry/outline_fit.hpp"

#include "common.hpp"

namespace gf {

class OutlineFitNode final : public Stage {
 public:
  enum In { kCylinder, kMask, kDepth, kCamera, kPose };
  enum Out { kCylinderOut };

  static Contract contract() {
    Contract c{"outline_fit",
               "Fit a cylinder's axis point and radius to its depth and its limbs together: where the "
               "surface turns away, the line of sight is tangent to it and the colour outline is sharp, "
               "which a narrow arc of depth (a can half hidden) cannot tell. Refused when the outline and "
               "the depth disagree; unchanged when too few limbs show."};
    c.input("cylinder", "cylinder", "a fit (cylinder_ransac), world frame");
    c.input("mask", "mask", "the object's colour mask, before any depth test (a limb has no depth)");
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the images");
    c.input("pose", "pose", "T_world_camera (absent: the camera frame is the world)", true);
    c.output("cylinder", "cylinder", "the fit, refined, or valid = false with the reason");
    c.param_int("stations", 9, 1, 100, "", "cross-sections over the middle 70% of the fitted length");
    c.param_double("search_frac", 0.5, 0.05, 5, "", "look for a limb this many radii either side (>= 4 px)");
    c.param_double("pixel_sigma_px", 1.0, 0.05, 20, "px", "a limb's position noise in the colour image");
    c.param_double("point_tolerance_m", 0.006, 0.0005, 0.1, "m", "a depth point this close to the surface");
    c.param_int("stride_px", 2, 1, 16, "", "depth points: every n-th pixel of the mask, both ways");
    c.param_double("end_trim_m", 0.01, 0, 1, "m", "depth points: not this close to either end (lids)");
    c.param_int("min_limbs", 2, 1, 1000, "", "fewer limbs found: the fit passes unchanged");
    c.param_double("max_limb_px", 2.5, 0.1, 100, "px",
                   "limbs this far out or in of the joint fit (median per side, mean of the sides): refused, "
                   "outline and depth disagree");
    c.param_int("rounds", 3, 1, 20, "", "limbs and points found again around each new fit");
    return c;
  }

  explicit OutlineFitNode(const Params& p) {
    cfg_.stations = int(p.get_int("stations"));
    cfg_.search_frac = p.get_double("search_frac");
    cfg_.pixel_sigma_px = p.get_double("pixel_sigma_px");
    cfg_.point_tolerance_m = p.get_double("point_tolerance_m");
    cfg_.stride_px = int(p.get_int("stride_px"));
    cfg_.end_trim_m = p.get_double("end_trim_m");
    cfg_.min_limbs = int(p.get_int("min_limbs"));
    cfg_.max_limb_px = p.get_double("max_limb_px");
    cfg_.rounds = int(p.get_int("rounds"));
  }

  void process(Context& ctx) override {
    ctx.output(kCylinderOut,
               geometry::refine_with_outline(ctx.input<Cylinder>(kCylinder), ctx.input<Mask>(kMask).mat,
                                             ctx.input<DepthImage>(kDepth).mat, ctx.input<Camera>(kCamera),
                                             geometry_plugin::pose_or_identity(ctx, kPose), cfg_));
  }

 private:
  geometry::OutlineConfig cfg_;
};

void register_outline_fit(Registry& r) {
  r.add<OutlineFitNode>();
}

}  // namespace gf
