#include "graspflow/stages/io/associate.hpp"

#include <algorithm>
#include <limits>
#include <tuple>

namespace gf::io {
namespace {

int64_t absdiff(int64_t x, int64_t y) {
  return x > y ? x - y : y - x;
}

// Candidate order: |dt|, then a index, then b index (a strict total order).
using Key = std::tuple<int64_t, std::size_t, std::size_t>;

}  // namespace

std::vector<StampPair> associate(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                 int64_t max_dt) {
  std::vector<Key> cand;
  std::size_t lo = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    while (lo < b.size() && b[lo] < a[i] - max_dt) ++lo;
    for (std::size_t j = lo; j < b.size() && b[j] <= a[i] + max_dt; ++j)
      cand.emplace_back(absdiff(a[i], b[j]), i, j);
  }
  std::sort(cand.begin(), cand.end());
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<StampPair> out;
  for (const auto& [d, i, j] : cand) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = true;
    out.push_back({i, j});
  }
  std::sort(out.begin(), out.end(), [](const StampPair& x, const StampPair& y) { return x.a < y.a; });
  return out;
}

OnlineAssociator::OnlineAssociator(int64_t max_dt_ns, std::size_t max_pending)
    : max_dt_(max_dt_ns), max_pending_(max_pending) {}

std::optional<std::size_t> OnlineAssociator::push_a(int64_t ts) {
  if (ended_ || (last_a_ && ts < *last_a_)) return std::nullopt;
  last_a_ = ts;
  pa_.push_back({ts, na_});
  if (max_pending_ && pa_.size() > max_pending_) {
    resolve_a(pa_.front().idx, std::nullopt);
    pa_.pop_front();
  }
  decide();
  return na_++;
}

std::optional<std::size_t> OnlineAssociator::push_b(int64_t ts) {
  if (ended_ || (last_b_ && ts < *last_b_)) return std::nullopt;
  last_b_ = ts;
  pb_.push_back({ts, nb_});
  if (max_pending_ && pb_.size() > max_pending_) {
    unmatched_.emplace_back(false, pb_.front().idx);
    pb_.pop_front();
  }
  decide();
  return nb_++;
}

void OnlineAssociator::finish() {
  ended_ = true;
  decide();
}

void OnlineAssociator::resolve_a(std::size_t idx, std::optional<std::size_t> b) {
  decided_a_[idx] = b;
  for (auto it = decided_a_.begin(); it != decided_a_.end() && it->first == next_release_;
       it = decided_a_.erase(it), ++next_release_) {
    if (it->second)
      pairs_.push_back({it->first, *it->second});
    else
      unmatched_.emplace_back(true, it->first);
  }
}

void OnlineAssociator::decide() {
  constexpr int64_t kInf = std::numeric_limits<int64_t>::max();
  // Smallest |dt| any future stamp of the other stream can have with a stamp at `ts`.
  auto future_a = [&](int64_t ts_b) -> int64_t {  // future a stamps are >= last_a_
    if (ended_) return kInf;
    if (!last_a_) return 0;
    return std::max<int64_t>(0, *last_a_ - ts_b);
  };
  auto future_b = [&](int64_t ts_a) -> int64_t {
    if (ended_) return kInf;
    if (!last_b_) return 0;
    return std::max<int64_t>(0, *last_b_ - ts_a);
  };
  // Best current candidate of each pending stamp.
  auto best_of_a = [&](std::size_t i) -> std::optional<std::pair<Key, std::size_t>> {
    std::optional<std::pair<Key, std::size_t>> best;
    for (std::size_t j = 0; j < pb_.size(); ++j) {
      int64_t d = absdiff(pa_[i].ts, pb_[j].ts);
      if (d > max_dt_) continue;
      Key k{d, pa_[i].idx, pb_[j].idx};
      if (!best || k < best->first) best = {{k, j}};
    }
    return best;
  };
  auto best_key_of_b = [&](std::size_t j) -> std::optional<Key> {
    std::optional<Key> best;
    for (std::size_t i = 0; i < pa_.size(); ++i) {
      int64_t d = absdiff(pa_[i].ts, pb_[j].ts);
      if (d > max_dt_) continue;
      Key k{d, pa_[i].idx, pb_[j].idx};
      if (!best || k < *best) best = k;
    }
    return best;
  };

  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < pa_.size(); ++i) {
      auto best = best_of_a(i);
      if (!best) continue;
      const auto& [key, j] = *best;
      const int64_t d = std::get<0>(key);
      if (best_key_of_b(j) != key) continue;  // pb_[j] has a better candidate
      // A future candidate of a (or b) has |dt| >= the bound and a later b (or a) index, so it loses ties:
      // the pair is final when d <= both bounds.
      if (!(d <= future_b(pa_[i].ts) && d <= future_a(pb_[j].ts))) continue;
      resolve_a(pa_[i].idx, pb_[j].idx);
      pa_.erase(pa_.begin() + std::ptrdiff_t(i));
      pb_.erase(pb_.begin() + std::ptrdiff_t(j));
      changed = true;
      break;
    }
  }
  // Stamps with no candidate left and none to come.
  for (std::size_t i = 0; i < pa_.size();) {
    if (!best_of_a(i) && future_b(pa_[i].ts) > max_dt_) {
      resolve_a(pa_[i].idx, std::nullopt);
      pa_.erase(pa_.begin() + std::ptrdiff_t(i));
    } else {
      ++i;
    }
  }
  for (std::size_t j = 0; j < pb_.size();) {
    if (!best_key_of_b(j) && future_a(pb_[j].ts) > max_dt_) {
      unmatched_.emplace_back(false, pb_[j].idx);
      pb_.erase(pb_.begin() + std::ptrdiff_t(j));
    } else {
      ++j;
    }
  }
}

std::optional<StampPair> OnlineAssociator::pop_pair() {
  if (pairs_.empty()) return std::nullopt;
  StampPair p = pairs_.front();
  pairs_.pop_front();
  return p;
}

std::vector<std::pair<bool, std::size_t>> OnlineAssociator::pop_unmatched() {
  std::vector<std::pair<bool, std::size_t>> out;
  out.swap(unmatched_);
  return out;
}

}  // namespace gf::io
