#include "graspflow/core/type_registry.hpp"

#include <cxxabi.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "graspflow/core/packet.hpp"

namespace gf {

TypeRegistry& TypeRegistry::instance() {
  static TypeRegistry registry;
  return registry;
}

void TypeRegistry::add(PortTypeInfo info) {
  for (const auto& t : types_) {
    if (t.name == info.name && t.type == info.type) return;  // same registration seen twice: harmless
    if (t.name == info.name) throw std::logic_error("port type name `" + info.name + "` registered twice");
    if (t.type == info.type)
      throw std::logic_error("C++ type of port type `" + info.name + "` is already registered as `" + t.name +
                             "`");
  }
  types_.push_back(std::move(info));
}

const PortTypeInfo* TypeRegistry::find(const std::string& name) const {
  for (const auto& t : types_)
    if (t.name == name) return &t;
  return nullptr;
}

const PortTypeInfo* TypeRegistry::find(std::type_index type) const {
  for (const auto& t : types_)
    if (t.type == type) return &t;
  return nullptr;
}

std::vector<std::string> TypeRegistry::names() const {
  std::vector<std::string> n;
  for (const auto& t : types_) n.push_back(t.name);
  return n;
}

std::string port_type_name(std::type_index type) {
  if (const auto* info = TypeRegistry::instance().find(type)) return info->name;
  if (type == std::type_index(typeid(void))) return "(empty)";
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> d(abi::__cxa_demangle(type.name(), nullptr, nullptr, &status),
                                           std::free);
  return status == 0 && d ? d.get() : type.name();
}

void throw_packet_type_mismatch(std::type_index held, std::type_index asked) {
  throw std::invalid_argument("packet holds `" + port_type_name(held) + "`, asked for `" +
                              port_type_name(asked) + "`");
}

// Scalar port types every graph may use.
GF_REGISTER_PORT_TYPE(bool, "bool", "true or false", [](const bool& v) { return Json(v); });
GF_REGISTER_PORT_TYPE(int64_t, "int", "64-bit integer", [](const int64_t& v) { return Json(v); });
GF_REGISTER_PORT_TYPE(double, "double", "64-bit float", [](const double& v) { return Json(v); });
GF_REGISTER_PORT_TYPE(std::string, "string", "text", [](const std::string& v) { return Json(v); });

}  // namespace gf
