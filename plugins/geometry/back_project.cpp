// back_project node: blobs, depth, camera, pose -> one world point per blob centre
// (stages/geometry/back_project.hpp).
#include "graspflow/stages/geometry/back_project.hpp"

#include "common.hpp"

namespace gf {

class BackProjectNode final : public Stage {
 public:
  enum In { kBlobs, kDepth, kCamera, kPose };
  enum Out { kPoints };

  static Contract contract() {
    Contract c{
        "back_project",
        "Blob centres to 3D world points: median depth of the blob's inner pixels in a window around each "
        "centre (the nearest inner pixel when the centre lies off the blob), pinhole inverse "
        "X = (u-cx) z/fx, Y = (v-cy) z/fy, then T_world_camera. A blob without depth gets valid = false."};
    c.input("blobs", "blobs", "blobs whose centres to locate");
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.input("pose", "pose", "T_world_camera (absent: the camera frame is the world)", true);
    c.output("points", "points", "one world point per blob, in blob order, with validity");
    c.param_int("window_px", 2, 0, 50, "px", "half-size of the median depth window around the centre");
    return c;
  }

  explicit BackProjectNode(const Params& p) : cfg_{int(p.get_int("window_px"))} {}

  void process(Context& ctx) override {
    ctx.output(kPoints, geometry::back_project(ctx.input<Blobs>(kBlobs), ctx.input<DepthImage>(kDepth).mat,
                                               ctx.input<Camera>(kCamera),
                                               geometry_plugin::pose_or_identity(ctx, kPose), cfg_));
  }

 private:
  geometry::BackProjectConfig cfg_;
};

void register_back_project(Registry& r) {
  r.add<BackProjectNode>();
}

}  // namespace gf
