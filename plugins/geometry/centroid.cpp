// centroid node: blob (or mask), depth, camera, pose -> mean world point of the region's depth pixels
// (stages/geometry/back_project.hpp).
#include <stdexcept>

#include "graspflow/stages/geometry/back_project.hpp"

#include "common.hpp"

namespace gf {

class CentroidNode final : public Stage {
 public:
  enum In { kBlobs, kMask, kDepth, kCamera, kPose };
  enum Out { kPoint };

  static Contract contract() {
    Contract c{
        "centroid",
        "Mean of the world points of the valid depth pixels inside the selected blob's contour (or a "
        "mask): the visible surface's centroid, 2r/pi off a cylinder's axis. Reason when too few pixels."};
    c.input("blobs", "blobs", "blobs; blob_index selects one (connect blobs or mask)", true);
    c.input("mask", "mask", "region mask, used when blobs is not connected", true);
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.input("pose", "pose", "T_world_camera (absent: the camera frame is the world)", true);
    c.output("point", "point", "the centroid, or valid = false with a reason");
    c.param_int("blob_index", 0, 0, 1000, "", "which blob (0 = the largest)");
    c.param_int("min_points", 20, 1, 10'000'000, "", "fewer valid depth pixels in the region: no centroid");
    return c;
  }

  explicit CentroidNode(const Params& p)
      : index_(int(p.get_int("blob_index"))), cfg_{int(p.get_int("min_points"))} {}

  void process(Context& ctx) override {
    const cv::Mat& depth = ctx.input<DepthImage>(kDepth).mat;
    const Camera& cam = ctx.input<Camera>(kCamera);
    const auto T = geometry_plugin::pose_or_identity(ctx, kPose);
    if (ctx.has(kBlobs))
      ctx.output(kPoint, geometry::centroid(ctx.input<Blobs>(kBlobs), index_, depth, cam, T, cfg_));
    else if (ctx.has(kMask))
      ctx.output(kPoint, geometry::centroid(ctx.input<Mask>(kMask).mat, depth, cam, T, cfg_));
    else
      throw std::invalid_argument("centroid needs its `blobs` or its `mask` input connected");
  }

 private:
  int index_;
  geometry::CentroidConfig cfg_;
};

void register_centroid(Registry& r) {
  r.add<CentroidNode>();
}

}  // namespace gf
