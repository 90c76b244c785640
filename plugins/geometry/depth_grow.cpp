// depth_grow node: cylinder, depth, camera, pose -> the cylinder refitted to its whole wall in depth, not
// only to the part its colour shows (stages/geometry/depth_grow.hpp).
#include "graspflow/stages/geometry/depth_grow.hpp"

#include "common.hpp"

namespace gf {

class DepthGrowNode final : public Stage {
 public:
  enum In { kCylinder, kDepth, kCamera, kPose };
  enum Out { kCylinderOut };

  static Contract contract() {
    Contract c{"depth_grow",
               "Refit a cylinder's axis and radius to every depth point on its wall near it, not only its "
               "colour's: a can red on part of its label shows the rest of its wall in depth. The band along "
               "the axis (centre, length) stays the input's. Unchanged when the wall is not this cylinder's "
               "alone (too few points, the axis turning or the radius changing too far)."};
    c.input("cylinder", "cylinder", "a fit (cylinder_ransac, tangent_faces), world frame");
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.input("pose", "pose", "T_world_camera (absent: the camera frame is the world)", true);
    c.output("cylinder", "cylinder", "the refit (axis, radius, inliers, rms), or the input unchanged");
    c.param_double("gate_m", 0.004, 0.0005, 0.1, "m",
                   "a depth point this close to the surface (first round)");
    c.param_double("normal_angle_deg", 20, 1, 90, "deg", "... with its normal within this of the surface's");
    c.param_double("reach_m", 0.03, 0, 1, "m", "each round seeks the wall this far past either end");
    c.param_double("max_gap_m", 0.01, 0.001, 1, "m", "the length ends at the first gap this long");
    c.param_int("rounds", 4, 1, 20, "", "points gathered again around each new fit");
    c.param_int("stride_px", 2, 1, 16, "", "every n-th pixel of the box, both ways");
    c.param_double("normal_step_m", 0.008, 0.001, 0.1, "m", "the normals' neighbour distance on the surface");
    c.param_int("min_points", 40, 5, 100000, "", "fewer points on the wall: unchanged");
    c.param_double("max_turn_deg", 20, 0, 90, "deg", "a refit turning the axis further: unchanged");
    c.param_double("max_radius_change", 0.25, 0, 10, "", "... or changing the radius by more (fraction)");
    return c;
  }

  explicit DepthGrowNode(const Params& p) {
    cfg_.gate_m = p.get_double("gate_m");
    cfg_.normal_angle_deg = p.get_double("normal_angle_deg");
    cfg_.reach_m = p.get_double("reach_m");
    cfg_.max_gap_m = p.get_double("max_gap_m");
    cfg_.rounds = int(p.get_int("rounds"));
    cfg_.stride_px = int(p.get_int("stride_px"));
    cfg_.normal_step_m = p.get_double("normal_step_m");
    cfg_.min_points = int(p.get_int("min_points"));
    cfg_.max_turn_deg = p.get_double("max_turn_deg");
    cfg_.max_radius_change = p.get_double("max_radius_change");
  }

  void process(Context& ctx) override {
    ctx.output(kCylinderOut,
               geometry::grow_on_depth(ctx.input<Cylinder>(kCylinder), ctx.input<DepthImage>(kDepth).mat,
                                       ctx.input<Camera>(kCamera),
                                       geometry_plugin::pose_or_identity(ctx, kPose), cfg_));
  }

 private:
  geometry::GrowConfig cfg_;
};

void register_depth_grow(Registry& r) {
  r.add<DepthGrowNode>();
}

}  // namespace gf
