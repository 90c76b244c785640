// A plugin built for another plugin ABI version.
#include "graspflow/core/plugin.hpp"

static void register_nothing(gf::Registry*) {}
extern "C" __attribute__((visibility("default"))) const gf_plugin_info* graspflow_plugin() {
  static const gf_plugin_info info{GF_PLUGIN_ABI_VERSION + 98, "badabi", "0.0.1", register_nothing};
  return &info;
}
