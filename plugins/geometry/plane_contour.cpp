// plane_contour node: depth, blob, camera, pose, plane -> plane_edge (stages/geometry/plane_contour.hpp).
#include "graspflow/stages/geometry/plane_contour.hpp"

#include "common.hpp"

namespace gf {

class PlaneContourNode final : public Stage {
 public:
  enum In { kDepth, kBlobs, kCamera, kPose, kPlane, kObject };
  enum Out { kPlaneEdge };

  static Contract contract() {
    Contract c{"plane_contour",
               "Support edge nearest the object: depth thresholded at the support height, border following, "
               "nearest edge point (the image border is not an edge), world-frame horizontal distance, "
               "side-grasp feasibility distance_m <= d_max_m, approach pose facing the object."};
    c.input("depth", "depth_image", "registered depth, metres, NaN = missing");
    c.input("blobs", "blobs", "blobs; blob_index selects the object");
    c.input("camera", "camera", "intrinsics of the depth image");
    c.input("pose", "pose", "T_world_camera (absent: the camera frame is the world)", true);
    c.input("plane", "plane", "support plane (plane_ransac); absent or invalid: height from params", true);
    c.input("object", "point", "object position (e.g. centroid); absent: the back-projected blob centre",
            true);
    c.output("plane_edge", "plane_edge", "edge point, distance, feasibility, approach pose, or a reason");
    c.param_int("blob_index", 0, 0, 1000, "", "which blob (0 = the largest)");
    c.param_double("height_tolerance_m", 0.015, 0.0005, 1, "m",
                   "support pixels: within this of the support plane");
    c.param_bool("auto_support_height", true,
                 "without a plane: support height from a ring around the object");
    c.param_double("support_height_m", 0, -100, 100, "m", "support height when auto_support_height is false");
    c.param_double("d_max_m", 0.15, 0, 5, "m", "side grasp feasible when the edge is at most this far");
    c.param_double("approach_distance_m", 0.7, 0, 10, "m", "approach pose this far out from the edge");
    c.param_int("window_px", 2, 0, 50, "px", "half-size of the median depth window at the object centre");
    c.param_int("ring_px", 12, 2, 200, "px", "ring width around the blob for the automatic support height");
    c.param_int("cleanup_px", 2, 0, 20, "px", "radius of the close + open on the support mask (0 = none)");
    c.param_double("line_fit_radius_m", 0.10, 0, 5, "m",
                   "straight-edge line fit around the nearest edge point (0 = none)");
    c.param_double("line_fit_max_rms_m", 0.003, 0, 1, "m", "the edge counts as straight below this fit rms");
    c.param_int("min_support_px", 200, 1, 10'000'000, "px", "smaller support regions are refused");
    return c;
  }

  explicit PlaneContourNode(const Params& p) : index_(int(p.get_int("blob_index"))) {
    cfg_.height_tolerance_m = p.get_double("height_tolerance_m");
    if (!p.get_bool("auto_support_height")) cfg_.support_height_m = p.get_double("support_height_m");
    cfg_.d_max_m = p.get_double("d_max_m");
    cfg_.approach_distance_m = p.get_double("approach_distance_m");
    cfg_.window_px = int(p.get_int("window_px"));
    cfg_.ring_px = int(p.get_int("ring_px"));
    cfg_.cleanup_px = int(p.get_int("cleanup_px"));
    cfg_.min_support_px = int(p.get_int("min_support_px"));
    cfg_.line_fit_radius_m = p.get_double("line_fit_radius_m");
    cfg_.line_fit_max_rms_m = p.get_double("line_fit_max_rms_m");
  }

  void process(Context& ctx) override {
    const Blobs& blobs = ctx.input<Blobs>(kBlobs);
    if (index_ >= int(blobs.items.size())) {
      PlaneEdge e;
      e.reason = blobs.items.empty() ? (blobs.reason.empty() ? "no blob" : blobs.reason)
                                     : "blob_index " + std::to_string(index_) + " out of range";
      ctx.output(kPlaneEdge, std::move(e));
      return;
    }
    const Plane* plane = ctx.has(kPlane) ? &ctx.input<Plane>(kPlane) : nullptr;
    const WorldPoint* object = ctx.has(kObject) ? &ctx.input<WorldPoint>(kObject) : nullptr;
    ctx.output(kPlaneEdge,
               geometry::plane_contour(ctx.input<DepthImage>(kDepth).mat, blobs.items[std::size_t(index_)],
                                       ctx.input<Camera>(kCamera),
                                       geometry_plugin::pose_or_identity(ctx, kPose), plane, cfg_, object));
  }

 private:
  int index_;
  geometry::PlaneContourConfig cfg_;
};

void register_plane_contour(Registry& r) {
  r.add<PlaneContourNode>();
}

}  // namespace gf
