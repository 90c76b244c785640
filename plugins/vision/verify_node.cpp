// verify node: stages/vision/verify.hpp.
#include "graspflow/stages/vision/verify.hpp"

#include "graspflow/core/stage.hpp"
#include "nodes.hpp"

namespace gf::vision {
namespace {

class VerifyNode final : public Stage {
 public:
  enum In { kBlobs, kCamera };
  enum Out { kVerdict };
  static Contract contract() {
    Contract c{
        "verify",
        "A grasp may be planned only on a whole blob (clear of the border) whose centre is near the image "
        "centre; otherwise not ok with the reason."};
    c.input("blobs", "blobs", "blobs from blob_detect");
    c.input("camera", "camera", "when connected, its principal point is the image centre", true);
    c.output("verdict", "verdict", "ok, or the reason for refusing");
    c.param_int("blob_index", 0, 0, 1000, "", "which blob (0 = largest)");
    c.param_double("center_radius_frac", 0.5, 0, 2, "",
                   "centre must lie within this fraction of min(width, height) / 2 of the image centre");
    c.param_int("border_margin_px", 2, 0, 1000, "px",
                "the blob's box must stay more than this from every border");
    return c;
  }
  explicit VerifyNode(const Params& p)
      : cfg_{int(p.get_int("blob_index")), p.get_double("center_radius_frac"),
             int(p.get_int("border_margin_px"))} {}
  void process(Context& ctx) override {
    const Camera* cam = ctx.has(kCamera) ? &ctx.input<Camera>(kCamera) : nullptr;
    ctx.output(kVerdict, verify_blob(ctx.input<Blobs>(kBlobs), cfg_, cam));
  }

 private:
  VerifyConfig cfg_;
};

}  // namespace
void register_verify(Registry& r) {
  r.add<VerifyNode>();
}
}  // namespace gf::vision
