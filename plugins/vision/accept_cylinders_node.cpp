// accept_cylinders node: stages/vision/select.hpp (accept_cylinders).
#include "graspflow/core/list.hpp"
#include "graspflow/core/stage.hpp"
#include "graspflow/stages/vision/select.hpp"
#include "nodes.hpp"

namespace gf::vision {
namespace {

class AcceptCylindersNode final : public Stage {
 public:
  enum In { kBlobs, kCylinders, kVerdicts, kSeconds };
  enum Out { kCylindersOut, kRejected };
  static Contract contract() {
    Contract c{
        "accept_cylinders",
        "Every candidate whose fit is a valid cylinder, and every other candidate with its reason "
        "(its verdict, the fit's refusal, an outline that is a whole ellipse with max_ellipse_rms_px, or "
        "the same cylinder as a better candidate)."};
    c.input("blobs", "blobs", "the candidates (blob_detect)");
    c.input("cylinders", "list<cylinder>", "one fit per blob (a map over the blobs)");
    c.input("verdicts", "list<verdict>", "one verdict per blob (e.g. verify: cut by the border)", true);
    c.input("second", "list<cylinder>",
            "one second fit per blob (cylinder_ransac's `second`: two cans in one region), accepted when "
            "valid and not a duplicate; refused ones are not reported",
            true);
    c.output("cylinders", "list<cylinder>", "the accepted fits, in candidate order");
    c.output("rejected", "rejections", "the refused candidates with their reasons");
    c.param_double("same_axis_deg", 6, 0, 90, "deg", "duplicates: axes within this");
    c.param_double("same_line_m", 0.015, 0, 10, "m", "duplicates: axis lines within this");
    c.param_double("same_radius_m", 0.006, 0, 10, "m", "duplicates: radii within this");
    c.param_bool(
        "refuse_on_verdict", true,
        "a verdict that is not ok refuses the candidate (else it only prefixes a refused fit's reason)");
    c.param_double("max_ellipse_rms_px", 0, 0, 100, "px",
                   "> 0: a valid fit whose blob's outline is an ellipse within this (rms) is refused (a ball "
                   "or a fruit seen whole)");
    return c;
  }
  explicit AcceptCylindersNode(const Params& p)
      : cfg_{p.get_double("same_axis_deg"), p.get_double("same_line_m"), p.get_double("same_radius_m"),
             p.get_bool("refuse_on_verdict"), p.get_double("max_ellipse_rms_px")} {}
  void process(Context& ctx) override {
    const auto& cyl = ctx.input<PacketList>(kCylinders);
    std::vector<CandidateVerdict> verdicts;
    if (ctx.has(kVerdicts)) {
      const auto& l = ctx.input<PacketList>(kVerdicts);
      verdicts.resize(l.size());
      for (std::size_t i = 0; i < l.size(); ++i)
        verdicts[i] =
            l.ok(i) ? CandidateVerdict{&l.get<Verdict>(i), ""} : CandidateVerdict{nullptr, l.errors[i]};
    }
    const PacketList* second = ctx.has(kSeconds) ? &ctx.input<PacketList>(kSeconds) : nullptr;
    const Acceptance a = accept_cylinders(ctx.input<Blobs>(kBlobs), candidate_fits(cyl), verdicts, cfg_,
                                          second ? candidate_fits(*second) : std::vector<CandidateFit>{});
    PacketList out{"cylinder", {}, {}};
    for (int i : a.accepted) {  // the fit's packet, shared
      const std::size_t k = std::size_t(i);
      out.push(k < cyl.size() ? cyl.items[k] : second->items[k - cyl.size()]);
    }
    ctx.output(kCylindersOut, std::move(out));
    ctx.output(kRejected, a.rejected);
  }

 private:
  AcceptConfig cfg_;
};

}  // namespace
void register_accept_cylinders(Registry& r) {
  r.add<AcceptCylindersNode>();
}
}  // namespace gf::vision
