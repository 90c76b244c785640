// A tiny deterministic generator (splitmix64): the same sequence on every platform and standard library,
// so RANSAC results depend only on the `seed` param.
#pragma once

#include <cstdint>

namespace gf::geometry {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n), n > 0 (the modulo bias is below 2^-40 for any cloud size here).
  std::size_t below(std::size_t n) { return std::size_t(next() % n); }

 private:
  std::uint64_t s_;
};

}  // namespace gf::geometry
