// Warning lines for skipped frames: "warning: tum_source: <file>: <why>" on stderr, at most 20 per reason,
// then one line saying that further ones are suppressed (the run summary still counts every frame).
#pragma once

#include <iostream>
#include <map>
#include <string>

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

}  // namespace gf::io
