// A plugin that needs a symbol nothing provides: dlopen(RTLD_NOW) fails with dlerror's text.
#include "graspflow/core/plugin.hpp"

extern "C" void gf_symbol_that_does_not_exist();
static void register_stages(gf::Registry*) {
  gf_symbol_that_does_not_exist();
}
GF_PLUGIN("unresolved", "0.0.1", register_stages)
