// The perception the mission tests share: plugins from the build tree, graphs from the source tree,
// loaded once per test binary.
#pragma once

#include <memory>

#include "graspflow/mission/mission.hpp"

namespace gf::mission::test_support {

struct Env {
  gf::Registry registry;
  gf::PluginLoader loader{registry};
  std::unique_ptr<Perception> per;
  Env() {
    loader.add_search_path(GF_BINARY_DIR "/plugins");
    per = std::make_unique<Perception>(loader, GF_SOURCE_DIR "/graphs");
  }
};

inline Env& env() {
  static Env e;
  return e;
}

}  // namespace gf::mission::test_support
