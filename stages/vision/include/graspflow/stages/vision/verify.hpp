// verify: may a grasp be planned on this blob? Only when the object is whole and near the image centre.
//
// ok when the blob at `blob_index`
//   1. stays more than `border_margin_px` away from every image border (its bounding box), and
//   2. has its centre within `center_radius_frac` x min(width, height) / 2 of the image centre, the image
//      centre being the camera's principal point (cx, cy) when a camera is given, else ((w-1)/2, (h-1)/2).
// Otherwise not ok, with the first failing reason: "no blob (empty mask)", "blob touches the left border
// (margin 2 px)", "centre 210 px from image centre, limit 120 px".
// The image size is blobs.image_size, else the camera's width and height; neither is broken input
// (std::invalid_argument).
#pragma once

#include "graspflow/stages/types.hpp"

namespace gf::vision {

struct VerifyConfig {
  int blob_index = 0;
  double center_radius_frac = 0.5;
  int border_margin_px = 2;
};

Verdict verify_blob(const Blobs& blobs, const VerifyConfig& config = {}, const Camera* camera = nullptr);

}  // namespace gf::vision
