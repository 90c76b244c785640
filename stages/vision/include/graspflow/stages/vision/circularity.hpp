// circularity: lying or standing cylinder, from the shape of its blob seen from above.
//
// C = 4 pi A / P^2 with A the pixel count and P the outline length estimated without the digital-contour
// bias (contour_tools.hpp: outline_length_px). A standing cylinder seen from the top is a disk (C near 1),
// a lying one a rectangle (8 x 20 cm: C near 0.5).
//
// Whole blob (no pixel within `border_margin_px` of the image border): C >= threshold -> Standing, else
// Lying. Blob cut by the border: its C says little (a half disk has C = 0.75), so the decision uses the
// part of the contour away from the border (the free contour):
//   - it is a circular arc (circle fit RMS <= max(1 px, 3 % of R), spanning >= 150 degrees, and every
//     contour point, border side included, lies within 1.08 R + 2 px of its centre: the rounded end of a
//     lying cylinder is an arc too, but the body reaches beyond the circle) -> Standing, reason "cut by the
//     <side> border: free contour is a circular arc (R = 41.2 px)";
//   - it is clearly not one (RMS > max(1.5 px, 6 % of R), or R > 3x the blob's size: straight edges) and
//     the visible C is at least 0.03 below the threshold (a standing cylinder seen obliquely shows straight
//     walls too) -> Lying, reason "cut by the ... border: free contour has straight edges";
//   - otherwise Unknown with the reason.
// No blob at `blob_index` -> Unknown, reason "no blob" (with the blobs' own reason).
#pragma once

#include "graspflow/stages/types.hpp"

namespace gf::vision {

struct CircularityConfig {
  double threshold = 0.8;
  int blob_index = 0;
  int border_margin_px = 2;
};

// The image size comes from blobs.image_size; when it is unknown (0 x 0) a blob with touches_border set is
// Unknown.
BlobClass classify_circularity(const Blobs& blobs, const CircularityConfig& config = {});

}  // namespace gf::vision
