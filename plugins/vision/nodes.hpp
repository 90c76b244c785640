// Registration functions of the vision plugin's nodes, one per adapter file.
#pragma once

#include "graspflow/core/registry.hpp"

namespace gf::vision {
void register_hsv_threshold(Registry& r);
void register_blob_detect(Registry& r);
void register_circularity(Registry& r);
void register_contour_axis(Registry& r);
void register_verify(Registry& r);
}  // namespace gf::vision
