// Small helpers shared by the geometry adapters (optional pose input, vector params).
#pragma once

#include <Eigen/Geometry>

#include "graspflow/core/graspflow.hpp"
#include "graspflow/plugins/types.hpp"

namespace gf::geometry_plugin {

// T_world_camera from an optional `pose` input; without it the camera frame is the world frame.
inline Eigen::Isometry3d pose_or_identity(const Context& ctx, std::size_t i) {
  return ctx.has(i) ? ctx.input<Pose>(i).T_world_camera : Eigen::Isometry3d::Identity();
}

inline Eigen::Vector3d vec3(const Params& p, const char* name) {
  const auto v = p.get_double_vec(name);
  return {v[0], v[1], v[2]};
}

}  // namespace gf::geometry_plugin
