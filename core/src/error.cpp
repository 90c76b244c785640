#include "graspflow/core/error.hpp"

#include <algorithm>
#include <sstream>

namespace gf {

std::string Diagnostic::str() const {
  std::string s;
  if (!file.empty()) s += file;
  if (!pointer.empty()) s += (s.empty() ? "" : ":") + pointer;
  if (!s.empty()) s += ": ";
  if (!node.empty()) s += "[node " + node + "] ";
  return s + message;
}

std::string format(const std::vector<Diagnostic>& diagnostics) {
  std::string s;
  for (const auto& d : diagnostics) s += "error: " + d.str() + "\n";
  return s;
}

ValidationError::ValidationError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(format(diagnostics)), diagnostics_(std::move(diagnostics)) {}

static std::string stamp(int64_t ns) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(6);
  o << static_cast<double>(ns) * 1e-9;
  return o.str();
}

StageError::StageError(std::string node, std::string stage, int64_t ts, const std::string& what)
    : std::runtime_error("node `" + node + "` (stage " + stage + ") failed on frame t=" + stamp(ts) +
                         " s: " + what),
      node_(std::move(node)),
      stage_(std::move(stage)),
      timestamp_ns_(ts) {}

static std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t sub = prev[j - 1] + (std::tolower(a[i - 1]) == std::tolower(b[j - 1]) ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::optional<std::string> closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::optional<std::string> best;
  std::size_t best_d = std::max<std::size_t>(1, word.size() / 3) + 1;  // likely typos only
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    bool prefix = !word.empty() && (c.rfind(word, 0) == 0 || word.rfind(c, 0) == 0);
    if (prefix) d = std::min<std::size_t>(d, 1);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string suggest(const std::string& word, const std::vector<std::string>& candidates,
                    const std::string& what) {
  std::string s;
  if (auto c = closest(word, candidates)) s = "did you mean `" + *c + "`? ";
  s += what + ": ";
  if (candidates.empty()) return s + "(none)";
  for (std::size_t i = 0; i < candidates.size(); ++i) s += (i ? ", " : "") + candidates[i];
  return s;
}

}  // namespace gf
