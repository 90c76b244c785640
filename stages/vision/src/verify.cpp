#include "graspflow/stages/vision/verify.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "graspflow/stages/vision/contour_tools.hpp"

namespace gf::vision {

Verdict verify_blob(const Blobs& blobs, const VerifyConfig& cfg, const Camera* camera) {
  Verdict v;
  cv::Size size = blobs.image_size;
  if ((size.width <= 0 || size.height <= 0) && camera) size = {camera->width, camera->height};
  if (size.width <= 0 || size.height <= 0)
    throw std::invalid_argument("verify: image size unknown (blobs carry none and no camera is connected)");
  const Blob* selected = select_blob(blobs, cfg.blob_index, v.reason);
  if (!selected) return v;
  const Blob& b = *selected;
  const auto sides = borders_touched(b.bbox, size, cfg.border_margin_px);
  if (!sides.empty()) {
    v.reason = "blob touches the " + join_words(sides) + (sides.size() > 1 ? " borders" : " border") +
               " (margin " + std::to_string(cfg.border_margin_px) + " px)";
    return v;
  }
  const cv::Point2d centre = camera ? cv::Point2d(camera->cx, camera->cy)
                                    : cv::Point2d(0.5 * (size.width - 1), 0.5 * (size.height - 1));
  const double dist = std::hypot(b.center.x - centre.x, b.center.y - centre.y);
  const double limit = cfg.center_radius_frac * 0.5 * std::min(size.width, size.height);
  if (dist > limit) {
    char buf[120];
    std::snprintf(buf, sizeof buf, "centre %.0f px from image centre, limit %.0f px", dist, limit);
    v.reason = buf;
    return v;
  }
  v.ok = true;
  return v;
}

}  // namespace gf::vision
