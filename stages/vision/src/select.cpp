#include "graspflow/stages/vision/select.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "graspflow/stages/vision/contour_tools.hpp"

namespace gf::vision {

namespace {

template <class... A>
std::string fmt(const char* f, A... a) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a...);
  return buf;
}

}  // namespace

const char* to_string(SelectPolicy p) {
  switch (p) {
    case SelectPolicy::Largest:
      return "largest";
    case SelectPolicy::NearestCenter:
      return "nearest_center";
    case SelectPolicy::BestFit:
      return "best_fit";
  }
  return "?";
}

SelectPolicy parse_select_policy(const std::string& name) {
  for (SelectPolicy p : {SelectPolicy::Largest, SelectPolicy::NearestCenter, SelectPolicy::BestFit})
    if (name == to_string(p)) return p;
  throw std::invalid_argument("unknown selection policy `" + name +
                              "`; policies: largest, nearest_center, best_fit");
}

double fit_score(const Cylinder& c, const SelectConfig& cfg) {
  if (!c.valid) return 0;
  const double dr = (c.radius_m - cfg.expected_radius_m) / std::max(cfg.radius_tolerance_m, 1e-9);
  return c.inlier_ratio * std::min(1.0, c.arc_deg / std::max(cfg.full_arc_deg, 1e-9)) *
         std::exp(-0.5 * dr * dr);
}

Selection select_candidate(const Blobs& blobs, const std::vector<CandidateFit>& fits, const SelectConfig& cfg,
                           const cv::Point2d* image_center, const std::vector<CandidatePoint>* points,
                           const Eigen::Vector3d* target) {
  const std::size_t n = blobs.items.size();
  if (!fits.empty() && fits.size() != n)
    throw std::invalid_argument("select: " + std::to_string(fits.size()) + " fits for " + std::to_string(n) +
                                " blobs (one fit per blob expected)");
  if (points && target && points->size() != n)
    throw std::invalid_argument("select: " + std::to_string(points->size()) + " points for " +
                                std::to_string(n) + " blobs (one point per blob expected)");
  // nearest_center in 3-D: a target and at least one candidate with a point.
  bool in3d = false;
  if (cfg.policy == SelectPolicy::NearestCenter && points && target)
    for (const auto& q : *points) in3d = in3d || q.valid;
  if (cfg.policy == SelectPolicy::BestFit && fits.empty())
    throw std::invalid_argument(
        "select: policy best_fit needs one cylinder fit per blob (connect cylinders)");
  cv::Point2d centre;
  if (cfg.policy == SelectPolicy::NearestCenter && !in3d) {
    if (image_center) {
      centre = *image_center;
    } else if (blobs.image_size.area() > 0) {
      centre = {(blobs.image_size.width - 1) / 2.0, (blobs.image_size.height - 1) / 2.0};
    } else {
      throw std::invalid_argument("select: nearest_center needs the image centre (connect camera)");
    }
  }
  Selection out;
  if (n == 0) {
    out.reason = blobs.reason.empty() ? "no candidate" : "no candidate (" + blobs.reason + ")";
    return out;
  }
  // Eligibility and score per candidate; higher is better.
  std::vector<double> score(n, 0);
  std::vector<std::string> barred(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Blob& b = blobs.items[i];
    if (!fits.empty()) {
      if (!fits[i].fit) {
        barred[i] = "no fit: " + fits[i].error;
        continue;
      }
      if (!fits[i].fit->valid) {
        barred[i] = "fit refused: " + fits[i].fit->reason;
        continue;
      }
    }
    switch (cfg.policy) {
      case SelectPolicy::Largest:
        score[i] = b.area_px;
        break;
      case SelectPolicy::NearestCenter:
        if (!in3d) {
          score[i] = -cv::norm(b.center - centre);
        } else if ((*points)[i].valid) {
          score[i] = -((*points)[i].p - *target).norm();
        } else {
          barred[i] = "no 3-D point to compare with the target: " + (*points)[i].error;
        }
        break;
      case SelectPolicy::BestFit:
        score[i] = fit_score(*fits[i].fit, cfg);
        break;
    }
  }
  int best = -1;
  for (std::size_t i = 0; i < n; ++i)
    if (barred[i].empty() && (best < 0 || score[i] > score[std::size_t(best)])) best = int(i);
  out.rejected.policy = to_string(cfg.policy);
  if (best >= 0) {
    out.index = best;
    out.score = score[std::size_t(best)];
  } else {
    out.reason = "no candidate is eligible (" + std::to_string(n) + " refused)";
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (int(i) == best) continue;
    Rejection r;
    r.index = int(i);
    r.center_px = blobs.items[i].center;
    if (!barred[i].empty()) {
      r.reason = barred[i];
    } else {
      r.score = score[i];
      const double w = score[std::size_t(best)];
      const std::string of = " of candidate " + std::to_string(best);
      switch (cfg.policy) {
        case SelectPolicy::Largest:
          r.reason = fmt("area %.0f px < %.0f px", score[i], w) + of;
          break;
        case SelectPolicy::NearestCenter:
          r.reason = in3d ? fmt("%.3f m from the target > %.3f m", -score[i], -w) + of
                          : fmt("centre %.1f px from the image centre > %.1f px", -score[i], -w) + of;
          break;
        case SelectPolicy::BestFit: {
          const Cylinder& c = *fits[i].fit;
          r.reason = fmt("fit score %.3f < %.3f", score[i], w) + of +
                     fmt(" (radius %.4f m, inlier ratio %.2f", c.radius_m, c.inlier_ratio) +
                     fmt(", arc %.0f deg)", c.arc_deg);
          break;
        }
      }
    }
    out.rejected.items.push_back(std::move(r));
  }
  return out;
}

