// Pairing two streams with different clocks (RGB and depth), with the semantics of TUM's associate.py:
// every pair of stamps with |a - b| <= max_dt is a candidate; candidates are taken greedily in order of
// |a - b| (ties: earlier a, then earlier b), each stamp used at most once. Stamps of one stream must not
// decrease.
//
// Two forms that give the same pairs:
//   associate(a, b, max_dt)  offline, on two complete stamp lists;
//   OnlineAssociator         decides the same pairs while the stamps arrive.
// The online form decides a pair as soon as no stamp still to come can change it. Future stamps of a stream
// are >= the latest stamp seen on it, which bounds |dt| of every candidate still to come; a pair is final
// when it is the best candidate of both its stamps and better than that bound for both ("locally dominant":
// for a strict order of candidates, taking locally dominant pairs in any order gives exactly the greedy
// matching). A stamp is final-unmatched when it has no candidate left and no future stamp can come within
// max_dt.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace gf::io {

struct StampPair {
  std::size_t a = 0, b = 0;  // indices into the two streams
  bool operator==(const StampPair&) const = default;
};

// Offline: pairs sorted by a.
std::vector<StampPair> associate(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                 int64_t max_dt_ns);

class OnlineAssociator {
 public:
  // max_pending: a stream may hold at most this many undecided stamps; past it the oldest is given up as
  // unmatched (a stalled partner stream must not buffer images without bound). 0 = no limit, which is what
  // makes the result equal to associate() in every case.
  explicit OnlineAssociator(int64_t max_dt_ns, std::size_t max_pending = 0);

  // Adds the next stamp of stream a or b and returns its index on that stream. A stamp earlier than the
  // stream's previous one is refused: nullopt, nothing changes.
  std::optional<std::size_t> push_a(int64_t ts_ns);
  std::optional<std::size_t> push_b(int64_t ts_ns);
  // End of both streams: everything still undecided is decided.
  void finish();

  // Decided pairs, released in order of a (a pair waits until every earlier a stamp is decided).
  std::optional<StampPair> pop_pair();
  // Stamps decided unmatched since the last call: (is_a, index).
  std::vector<std::pair<bool, std::size_t>> pop_unmatched();

  std::size_t pending_a() const { return pa_.size(); }
  std::size_t pending_b() const { return pb_.size(); }

 private:
  struct Stamp {
    int64_t ts;
    std::size_t idx;
  };
  void decide();
  void resolve_a(std::size_t idx, std::optional<std::size_t> b);

  int64_t max_dt_;
  std::size_t max_pending_;
  bool ended_ = false;
  std::size_t na_ = 0, nb_ = 0;
  std::optional<int64_t> last_a_, last_b_;
  std::deque<Stamp> pa_, pb_;                                    // undecided stamps, in order
  std::map<std::size_t, std::optional<std::size_t>> decided_a_;  // a index -> partner, awaiting release
  std::size_t next_release_ = 0;
  std::deque<StampPair> pairs_;
  std::vector<std::pair<bool, std::size_t>> unmatched_;
};

}  // namespace gf::io
