// The shared library that gives the port types of stages/types.hpp their public names
// (libgraspflow_types.so). Every plugin and app that handles these values links it; linking it registers the
// types.
#pragma once

#include <nlohmann/json.hpp>

#include "graspflow/stages/types.hpp"

namespace gf {
nlohmann::json to_json(const Eigen::Vector3d& v);
nlohmann::json to_json(const Eigen::Isometry3d& T);
// Call once from a program that registers nothing else from this library, so the linker keeps it.
void ensure_port_types_registered();
}  // namespace gf
