// libFuzzer target: the simulator's world-file loader. Any input either parses or throws WorldError whose
// every line names the file; nothing else may escape and nothing may crash.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "graspflow/stages/sim/world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    gf::sim::World w = gf::sim::parse_world(text, "fuzz.json");
    (void)w;
  } catch (const gf::sim::WorldError& e) {
    if (std::string(e.what()).find("fuzz.json") == std::string::npos) std::abort();
  }
  return 0;
}