namespace {

// Whether two fits describe one cylinder: parallel axes, axis lines close, equal radii.
bool same_cylinder(const Cylinder& a, const Cylinder& b, const AcceptConfig& cfg) {
  const double cosang = std::abs(a.axis.normalized().dot(b.axis.normalized()));
  if (cosang < std::cos(cfg.same_axis_deg * 3.14159265358979323846 / 180)) return false;
  if (std::abs(a.radius_m - b.radius_m) > cfg.same_radius_m) return false;
  auto line_dist = [](const Cylinder& from, const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p - from.center;
    return (q - q.dot(from.axis) * from.axis).norm();
  };
  return std::max(line_dist(a, b.center), line_dist(b, a.center)) <= cfg.same_line_m;
}

}  // namespace

Acceptance accept_cylinders(const Blobs& blobs, const std::vector<CandidateFit>& fits,
                            const std::vector<CandidateVerdict>& verdicts, const AcceptConfig& cfg,
                            const std::vector<CandidateFit>& seconds) {
  const std::size_t n = blobs.items.size();
  if (fits.size() != n || (!verdicts.empty() && verdicts.size() != n) ||
      (!seconds.empty() && seconds.size() != n))
    throw std::invalid_argument("accept_cylinders: " + std::to_string(fits.size()) + " fits, " +
                                std::to_string(verdicts.size()) + " verdicts and " +
                                std::to_string(seconds.size()) + " second fits for " + std::to_string(n) +
                                " blobs (one per blob expected)");
  Acceptance out;
  // Candidates 0..n-1 are the blobs' fits, n..2n-1 their second fits (when given).
  const std::size_t m = seconds.empty() ? n : 2 * n;
  std::vector<std::string> why(m);
  auto fit_of = [&](std::size_t i) -> const CandidateFit& { return i < n ? fits[i] : seconds[i - n]; };
  std::vector<double> ellipse(n, -1);  // each blob's ellipse_rms_px, once, where a valid fit asks
  auto ellipse_of = [&](std::size_t b) {
    if (ellipse[b] < 0) ellipse[b] = ellipse_rms_px(blobs.items[b].contour);
    return ellipse[b];
  };
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t b = i % n;
    std::string verdict;  // why the verdict is not ok, "" when it is (or there is none)
    if (!verdicts.empty() && !verdicts[b].verdict)
      verdict = "no verdict: " + verdicts[b].error;
    else if (!verdicts.empty() && !verdicts[b].verdict->ok)
      verdict = verdicts[b].verdict->reason;
    std::string fit;
    if (!fit_of(i).fit)
      fit = "no fit: " + fit_of(i).error;
    else if (!fit_of(i).fit->valid)
      fit = fit_of(i).fit->reason;
    else if (cfg.max_ellipse_rms_px > 0 && ellipse_of(b) <= cfg.max_ellipse_rms_px) {
      char buf[220];
      std::snprintf(buf, sizeof buf,
                    "its outline is an ellipse within %.2f px rms <= max_ellipse_rms_px %.2f (a cylinder's "
                    "has straight sides): a ball or a fruit seen whole, not a cylinder",
                    ellipse[b], cfg.max_ellipse_rms_px);
      fit = buf;
    }
    if (!verdict.empty() && (cfg.refuse_on_verdict || !fit.empty()))
      why[i] = fit.empty() ? verdict : verdict + "; " + fit;
    else
      why[i] = fit;
  }
  // Duplicates: the candidate with more inliers stays.
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < m && why[i].empty(); ++j) {
      if (j == i || !why[j].empty()) continue;
      const Cylinder &a = *fit_of(i).fit, &b = *fit_of(j).fit;
      if (same_cylinder(a, b, cfg) && (b.inliers > a.inliers || (b.inliers == a.inliers && j < i)))
        why[i] = "the same cylinder as candidate " + std::to_string(j % n) + " (which has more inliers)";
    }
  for (std::size_t i = 0; i < m; ++i) {
    if (why[i].empty()) {
      out.accepted.push_back(int(i));
      continue;
    }
    if (i >= n) continue;  // a second fit is not a candidate of its own
    Rejection r;
    r.index = int(i);
    r.center_px = blobs.items[i].center;
    r.reason = why[i];
    out.rejected.items.push_back(std::move(r));
  }
  return out;
}

}  // namespace gf::vision
