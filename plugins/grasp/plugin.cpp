// Plugin `grasp`: grasp planning (pose_estimator).
#include "graspflow/core/plugin.hpp"

namespace gf {
void register_pose_estimator(Registry& r);
}

static void register_grasp(gf::Registry* r) {
  gf::register_pose_estimator(*r);
}

GF_PLUGIN("grasp", "0.1.0", register_grasp)
