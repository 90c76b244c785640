// tum_source: a TUM RGB-D folder as a stream of rgb and depth events, merged in time order.

#include "graspflow/core/registry.hpp"
#include "graspflow/stages/io/tum_reader.hpp"
#include "warnings.hpp"

namespace gf {
namespace {

class TumSourceNode final : public SourceStage {
 public:
  enum Out { kRgb, kDepth, kCamera, kPose };
  static Contract contract() {
    Contract c{
        "tum_source",
        "Reads a TUM RGB-D folder (rgb.txt, depth.txt, optional groundtruth.txt and camera.json; real TUM "
        "sequences unchanged). One event per frame, in time order: an rgb event emits rgb + camera + pose "
        "at the rgb stamp (pose interpolated from groundtruth.txt, absent without it or outside its time "
        "range); a depth event emits depth + camera at the depth stamp. Pair them with `sync`. Bad frames "
        "and bad index lines are skipped, warned about on stderr and counted."};
    c.output("rgb", "rgb_image", "colour image, RGB order");
    c.output("depth", "depth_image", "depth in metres (PNG value / depth_scale), NaN where 0");
    c.output("camera", "camera", "camera.json, or TUM's generic 525/525/319.5/239.5 with scale 5000");
    c.output("pose", "pose", "T_world_camera from groundtruth.txt at the rgb stamp (slerp)");
    c.param_path("path", PathRole::Read, "the TUM RGB-D folder");
    c.mark_source();
    return c;
  }
  explicit TumSourceNode(const Params& p) : seq_(io::open_tum(p.get_string("path"))), events_(seq_.merged()) {
    for (const auto& is : seq_.issues) {
      warn_.warn(is.reason, is.message);
      pending_.add(is.reason);
    }
    if (events_.empty())
      std::cerr << "warning: tum_source: " << seq_.dir << ": empty stream (no frames listed)\n";
  }
  int64_t frame_count() const override { return int64_t(events_.size()); }

  bool produce(Context& ctx) override {
    if (next_ >= events_.size()) {
      if (pending_.empty()) return false;
      pending_.report_one(ctx);  // bad index lines of a stream with no good frame left to carry the count
      return true;
    }
    const auto& e = events_[next_++];
    ctx.set_timestamp_ns(e.ts_ns);
    io::ImageLoad img = e.is_rgb ? io::load_tum_rgb(seq_, e.index) : io::load_tum_depth(seq_, e.index);
    if (!img.ok()) {
      warn_.warn(img.reason, img.message);
      ctx.drop(img.reason);
      return true;
    }
    if (e.is_rgb) {
      ctx.output(kRgb, RgbImage{img.mat});
      if (auto T = seq_.pose_at(e.ts_ns)) ctx.output(kPose, Pose{*T});
    } else {
      ctx.output(kDepth, DepthImage{img.mat});
    }
    ctx.output(kCamera, seq_.camera);
    pending_.report_one(ctx);
    return true;
  }

 private:
  io::TumSequence seq_;
  std::vector<io::TumSequence::Event> events_;
  std::size_t next_ = 0;
  io::PendingDrops pending_;  // index issues by reason, counted on good frames
  io::Warnings warn_{"tum_source"};
};

}  // namespace

void register_tum_source(Registry& r) {
  r.add<TumSourceNode>();
}

}  // namespace gf
