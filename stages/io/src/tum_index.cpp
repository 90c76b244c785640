#include "graspflow/stages/io/tum_index.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace gf::io {
namespace {

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::optional<double> parse_double(std::string_view s) {
  double v = 0;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b != e && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Calls fn(line_number, fields) for each content line; counts comments.
template <typename Fn>
void for_each_line(std::string_view text, int& comments, Fn fn) {
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t nl = text.find('\n', pos);
    std::string_view line =
        text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::size_t first = line.find_first_not_of(" \t");
    if (first != std::string_view::npos) {
      if (line[first] == '#')
        ++comments;
      else
        fn(line_no, split_fields(line));
    }
    if (nl == std::string_view::npos) break;
    pos = nl + 1;
  }
}

IndexIssue issue(const std::string& file, int line, std::string reason, const std::string& what) {
  return {file, line, std::move(reason), file + ":" + std::to_string(line) + ": " + what};
}

std::string show(std::string_view s) {
  std::string out(s.substr(0, 40));
  if (s.size() > 40) out += "...";
  return "'" + out + "'";
}

}  // namespace

std::optional<int64_t> parse_stamp_ns(std::string_view s) {
  if (s.empty()) return std::nullopt;
  bool neg = false;
  if (s[0] == '-' || s[0] == '+') {
    neg = s[0] == '-';
    s.remove_prefix(1);
  }
  std::size_t dot = s.find('.');
  std::string_view ip = s.substr(0, dot);
  std::string_view fp = dot == std::string_view::npos ? std::string_view() : s.substr(dot + 1);
  if (ip.empty() && fp.empty()) return std::nullopt;
  auto digits = [](std::string_view d) {
    return std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(ip) || !digits(fp)) return std::nullopt;
  constexpr int64_t kMaxSec = std::numeric_limits<int64_t>::max() / 1'000'000'000 - 1;
  int64_t sec = 0;
  for (char c : ip) {
    sec = sec * 10 + (c - '0');
    if (sec > kMaxSec) return std::nullopt;
  }
  int64_t frac = 0;
  for (std::size_t i = 0; i < 9; ++i) frac = frac * 10 + (i < fp.size() ? fp[i] - '0' : 0);
  if (fp.size() > 9 && fp[9] >= '5') ++frac;  // round half up on the 10th decimal
  int64_t ns = sec * 1'000'000'000 + frac;
  return neg ? -ns : ns;
}

TumIndex parse_tum_index(std::string_view text, const std::string& file) {
  TumIndex out;
  for_each_line(text, out.comment_lines, [&](int line, const std::vector<std::string_view>& f) {
    if (f.size() != 2) {
      out.issues.push_back(issue(file, line, "bad index line",
                                 "expected 2 fields (timestamp path), got " + std::to_string(f.size())));
      return;
    }
    auto ts = parse_stamp_ns(f[0]);
    if (!ts) {
      out.issues.push_back(
          issue(file, line, "bad index line", "timestamp " + show(f[0]) + " is not a number"));
      return;
    }
    if (!out.entries.empty() && *ts <= out.entries.back().ts_ns) {
      out.issues.push_back(issue(file, line, "non-increasing timestamp",
                                 "timestamp " + std::string(f[0]) +
                                     " is not after the previous entry's (line " +
                                     std::to_string(out.entries.back().line) + ")"));
      return;
    }
    out.entries.push_back({*ts, std::string(f[1]), line});
  });
  return out;
}

TumTrajectory parse_tum_trajectory(std::string_view text, const std::string& file) {
  TumTrajectory out;
  int comments = 0;
  for_each_line(text, comments, [&](int line, const std::vector<std::string_view>& f) {
    if (f.size() != 8) {
      out.issues.push_back(
          issue(file, line, "bad index line",
                "expected 8 fields (timestamp tx ty tz qx qy qz qw), got " + std::to_string(f.size())));
      return;
    }
    auto ts = parse_stamp_ns(f[0]);
    if (!ts) {
      out.issues.push_back(
          issue(file, line, "bad index line", "timestamp " + show(f[0]) + " is not a number"));
      return;
    }
    double v[7];
    for (int i = 0; i < 7; ++i) {
      auto d = parse_double(f[std::size_t(i) + 1]);
      if (!d) {
        out.issues.push_back(
            issue(file, line, "bad index line",
                  "field " + std::to_string(i + 2) + " " + show(f[std::size_t(i) + 1]) + " is not a number"));
        return;
      }
      v[i] = *d;
    }
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (!(q.norm() > 1e-6)) {
      out.issues.push_back(issue(file, line, "bad index line", "quaternion has zero norm"));
      return;
    }
    if (!out.poses.empty() && *ts <= out.poses.back().ts_ns) {
      out.issues.push_back(issue(file, line, "non-increasing timestamp",
                                 "timestamp " + std::string(f[0]) +
                                     " is not after the previous entry's (line " +
                                     std::to_string(out.poses.back().line) + ")"));
      return;
    }
    out.poses.push_back({*ts, Eigen::Vector3d(v[0], v[1], v[2]), q.normalized(), line});
  });
  return out;
}

std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<PoseEntry>& poses, int64_t ts) {
  if (poses.empty() || ts < poses.front().ts_ns || ts > poses.back().ts_ns) return std::nullopt;
  auto it = std::lower_bound(poses.begin(), poses.end(), ts,
                             [](const PoseEntry& p, int64_t t) { return p.ts_ns < t; });
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (it->ts_ns == ts) {
    T.linear() = it->q.toRotationMatrix();
    T.translation() = it->t;
    return T;
  }
  const PoseEntry& b = *it;
  const PoseEntry& a = *(it - 1);
  const double s = double(ts - a.ts_ns) / double(b.ts_ns - a.ts_ns);
  T.linear() = a.q.slerp(s, b.q).toRotationMatrix();
  T.translation() = (1 - s) * a.t + s * b.t;
  return T;
}

}  // namespace gf::io
