#include "graspflow/stages/vision/circularity.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "graspflow/stages/vision/contour_tools.hpp"

namespace gf::vision {

namespace {

std::string fmt(const char* f, double a, double b = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// How far below the threshold a cut blob's circularity must be to be called lying, and how much of a
// circle its free contour must span to be called standing. Measured on 100 simulated poses (37 cut): no
// wrong class, 22 refused; with 90 deg and no margin, 3 cut blobs were classified wrong.
constexpr double kCutLyingMargin = 0.03;
constexpr double kMinArcSpan = 150.0 * M_PI / 180.0;

}  // namespace

BlobClass classify_circularity(const Blobs& blobs, const CircularityConfig& cfg) {
  BlobClass out;
  const Blob* selected = select_blob(blobs, cfg.blob_index, out.reason);
  if (!selected) return out;
  const Blob& b = *selected;
  out.circularity = b.contour.empty()
                        ? (b.perimeter_px > 0 ? 4 * M_PI * b.area_px / (b.perimeter_px * b.perimeter_px) : 0)
                        : circularity_of(b.area_px, b.contour);
  const bool known_size = blobs.image_size.width > 0 && blobs.image_size.height > 0;
  const auto sides = known_size ? borders_touched(b.bbox, blobs.image_size, cfg.border_margin_px)
                                : std::vector<std::string>{};
  if (sides.empty() && !(b.touches_border && !known_size)) {
    out.kind = out.circularity >= cfg.threshold ? BlobClass::Standing : BlobClass::Lying;
    return out;
  }
  if (!known_size) {
    out.reason = "blob touches the image border and the image size is unknown";
    return out;
  }

  // Cut by the border: decide from the free contour.
  const std::string cut = "cut by the " + join_words(sides) + " border";
  const int m = cfg.border_margin_px;
  const cv::Size s = blobs.image_size;
  std::vector<cv::Point> free;
  for (const auto& p : b.contour)
    if (p.x > m && p.y > m && p.x < s.width - 1 - m && p.y < s.height - 1 - m) free.push_back(p);
  const CircleFit c = fit_circle(free);
  const double size = std::max(b.bbox.width, b.bbox.height);
  if (free.size() < 8 || !c.valid) {
    out.reason = cut + ": too little free contour to decide";
    return out;
  }
  // The whole blob (its border-side points too) must lie inside the arc's circle: the rounded end of a
  // lying cylinder seen obliquely is an arc too, but its body reaches far beyond that circle.
  double reach = 0;
  for (const auto& p : b.contour) reach = std::max(reach, std::hypot(p.x - c.center.x, p.y - c.center.y));
  const bool fits_inside =
      b.area_px <= 1.1 * M_PI * (c.radius + 1) * (c.radius + 1) && reach <= 1.08 * c.radius + 2;
  if (c.rms <= std::max(1.0, 0.03 * c.radius) && c.span_rad >= kMinArcSpan && fits_inside &&
      c.radius <= 3 * size) {
    out.kind = BlobClass::Standing;
    out.reason = cut + fmt(": free contour is a circular arc (R = %.1f px, RMS %.2f px)", c.radius, c.rms);
    return out;
  }
  const bool straight = c.rms > std::max(1.5, 0.06 * c.radius) || c.radius > 3 * size;
  // A standing cylinder seen obliquely and cut by the border shows straight walls too: decide lying only
  // when the visible part is clearly below the threshold, else leave it undecided.
  if (straight && out.circularity < cfg.threshold - kCutLyingMargin) {
    out.kind = BlobClass::Lying;
    out.reason =
        cut + fmt(": free contour has straight edges (circle fit RMS %.1f px, R = %.0f px)", c.rms, c.radius);
    return out;
  }
  out.reason =
      cut + fmt(": undecided (circle fit RMS %.2f px over %.0f deg)", c.rms, c.span_rad * 180 / M_PI);
  return out;
}

}  // namespace gf::vision
