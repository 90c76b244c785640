// Packet: an immutable, reference-counted, type-erased value with a timestamp.
//
// Fan-out shares the value (copying a Packet copies a pointer, never the payload). A packet is never
// modified after it is made, so any number of threads may read it at once. `get<T>()` on the wrong type
// throws an error that names both port types, e.g. "packet holds `mask`, asked for `depth_image`".
//
//   gf::Packet p = gf::Packet::make(Mask{m}, ts);
//   const Mask& mask = p.get<Mask>();
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <typeindex>
#include <typeinfo>
#include <utility>

namespace gf {

// The name a type was registered under (type_registry.hpp), or its demangled C++ name.
std::string port_type_name(std::type_index type);
[[noreturn]] void throw_packet_type_mismatch(std::type_index held, std::type_index asked);

class Packet {
 public:
  Packet() = default;  // empty: holds nothing

  template <typename T>
  static Packet make(T value, int64_t timestamp_ns) {
    Packet p;
    p.holder_ = std::make_shared<const Holder<std::decay_t<T>>>(std::move(value));
    p.timestamp_ns_ = timestamp_ns;
    return p;
  }

  bool empty() const { return holder_ == nullptr; }
  explicit operator bool() const { return holder_ != nullptr; }
  int64_t timestamp_ns() const { return timestamp_ns_; }
  std::type_index type() const { return holder_ ? holder_->type() : std::type_index(typeid(void)); }

  template <typename T>
  bool holds() const {
    return holder_ && holder_->type() == std::type_index(typeid(T));
  }

  template <typename T>
  const T& get() const {
    if (!holds<T>()) throw_packet_type_mismatch(type(), typeid(T));
    return static_cast<const Holder<T>*>(holder_.get())->value;
  }

  // The same value with another timestamp (shares the payload).
  Packet at(int64_t timestamp_ns) const {
    Packet p = *this;
    p.timestamp_ns_ = timestamp_ns;
    return p;
  }

  // Opaque pointer to the payload, for type-erased encoders (type_registry.hpp).
  const void* raw() const { return holder_ ? holder_->raw() : nullptr; }
  long use_count() const { return holder_.use_count(); }

 private:
  struct HolderBase {
    virtual ~HolderBase() = default;
    virtual std::type_index type() const = 0;
    virtual const void* raw() const = 0;
  };
  template <typename T>
  struct Holder final : HolderBase {
    explicit Holder(T v) : value(std::move(v)) {}
    std::type_index type() const override { return typeid(T); }
    const void* raw() const override { return &value; }
    T value;
  };

  std::shared_ptr<const HolderBase> holder_;
  int64_t timestamp_ns_ = 0;
};

}  // namespace gf
