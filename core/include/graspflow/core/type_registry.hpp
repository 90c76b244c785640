// Port types: stable names for C++ types, used in JSON graphs, in errors and by `graspflow inspect`.
//
// A port type is registered once, in one shared library, so that its identity is the same in every
// plugin. Registration binds a C++ type to a name and, optionally, to a JSON encoder used by
// `graspflow run` to print graph outputs as JSON Lines.
//
//   GF_REGISTER_PORT_TYPE(gf::Mask, "mask", "CV_8UC1 mask, 255 = selected", encode_mask);
//
// Registration happens during static initialisation and is then read-only; lookups are thread-safe.
#pragma once

#include <functional>
#include <string>
#include <typeindex>
#include <vector>

#include <nlohmann/json.hpp>

namespace gf {

using Json = nlohmann::json;
using Encoder = std::function<Json(const void* value)>;

struct PortTypeInfo {
  std::string name;
  std::string doc;
  std::type_index type = typeid(void);
  Encoder encode;  // may be empty: the value is then written as {"type": name}
};

class TypeRegistry {
 public:
  static TypeRegistry& instance();

  // Throws std::logic_error when the name or the C++ type is already taken by another registration.
  void add(PortTypeInfo info);
  const PortTypeInfo* find(const std::string& name) const;
  const PortTypeInfo* find(std::type_index type) const;
  std::vector<std::string> names() const;

 private:
  std::vector<PortTypeInfo> types_;
};

template <typename T>
struct PortTypeRegistrar {
  PortTypeRegistrar(const char* name, const char* doc, std::function<Json(const T&)> encode = {}) {
    Encoder e;
    if (encode) e = [encode](const void* v) { return encode(*static_cast<const T*>(v)); };
    TypeRegistry::instance().add({name, doc, typeid(T), std::move(e)});
  }
};

#define GF_CONCAT_INNER(a, b) a##b
#define GF_CONCAT(a, b) GF_CONCAT_INNER(a, b)
#define GF_REGISTER_PORT_TYPE(T, name, doc, ...) \
  static ::gf::PortTypeRegistrar<T> GF_CONCAT(gf_port_type_, __LINE__)(name, doc, ##__VA_ARGS__)

}  // namespace gf
