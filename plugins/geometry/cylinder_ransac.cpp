// cylinder_ransac node: points with normals -> cylinder (stages/geometry/cylinder_fit.hpp).
#include "graspflow/stages/geometry/cylinder_fit.hpp"

#include "common.hpp"

namespace gf {

class CylinderRansacNode final : public Stage {
 public:
  enum In { kPoints };
  enum Out { kCylinder };

  static Contract contract() {
    Contract c{
        "cylinder_ransac",
        "Cylinder fit: two-point-plus-normals RANSAC, radial + normal-angle inlier test, Gauss-Newton "
        "refinement (yaw-only axis when axis_perpendicular_to is set). Axis, radius, length, centre of "
        "the axis segment (the grasp point), yaw. Refused with a reason when radius or inliers are off."};
    c.input("points", "points", "cloud with normals (masked_cloud), world frame");
    c.output("cylinder", "cylinder", "the fit, or valid = false with a reason");
    c.param_int("max_iterations", 500, 1, 1'000'000, "",
                "RANSAC hypotheses at most (stops earlier at confidence)");
    c.param_double("distance_threshold_m", 0.008, 0.0001, 1, "m", "inlier: radial distance to the surface");
    c.param_double("normal_angle_deg", 25, 0.1, 90, "deg",
                   "inlier: normal within this of the radial direction");
    c.param_double_range("radius_range_m", 0.02, 0.10, 0.0005, 10, "m", "expected radius window");
    c.param_double("min_inlier_ratio", 0.5, 0, 1, "", "inlier share below this: not a cylinder");
    c.param_double("min_arc_deg", 60, 0, 360, "deg", "inlier normals must cover this arc around the axis");
    c.param_int("min_points", 30, 2, 10'000'000, "", "fewer points: no fit");
    c.param_double_vec(
        "axis_perpendicular_to", {0, 0, 0}, 3, "",
        "axis constrained perpendicular to this direction ([0,0,1]: lying on the floor); 0 = free");
    c.param_int("seed", 1, 0, 2'000'000'000, "", "random seed (results are deterministic per seed)");
    c.param_int("score_points", 400, 10, 1'000'000, "", "hypotheses are scored on this many sampled points");
    c.param_int("refine_points", 2000, 10, 10'000'000, "", "least squares on at most this many inliers");
    return c;
  }

  explicit CylinderRansacNode(const Params& p) {
    cfg_.max_iterations = int(p.get_int("max_iterations"));
    cfg_.distance_threshold_m = p.get_double("distance_threshold_m");
    cfg_.normal_angle_deg = p.get_double("normal_angle_deg");
    cfg_.radius_range_m = p.get_double_range("radius_range_m");
    cfg_.min_inlier_ratio = p.get_double("min_inlier_ratio");
    cfg_.min_arc_deg = p.get_double("min_arc_deg");
    cfg_.min_points = int(p.get_int("min_points"));
    cfg_.axis_perpendicular_to = geometry_plugin::vec3(p, "axis_perpendicular_to");
    cfg_.seed = std::uint64_t(p.get_int("seed"));
    cfg_.score_points = int(p.get_int("score_points"));
    cfg_.refine_points = int(p.get_int("refine_points"));
  }

  void process(Context& ctx) override {
    ctx.output(kCylinder, geometry::fit_cylinder(ctx.input<Points>(kPoints), cfg_));
  }

 private:
  geometry::CylinderConfig cfg_;
};

void register_cylinder_ransac(Registry& r) {
  r.add<CylinderRansacNode>();
}

}  // namespace gf
