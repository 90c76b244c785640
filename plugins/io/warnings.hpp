// Warning lines for skipped frames: "warning: tum_source: <file>: <why>" on stderr, at most 20 per reason,
// then one line saying that further ones are suppressed (the run summary still counts every frame).
#pragma once

#include <cstdint>
#include <deque>
#include <iostream>
#include <map>
#include <string>
#include <utility>

namespace gf::io {

class Warnings {
 public:
  explicit Warnings(std::string stage) : stage_(std::move(stage)) {}
  void warn(const std::string& reason, const std::string& message) {
    int& n = count_[reason];
    if (++n <= kMax)
      std::cerr << "warning: " << stage_ << ": " << message << "\n";
    else if (n == kMax + 1)
      std::cerr << "warning: " << stage_ << ": further '" << reason << "' warnings suppressed\n";
  }

 private:
  static constexpr int kMax = 20;
  std::string stage_;
  std::map<std::string, int> count_;
};

// Frames a source knows are lost before its stream starts (bad index lines, messages it cannot index), by
// reason in the order met. The source counts them as drops one reason at a time on the frames it emits
// (ctx.drop(reason, n)), then on frames of their own once its good frames are out, so none goes uncounted.
class PendingDrops {
 public:
  void add(const std::string& reason) {
    if (q_.empty() || q_.back().first != reason) q_.emplace_back(reason, 0);
    ++q_.back().second;
  }
  bool empty() const { return q_.empty(); }
  template <class Context>
  void report_one(Context& ctx) {
    if (q_.empty()) return;
    ctx.drop(q_.front().first, q_.front().second);
    q_.pop_front();
  }

 private:
  std::deque<std::pair<std::string, uint64_t>> q_;
};

}  // namespace gf::io
