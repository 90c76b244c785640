// circularity node: stages/vision/circularity.hpp.
#include "graspflow/stages/vision/circularity.hpp"

#include "graspflow/core/stage.hpp"
#include "nodes.hpp"

namespace gf::vision {
namespace {

class CircularityNode final : public Stage {
 public:
  enum In { kBlobs };
  enum Out { kClass };
  static Contract contract() {
    Contract c{"circularity",
               "C = 4 pi A / P^2 of one blob (bias-corrected outline length): >= threshold standing (a disk "
               "seen from the top), else lying; blobs cut by the border decided from their free contour or "
               "unknown with a reason."};
    c.input("blobs", "blobs", "blobs from blob_detect");
    c.output("class", "blob_class", "lying / standing / unknown, the circularity and a reason");
    c.param_double("threshold", 0.8, 0.05, 1.5, "", "circularity at or above which the blob is standing");
    c.param_int("blob_index", 0, 0, 1000, "", "which blob to classify (0 = largest)");
    c.param_int("border_margin_px", 2, 0, 100, "px", "a blob this close to the border counts as cut");
    return c;
  }
  explicit CircularityNode(const Params& p)
      : cfg_{p.get_double("threshold"), int(p.get_int("blob_index")), int(p.get_int("border_margin_px"))} {}
  void process(Context& ctx) override {
    ctx.output(kClass, classify_circularity(ctx.input<Blobs>(kBlobs), cfg_));
  }

 private:
  CircularityConfig cfg_;
};

}  // namespace
void register_circularity(Registry& r) {
  r.add<CircularityNode>();
}
}  // namespace gf::vision
