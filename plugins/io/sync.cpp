// sync: pairs rgb and depth frames from two clocks (TUM associate.py semantics, decided online).
#include <map>

#include "graspflow/core/registry.hpp"
#include "graspflow/stages/io/associate.hpp"

namespace gf {
namespace {

class SyncNode final : public Stage {
 public:
  enum In { kRgbIn, kDepthIn, kCameraIn, kPoseIn };
  enum Out { kRgb, kDepth, kCamera, kPose };
  static Contract contract() {
    Contract c{
        "sync",
        "Pairs rgb and depth frames that carry different clocks: nearest stamps within max_dt_ms, taken "
        "greedily by smallest difference, each used once (TUM associate.py). A pair is emitted once no "
        "later frame can change it, at most one per call, all outputs at the rgb stamp with the camera and "
        "pose that came with that rgb. Unmatched frames are dropped and counted as `unsynced`. rgb and depth "
        "are optional ports only because each upstream event carries one of them."};
    c.input("rgb", "rgb_image", "colour frames", true);
    c.input("depth", "depth_image", "depth frames (own clock)", true);
    c.input("camera", "camera", "camera, taken with each rgb frame", true);
    c.input("pose", "pose", "pose, taken with each rgb frame", true);
    c.output("rgb", "rgb_image", "colour of the pair");
    c.output("depth", "depth_image", "depth of the pair, restamped to the rgb stamp");
    c.output("camera", "camera", "camera that came with the rgb frame");
    c.output("pose", "pose", "pose that came with the rgb frame");
    c.param_double("max_dt_ms", 20, 0, 1000, "ms", "largest |rgb stamp - depth stamp| of a pair");
    c.mark_stateful().mark_mixed_timestamps();
    return c;
  }
  // 512 undecided frames per stream at most: a stalled partner stream must not buffer images without bound.
  explicit SyncNode(const Params& p) : assoc_(int64_t(p.get_double("max_dt_ms") * 1e6), 512) {}

  void process(Context& ctx) override {
    uint64_t refused = 0;
    if (ctx.has(kRgbIn)) {
      const Packet& rgb = ctx.in(kRgbIn);
      if (auto i = assoc_.push_a(rgb.timestamp_ns()))
        rgb_[*i] = {rgb, ctx.has(kCameraIn) ? ctx.in(kCameraIn) : Packet(),
                    ctx.has(kPoseIn) ? ctx.in(kPoseIn) : Packet()};
      else
        ++refused;
    }
    if (ctx.has(kDepthIn)) {
      const Packet& depth = ctx.in(kDepthIn);
      if (auto j = assoc_.push_b(depth.timestamp_ns()))
        depth_[*j] = depth;
      else
        ++refused;
    }
    release(ctx, refused);
  }
  void finish(Context& ctx) override {
    assoc_.finish();
    release(ctx, 0);
  }

 private:
  struct RgbFrame {
    Packet rgb, camera, pose;
  };
  // Emits the next decided pair (at most one) and counts frames given up since the last call.
  void release(Context& ctx, uint64_t refused) {
    uint64_t dropped = 0;
    for (auto [is_rgb, idx] : assoc_.pop_unmatched()) dropped += is_rgb ? rgb_.erase(idx) : depth_.erase(idx);
    if (auto p = assoc_.pop_pair()) {
      RgbFrame f = std::move(rgb_.at(p->a));
      Packet d = std::move(depth_.at(p->b));
      rgb_.erase(p->a);
      depth_.erase(p->b);
      const int64_t ts = f.rgb.timestamp_ns();
      ctx.emit(kRgb, f.rgb);
      ctx.emit(kDepth, d.at(ts));
      if (f.camera) ctx.emit(kCamera, f.camera.at(ts));
      if (f.pose) ctx.emit(kPose, f.pose.at(ts));
    }
    unsynced_ += dropped;
    if (refused) {
      ctx.drop("out of order", refused);  // one reason per call: unsynced ones wait for the next call
    } else if (unsynced_) {
      ctx.drop("unsynced", unsynced_);
      unsynced_ = 0;
    }
  }
  io::OnlineAssociator assoc_;
  std::map<std::size_t, RgbFrame> rgb_;
  std::map<std::size_t, Packet> depth_;
  uint64_t unsynced_ = 0;
};

}  // namespace

void register_sync(Registry& r) {
  r.add<SyncNode>();
}

}  // namespace gf
