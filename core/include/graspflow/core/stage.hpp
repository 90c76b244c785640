// Stage: one node's behaviour in a graph.
//
// Life cycle (the runtime guarantees it, stages rely on it):
//   1. construction with the node's validated Params (once per node, before the first frame);
//   2. process(ctx) once per frame whose required inputs are all present. A stateless stage's process()
//      may be called for several frames at once from several threads, so it must not change members;
//      a stateful stage (Contract::stateful) is called serially, in timestamp order;
//   3. finish(ctx) once at the end of a stream, for stages that buffer (sync) or write files (sinks);
//      it may emit outputs like process(); the default does nothing;
//   4. destruction.
// A source stage (Contract::source) implements produce(ctx) instead of process(): it sets the frame's
// timestamp and outputs, and returns false at the end of the stream.
//
// A stage signals a bad frame by throwing (gf::StageError context is added by the runtime) or, for an
// expected refusal ("no blob", "plane not found"), by emitting an output that says so: a refusal is a
// result, not an error.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "graspflow/core/contract.hpp"
#include "graspflow/core/packet.hpp"

namespace gf {

// The slots of one invocation: index-based access to inputs and outputs, in contract order.
// Port indices are constants in each adapter (`enum In { kMask }`), so no string look-up happens per frame.
class Context {
 public:
  Context(const Packet* const* inputs, Packet* outputs, std::size_t n_in, std::size_t n_out, int64_t ts)
      : in_(inputs), out_(outputs), n_in_(n_in), n_out_(n_out), ts_(ts) {}

  int64_t timestamp_ns() const { return ts_; }
  void set_timestamp_ns(int64_t ts) { ts_ = ts; }  // sources only

  bool has(std::size_t i) const { return i < n_in_ && in_[i] && !in_[i]->empty(); }
  const Packet& in(std::size_t i) const;
  template <typename T>
  const T& input(std::size_t i) const {
    return in(i).get<T>();
  }

  // Emit an output stamped with this invocation's timestamp (or an explicit one).
  template <typename T>
  void output(std::size_t i, T value) {
    emit(i, Packet::make(std::move(value), ts_));
  }
  template <typename T>
  void output_at(std::size_t i, T value, int64_t ts) {
    emit(i, Packet::make(std::move(value), ts));
  }
  void emit(std::size_t i, Packet p);  // forward a packet as is (fan-out without copy)

  // A frame that a stage drops on purpose (e.g. sync with no partner) is counted under this reason.
  // `frames` > 1 counts several at once (a sync flushing unmatched stamps, a source skipping bad index
  // lines).
  void drop(std::string reason, uint64_t frames = 1) {
    drop_reason_ = std::move(reason);
    drop_count_ = frames;
  }
  const std::string& drop_reason() const { return drop_reason_; }
  uint64_t drop_count() const { return drop_count_; }

 private:
  const Packet* const* in_;
  Packet* out_;
  std::size_t n_in_, n_out_;
  int64_t ts_;
  std::string drop_reason_;
  uint64_t drop_count_ = 0;
};

class Stage {
 public:
  virtual ~Stage() = default;
  virtual void process(Context& ctx) = 0;
  virtual bool produce(Context&) { return false; }  // sources only
  virtual void finish(Context&) {}
};

// Convenience base for sources, which have no process().
class SourceStage : public Stage {
 public:
  void process(Context&) final {}
  bool produce(Context& ctx) override = 0;
  // Total number of frames when known in advance (for progress bars), else -1.
  virtual int64_t frame_count() const { return -1; }
};

}  // namespace gf
