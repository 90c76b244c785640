// A plugin that registers a stage name the `testing` plugin already registers (`add`).
#include "graspflow/core/graspflow.hpp"

namespace {
class OtherAdd final : public gf::Stage {
 public:
  static gf::Contract contract() {
    gf::Contract c{"add", "Another `add`"};
    c.input("a", "int", "value");
    c.output("sum", "int", "value");
    return c;
  }
  explicit OtherAdd(const gf::Params&) {}
  void process(gf::Context&) override {}
};
void register_stages(gf::Registry* r) {
  r->add<OtherAdd>();
}
}  // namespace

GF_PLUGIN("dupe", "0.0.1", register_stages)
