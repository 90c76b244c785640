// plane_ransac node: points -> support plane (stages/geometry/plane_fit.hpp).
#include "graspflow/stages/geometry/plane_fit.hpp"

#include "common.hpp"

namespace gf {

class PlaneRansacNode final : public Stage {
 public:
  enum In { kPoints, kPose };
  enum Out { kPlane };

  static Contract contract() {
    Contract c{"plane_ransac",
               "Support plane: 3-point RANSAC and a least-squares refit on the inliers; the normal points "
               "towards the camera (or up). Optionally constrained near an expected normal."};
    c.input("points", "points", "cloud, world frame (normals used when normal_angle_deg > 0)");
    c.input("pose", "pose", "camera pose: the normal is oriented towards the camera (absent: the origin)",
            true);
    c.output("plane", "plane", "the plane, or valid = false with a reason");
    c.param_double("distance_threshold_m", 0.01, 0.0001, 1, "m", "inlier: distance to the plane");
    c.param_int("max_iterations", 300, 1, 1'000'000, "",
                "RANSAC hypotheses at most (stops earlier at confidence)");
    c.param_double("normal_angle_deg", 0, 0, 90, "deg",
                   "inlier: normal within this of the plane's (0 = not tested)");
    c.param_double_vec("expected_normal", {0, 0, 0}, 3, "",
                       "plane normal near this direction ([0,0,0] = any)");
    c.param_double("max_tilt_deg", 90, 0, 90, "deg", "largest angle between the normal and expected_normal");
    c.param_choice("orient", "camera", {"camera", "up"}, "normal towards the camera, or towards +z");
    c.param_int("min_inliers", 100, 3, 100'000'000, "", "fewer inliers: no plane");
    c.param_int("seed", 1, 0, 2'000'000'000, "", "random seed (results are deterministic per seed)");
    return c;
  }

  explicit PlaneRansacNode(const Params& p) {
    cfg_.distance_threshold_m = p.get_double("distance_threshold_m");
    cfg_.max_iterations = int(p.get_int("max_iterations"));
    cfg_.normal_angle_deg = p.get_double("normal_angle_deg");
    cfg_.expected_normal = geometry_plugin::vec3(p, "expected_normal");
    cfg_.max_tilt_deg = p.get_double("max_tilt_deg");
    cfg_.orient_up = p.get_string("orient") == "up";
    cfg_.min_inliers = int(p.get_int("min_inliers"));
    cfg_.seed = std::uint64_t(p.get_int("seed"));
  }

  void process(Context& ctx) override {
    geometry::PlaneConfig cfg = cfg_;
    cfg.viewpoint = geometry_plugin::pose_or_identity(ctx, kPose).translation();
    ctx.output(kPlane, geometry::fit_plane(ctx.input<Points>(kPoints), cfg));
  }

 private:
  geometry::PlaneConfig cfg_;
};

void register_plane_ransac(Registry& r) {
  r.add<PlaneRansacNode>();
}

}  // namespace gf
