// contour_axis: yaw of a lying cylinder from the principal axis of its blob, the cheap alternative to
// fitting a cylinder in 3D.
//
// Image: the major axis of the region's second central moments (polygon moments of the outer contour),
// angle from image +x toward +y (down), folded into (-90, 90]. Blobs whose elongation (major / minor
// extent) is below `min_elongation` have no defined axis: refused with a reason.
// World (camera and pose given): the blob's pixel centroid and the two ends of its major axis
// (centroid +- half the major extent, sqrt(12 lambda) as for a uniform rectangle) are cast as rays through
// the pinhole camera and intersected with the horizontal plane z = `axis_height_m` (world frame; 0.04 m is
// the axis of an 8 cm cylinder lying on a floor at z = 0). The axis is the direction between the two end
// points, the yaw its atan2(y, x) folded into (-90, 90]; centre, length and radius are the silhouette's
// (centroid point, major extent, half the minor extent, projected on that plane), approximate by nature.
// Measured (tests/stages/test_contour_axis.cpp, true cylinder outlines): 0.06 deg mean, 0.19 deg max with a
// camera 1 m up looking straight down or tilted 35 degrees. Projecting the whole outline onto the plane and
// taking its moments there was tried and is worse under tilt (1.4 deg mean, 3.0 deg max): the caps shear
// the projected outline into a parallelogram, whose principal axis leaves its long edges.
// Rays that miss the plane (parallel or behind the camera) are refused with a reason.
#pragma once

#include <string>

#include "graspflow/stages/types.hpp"

namespace gf::vision {

struct AxisConfig {
  int blob_index = 0;
  double axis_height_m = 0.04;
  double min_elongation = 1.5;
};

struct AxisResult {
  bool valid = false;
  double image_yaw_deg = 0;  // always set when the blob has an axis
  double elongation = 0;
  Cylinder cylinder;   // world axis when camera and pose were given (cylinder.valid), else reason set
  double yaw_deg = 0;  // world yaw when cylinder.valid, else the image yaw; NaN when refused
  std::string reason;
};

// camera / pose may be null (image yaw only).
AxisResult contour_axis(const Blobs& blobs, const AxisConfig& config, const Camera* camera = nullptr,
                        const Pose* pose = nullptr);

}  // namespace gf::vision
