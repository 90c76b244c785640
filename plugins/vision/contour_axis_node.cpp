// contour_axis node: stages/vision/contour_axis.hpp.
#include "graspflow/stages/vision/contour_axis.hpp"

#include "graspflow/core/stage.hpp"
#include "nodes.hpp"

namespace gf::vision {
namespace {

class ContourAxisNode final : public Stage {
 public:
  enum In { kBlobs, kCamera, kPose };
  enum Out { kYaw, kCylinder };
  static Contract contract() {
    Contract c{"contour_axis",
               "Yaw of a lying cylinder from the principal (second-moment) axis of its blob; in the world "
               "when camera and pose are connected (axis ends projected onto z = axis_height_m)."};
    c.input("blobs", "blobs", "blobs from blob_detect");
    c.input("camera", "camera", "intrinsics, for the world yaw", true);
    c.input("pose", "pose", "T_world_camera, for the world yaw", true);
    c.output("yaw_deg", "double", "world yaw (image yaw without camera/pose) in (-90, 90]; NaN when refused");
    c.output("cylinder", "cylinder",
             "axis, centre, silhouette length and radius on the plane; valid, reason");
    c.param_int("blob_index", 0, 0, 1000, "", "which blob (0 = largest)");
    c.param_double("axis_height_m", 0.04, -100, 100, "m",
                   "world z of the plane the axis lies in (r of a lying cylinder)");
    c.param_double("min_elongation", 1.5, 1, 100, "",
                   "refuse blobs whose major / minor extent is below this");
    return c;
  }
  explicit ContourAxisNode(const Params& p)
      : cfg_{int(p.get_int("blob_index")), p.get_double("axis_height_m"), p.get_double("min_elongation")} {}
  void process(Context& ctx) override {
    const Camera* cam = ctx.has(kCamera) ? &ctx.input<Camera>(kCamera) : nullptr;
    const Pose* pose = ctx.has(kPose) ? &ctx.input<Pose>(kPose) : nullptr;
    AxisResult r = contour_axis(ctx.input<Blobs>(kBlobs), cfg_, cam, pose);
    ctx.output(kYaw, r.yaw_deg);
    ctx.output(kCylinder, std::move(r.cylinder));
  }

 private:
  AxisConfig cfg_;
};

}  // namespace
void register_contour_axis(Registry& r) {
  r.add<ContourAxisNode>();
}
}  // namespace gf::vision
