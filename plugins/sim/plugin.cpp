// Plugin `sim`: the simulator as a source stage (sim_source). The renderer is in stages/sim.
#include "graspflow/core/plugin.hpp"

namespace gf {
void register_sim_source(Registry& r);
}  // namespace gf

static void register_sim(gf::Registry* r) {
  gf::register_sim_source(*r);
}

GF_PLUGIN("sim", "0.1.0", register_sim)
