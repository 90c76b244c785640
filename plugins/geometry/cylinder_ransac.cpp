// cylinder_ransac node: points with normals -> cylinder (stages/geometry/cylinder_fit.hpp).
#include "graspflow/stages/geometry/cylinder_fit.hpp"

#include "common.hpp"

namespace gf {

class CylinderRansacNode final : public Stage {
 public:
  enum In { kPoints };
  enum Out { kCylinder, kSecond };

  static Contract contract() {
    Contract c{
        "cylinder_ransac",
        "Cylinder fit: two-point-plus-normals RANSAC, radial + normal-angle inlier test, Gauss-Newton "
        "refinement (yaw-only axis when axis_perpendicular_to is set). Axis, radius, length, centre of "
        "the axis segment (the grasp point), yaw, inlier ratio, arc. Outer surface only; rims and lids do "
        "not "
        "enter the radius. Refused with a reason: flat faces (a box), a sphere, too few inliers, radius."};
    c.input("points", "points", "cloud with normals (masked_cloud), world frame");
    c.output("cylinder", "cylinder", "the fit, or valid = false with a reason");
    c.output("second", "cylinder",
             "with max_cylinders 2: a second cylinder in what the first fit leaves (two cans side by side), "
             "or valid = false with the reason");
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
    c.param_double("end_trim_m", 0.01, 0, 1, "m",
                   "refinement skips inliers this close to an end (rims, lids)");
    c.param_double("min_normal_turn", 0.5, 0, 1, "",
                   "normals turning slower than this x their points around the axis: flat faces (a box)");
    c.param_double("max_faces_ratio", 0, 0, 100, "",
                   "two flat faces meeting at an edge explaining the inlier normals with <= this x the "
                   "cylinder's squared error: refused as a box's edge (0 = no test)");
    c.param_double(
        "max_taper_m", 0.003, 0, 1, "m",
        "the radius changing more than this along the axis: a bowl or a ball, not a cylinder (0 = no test)");
    c.param_double("sphere_ratio", 1.0, 0, 100, "",
                   "a sphere explaining >= this x the cylinder's points: refused as a sphere (0 = no test)");
    c.param_double(
        "profile_ratio", 1.15, 0, 100, "",
        "a wall whose radius changes along the axis explaining >= this x the cylinder's points (lids "
        "included): refused as curved along its axis, fruit (0 = no test)");
    c.param_double("max_wall_tilt", 0, 0, 10, "",
                   "the wall's normals tilting along the axis, away from its ends, at >= this x as fast as "
                   "on a sphere of its radius: refused as curved along its axis, fruit (0 = no test)");
    c.param_double("run_on_ratio", 0, 0, 100, "",
                   "the region running on past both ends of the wall with >= this x the wall's points per "
                   "40 mm: refused as part of a larger object, a handle (0 = no test)");
    c.param_int("max_faces", 0, 0, 8, "",
                "after a flat-face, inlier-share or radius refusal, take out up to this many flat faces "
                "(planes whose "
                "normals do not turn across them: a box touching the cylinder) and fit the rest (0 = never)");
    c.param_double("face_normal_angle_deg", 15, 1, 45, "deg",
                   "a face's points: normals within this of its plane's");
    c.param_int("max_cylinders", 1, 1, 2, "",
                "2: after a fit that holds, fit what it leaves too (output `second`)");
    c.param_double("min_second_share", 0.2, 0, 1, "",
                   "a second fit needs this share of the points left by the first");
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
    cfg_.end_trim_m = p.get_double("end_trim_m");
    cfg_.sphere_ratio = p.get_double("sphere_ratio");
    cfg_.min_normal_turn = p.get_double("min_normal_turn");
    cfg_.max_faces_ratio = p.get_double("max_faces_ratio");
    cfg_.max_taper_m = p.get_double("max_taper_m");
    cfg_.profile_ratio = p.get_double("profile_ratio");
    cfg_.max_wall_tilt = p.get_double("max_wall_tilt");
    cfg_.run_on_ratio = p.get_double("run_on_ratio");
    cfg_.max_faces = int(p.get_int("max_faces"));
    cfg_.face_normal_angle_deg = p.get_double("face_normal_angle_deg");
    max_cylinders_ = int(p.get_int("max_cylinders"));
    min_second_share_ = p.get_double("min_second_share");
  }

  void process(Context& ctx) override {
    const auto& points = ctx.input<Points>(kPoints);
    if (max_cylinders_ > 1) {
      auto [first, second] = geometry::fit_cylinders_in_region(points, cfg_, min_second_share_);
      ctx.output(kCylinder, std::move(first));
      ctx.output(kSecond, std::move(second));
      return;
    }
    Cylinder none;
    none.reason = "no second cylinder: max_cylinders 1";
    ctx.output(kCylinder, geometry::fit_cylinder(points, cfg_));
    ctx.output(kSecond, std::move(none));
  }

 private:
  geometry::CylinderConfig cfg_;
  int max_cylinders_ = 1;
  double min_second_share_ = 0.2;
};

void register_cylinder_ransac(Registry& r) {
  r.add<CylinderRansacNode>();
}

}  // namespace gf
