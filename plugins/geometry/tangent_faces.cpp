// tangent_faces node: cylinder, depth, camera, pose -> the cylinder, refused when flat faces continue its
// curve (the rounded edge of a box) (stages/geometry/tangent_face.hpp).
#include "graspflow/stages/geometry/tangent_face.hpp"

#include "common.hpp"

namespace gf {

class TangentFacesNode final : public Stage {
 public:
  enum In { kCylinder, kDepth, kCamera, kPose };
  enum Out { kCylinderOut };

  static Contract contract() {
    Contract c{"tangent_faces",
               "Refuse a cylinder that is the rounded edge of a box: past the ends of the arc the depth puts "
               "on it, a can's surface steps away at its outline (or is hidden by something nearer), a "
               "box's curve flows on into its faces; faces at most cross-sections refuse it. Other "
               "cylinders pass unchanged."};
    c.input("cylinder", "cylinder", "a fit (cylinder_ransac), world frame");
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.input("pose", "pose", "T_world_camera (absent: the camera frame is the world)", true);
    c.output("cylinder", "cylinder", "the fit, or valid = false with the reason");
    c.param_double("tolerance_m", 0.005, 0.0005, 0.1, "m", "a depth this close to a surface is on it");
    c.param_int("stations", 5, 1, 50, "", "cross-sections over the middle 70% of the fitted length");
    c.param_double("past_outline_frac", 0.25, 0, 5, "", "walk this many radii past the outline (>= 3 px)");
    c.param_int("min_depths", 5, 1, 1000, "", "a walk with fewer depths cannot tell");
    return c;
  }

  explicit TangentFacesNode(const Params& p) {
    cfg_.tolerance_m = p.get_double("tolerance_m");
    cfg_.stations = int(p.get_int("stations"));
    cfg_.past_outline_frac = p.get_double("past_outline_frac");
    cfg_.min_depths = int(p.get_int("min_depths"));
  }

  void process(Context& ctx) override {
    ctx.output(kCylinderOut,
               geometry::check_tangent_faces(ctx.input<Cylinder>(kCylinder),
                                             ctx.input<DepthImage>(kDepth).mat, ctx.input<Camera>(kCamera),
                                             geometry_plugin::pose_or_identity(ctx, kPose), cfg_));
  }

 private:
  geometry::TangentFaceConfig cfg_;
};

void register_tangent_faces(Registry& r) {
  r.add<TangentFacesNode>();
}

}  // namespace gf
