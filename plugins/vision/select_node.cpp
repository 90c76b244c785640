// select node: stages/vision/select.hpp (select_candidate).
#include "graspflow/stages/vision/select.hpp"

#include "graspflow/core/list.hpp"
#include "graspflow/core/stage.hpp"
#include "nodes.hpp"

namespace gf::vision {

// One CandidateFit per element of a list<cylinder> (shared with accept_cylinders_node.cpp).
std::vector<CandidateFit> candidate_fits(const PacketList& l) {
  std::vector<CandidateFit> f(l.size());
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (l.ok(i))
      f[i].fit = &l.get<Cylinder>(i);
    else
      f[i].error = l.errors[i];
  }
  return f;
}

// One CandidatePoint per element of a list<point> (a map of centroid over the blobs).
std::vector<CandidatePoint> candidate_points(const PacketList& l) {
  std::vector<CandidatePoint> p(l.size());
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (!l.ok(i)) {
      p[i].error = l.errors[i];
      continue;
    }
    const WorldPoint& w = l.get<WorldPoint>(i);
    p[i] = {w.valid, w.p, w.reason};
  }
  return p;
}

namespace {

class SelectNode final : public Stage {
 public:
  enum In { kBlobs, kCylinders, kCamera, kTarget, kPose, kPoints };
  enum Out { kBlobsOut, kIndex, kCylinder, kRejected };
  static Contract contract() {
    Contract c{"select",
               "Pick one candidate blob by a policy: largest, nearest_center (image centre, or a target's "
               "projection), best_fit "
               "(inlier ratio x arc coverage x closeness to expected_radius_m; needs cylinders). With "
               "cylinders, a candidate whose fit was refused cannot win. Says why each other one lost."};
    c.input("blobs", "blobs", "the candidates (blob_detect)");
    c.input("cylinders", "list<cylinder>", "one fit per blob (a map over the blobs)", true);
    c.input("camera", "camera", "its principal point is the image centre for nearest_center", true);
    c.input("target", "point",
            "nearest_center: where the object is expected (world frame, e.g. a tracker's estimate); the "
            "blob nearest its projection wins instead (needs camera; absent, invalid or behind: the centre)",
            true);
    c.input("pose", "pose", "T_world_camera for target (absent: the camera frame is the world)", true);
    c.input("points", "list<point>",
            "nearest_center with target: one 3-D point per blob (a map of centroid over the blobs); the "
            "blob whose point is nearest the target wins (a blob behind the object projects as near)",
            true);
    c.output("blobs", "blobs", "the winner alone (blob_index 0 downstream); empty with the reason if none");
    c.output("index", "int", "the winner's index in the candidate list, -1 = none");
    c.output("cylinder", "cylinder", "the winner's fit (valid = false with a reason without one)");
    c.output("rejected", "rejections", "every other candidate with the reason it lost");
    c.param_choice("policy", "largest", {"largest", "nearest_center", "best_fit"}, "how to choose");
    c.param_double("expected_radius_m", 0.04, 0, 10, "m", "best_fit: the radius looked for");
    c.param_double("radius_tolerance_m", 0.01, 0.0001, 10, "m", "best_fit: sigma of the radius score");
    return c;
  }
  explicit SelectNode(const Params& p) {
    cfg_.policy = parse_select_policy(p.get_string("policy"));
    cfg_.expected_radius_m = p.get_double("expected_radius_m");
    cfg_.radius_tolerance_m = p.get_double("radius_tolerance_m");
  }
  void process(Context& ctx) override {
    const Blobs& blobs = ctx.input<Blobs>(kBlobs);
    const auto fits =
        ctx.has(kCylinders) ? candidate_fits(ctx.input<PacketList>(kCylinders)) : std::vector<CandidateFit>{};
    cv::Point2d pp;
    if (ctx.has(kCamera)) {
      const Camera& cam = ctx.input<Camera>(kCamera);
      pp = {cam.cx, cam.cy};
      if (ctx.has(kTarget) && ctx.input<WorldPoint>(kTarget).valid) {
        const Eigen::Isometry3d T =
            ctx.has(kPose) ? ctx.input<Pose>(kPose).T_world_camera : Eigen::Isometry3d::Identity();
        const Eigen::Vector3d q = T.inverse() * ctx.input<WorldPoint>(kTarget).p;
        if (q.z() > 0) pp = {cam.fx * q.x() / q.z() + cam.cx, cam.fy * q.y() / q.z() + cam.cy};
      }
    }
    // 3-D candidates: the target (world frame) against each blob's point.
    const bool target = ctx.has(kTarget) && ctx.input<WorldPoint>(kTarget).valid;
    const std::vector<CandidatePoint> pts = target && ctx.has(kPoints)
                                                ? candidate_points(ctx.input<PacketList>(kPoints))
                                                : std::vector<CandidatePoint>{};
    const Eigen::Vector3d tp = target ? ctx.input<WorldPoint>(kTarget).p : Eigen::Vector3d::Zero();
    const Selection s = select_candidate(blobs, fits, cfg_, ctx.has(kCamera) ? &pp : nullptr,
                                         pts.empty() ? nullptr : &pts, target ? &tp : nullptr);
    Blobs won{{}, s.reason, blobs.image_size};
    Cylinder cyl;
    cyl.reason = fits.empty() ? "no cylinders connected to select" : s.reason;
    if (s.index >= 0) {
      won.items.push_back(blobs.items[std::size_t(s.index)]);
      if (!fits.empty()) cyl = *fits[std::size_t(s.index)].fit;
    }
    ctx.output(kBlobsOut, std::move(won));
    ctx.output(kIndex, std::int64_t(s.index));
    ctx.output(kCylinder, std::move(cyl));
    ctx.output(kRejected, s.rejected);
  }

 private:
  SelectConfig cfg_;
};

}  // namespace
void register_select(Registry& r) {
  r.add<SelectNode>();
}
}  // namespace gf::vision
