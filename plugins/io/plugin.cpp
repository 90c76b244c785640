// Plugin `io`: recorded streams in (tum_source, pcd_source), their pairing (sync), and sinks (jsonl_sink,
// overlay_sink).
#include "graspflow/core/plugin.hpp"

namespace gf {
void register_tum_source(Registry& r);
void register_pcd_source(Registry& r);
void register_sync(Registry& r);
void register_jsonl_sink(Registry& r);
void register_overlay_sink(Registry& r);
}  // namespace gf

static void register_io(gf::Registry* r) {
  gf::register_tum_source(*r);
  gf::register_pcd_source(*r);
  gf::register_sync(*r);
  gf::register_jsonl_sink(*r);
  gf::register_overlay_sink(*r);
}

GF_PLUGIN("io", "0.1.0", register_io)
