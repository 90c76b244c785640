// pose_estimator node: class, cylinder, plane_edge, centroid, verdict -> grasp
// (stages/grasp/pose_estimator.hpp).
#include "graspflow/stages/grasp/pose_estimator.hpp"
#include "graspflow/core/graspflow.hpp"
#include "graspflow/plugins/types.hpp"

namespace gf {

class PoseEstimatorNode final : public Stage {
 public:
  enum In { kClass, kCylinder, kPlaneEdge, kCentroid, kVerdict, kPose, kPoints };
  enum Out { kGrasp };

  static Contract contract() {
    Contract c{
        "pose_estimator",
        "Grasp mode (top / side / none), grasp point and approach pose. Lying + valid cylinder: top grasp "
        "at the centre of the axis segment, gripper yaw along the axis. Standing + feasible plane edge: "
        "side grasp on the object's axis (cylinder, else the visible centroid pushed back onto the axis), "
        "approach from the plane edge. Otherwise none, with the reason."};
    c.input("class", "blob_class", "lying / standing decision of the selected blob");
    c.input("cylinder", "cylinder", "fitted cylinder (top grasp; side grasp when valid)", true);
    c.input("plane_edge", "plane_edge", "support edge and side-approach pose (side grasp)", true);
    c.input("centroid", "point", "centroid of the visible surface (consistency check; side fallback)", true);
    c.input("verdict", "verdict", "verify's decision; a refusal refuses the grasp", true);
    c.input("pose", "pose", "camera pose: sharpens the side fallback's push from centroid to axis", true);
    c.input("points", "points",
            "the object's cloud with normals: its top cap locates a standing object's axis", true);
    c.output("grasp", "grasp", "the plan, or mode none with a reason");
    c.param_double("object_radius_m", 0.04, 0.005, 0.5, "m", "expected cylinder radius");
    c.param_double("radius_tolerance_m", 0.01, 0.0005, 0.2, "m",
                   "refuse a cylinder whose radius differs from object_radius_m by more than this");
    c.param_double("max_axis_tilt_deg", 15, 0, 90, "deg",
                   "lying: axis within this of horizontal; standing: of vertical (else the fit is refused)");
    c.param_double("approach_height_m", 0.30, 0, 5, "m",
                   "top grasp: approach pose this far above the grasp point");
    c.param_double("max_centroid_offset_m", 0.15, 0.01, 5, "m",
                   "refuse a cylinder centre further than this from the centroid (fit on something else)");
    c.param_double("cap_normal_deg", 20, 0, 90, "deg",
                   "side grasp: cloud points with a normal this close to +z form the cap");
    c.param_int("min_cap_points", 30, 1, 10'000'000, "", "side grasp: fewer cap points than this: no cap");
    return c;
  }

  explicit PoseEstimatorNode(const Params& p)
      : cfg_{p.get_double("object_radius_m"), p.get_double("radius_tolerance_m"),
             p.get_double("max_axis_tilt_deg"), p.get_double("approach_height_m"),
             p.get_double("max_centroid_offset_m")} {}

  void process(Context& ctx) override {
    PoseEstimatorInputs in;
    in.cls = ctx.input<BlobClass>(kClass);
    if (ctx.has(kCylinder)) in.cylinder = ctx.input<Cylinder>(kCylinder);
    if (ctx.has(kPlaneEdge)) in.plane_edge = ctx.input<PlaneEdge>(kPlaneEdge);
    if (ctx.has(kCentroid)) in.centroid = ctx.input<WorldPoint>(kCentroid);
    if (ctx.has(kVerdict)) in.verdict = ctx.input<Verdict>(kVerdict);
    if (ctx.has(kPose)) in.camera_position = ctx.input<Pose>(kPose).T_world_camera.translation();
    if (ctx.has(kPoints)) in.object_cloud = &ctx.input<Points>(kPoints);
    ctx.output(kGrasp, estimate_grasp(in, cfg_));
  }

 private:
  PoseEstimatorConfig cfg_;
};

void register_pose_estimator(Registry& r) {
  r.add<PoseEstimatorNode>();
}

}  // namespace gf
