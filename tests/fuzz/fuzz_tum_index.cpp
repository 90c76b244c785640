// libFuzzer target: the TUM index and trajectory parsers, and the online associator on the parsed stamps.
// Invariants checked (a violation aborts, which the fuzzer reports): entries strictly increasing; every issue
// names file:line; interpolated poses are rigid; the online pairs equal the offline ones.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "graspflow/stages/io/associate.hpp"
#include "graspflow/stages/io/tum_index.hpp"

#define FUZZ_CHECK(cond)       \
  do {                         \
    if (!(cond)) std::abort(); \
  } while (0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  gf::io::TumIndex idx = gf::io::parse_tum_index(text, "fuzz.txt");
  for (std::size_t i = 1; i < idx.entries.size(); ++i)
    FUZZ_CHECK(idx.entries[i].ts_ns > idx.entries[i - 1].ts_ns);
  for (const auto& is : idx.issues)
    FUZZ_CHECK(is.message.rfind("fuzz.txt:" + std::to_string(is.line) + ": ", 0) == 0);

  gf::io::TumTrajectory tr = gf::io::parse_tum_trajectory(text, "gt.txt");
  for (const auto& p : tr.poses) FUZZ_CHECK(std::abs(p.q.norm() - 1) < 1e-9);
  if (!tr.poses.empty()) {
    const int64_t a = tr.poses.front().ts_ns, b = tr.poses.back().ts_ns;
    for (int64_t ts : {a, b, a + (b - a) / 3}) {
      auto T = gf::io::interpolate_pose(tr.poses, ts);
      FUZZ_CHECK(T.has_value());
      FUZZ_CHECK(std::abs(T->rotation().determinant() - 1) < 1e-6);
    }
  }

  // Split the parsed stamps into two streams by line parity and compare online with offline association.
  std::vector<int64_t> s[2];
  for (const auto& e : idx.entries) s[e.line % 2].push_back(e.ts_ns);
  const int64_t max_dt = int64_t(size % 7) * 10'000'000;
  auto offline = gf::io::associate(s[0], s[1], max_dt);
  gf::io::OnlineAssociator on(max_dt);
  std::vector<gf::io::StampPair> got;
  std::size_t i = 0, j = 0;
  while (i < s[0].size() || j < s[1].size()) {
    if (j >= s[1].size() || (i < s[0].size() && s[0][i] <= s[1][j]))
      on.push_a(s[0][i++]);
    else
      on.push_b(s[1][j++]);
    while (auto p = on.pop_pair()) got.push_back(*p);
  }
  on.finish();
  while (auto p = on.pop_pair()) got.push_back(*p);
  FUZZ_CHECK(got == offline);
  return 0;
}
