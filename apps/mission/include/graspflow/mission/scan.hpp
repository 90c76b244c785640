// The lawn-mower scan: the windows (hover points) that cover `drone.scan_area` at the scan altitude.
//
// The camera looks down in tricopter mode, heading +x: the image's long side (width) spans world y, its
// short side (height) spans world x. The footprint on a plane `coverage_height_m` above the floor is
// (height_px / fy, width_px / fx) * (camera height above that plane); windows are spaced by the footprint
// times (1 - overlap), rows along x, alternating direction in y (boustrophedon). Window centres are the
// camera's position (the body is offset so that the camera sits right above each centre).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace gf::mission {

struct ScanConfig {
  std::array<double, 4> area{0, 0, 2, 2};  // xmin, ymin, xmax, ymax (m, world)
  double altitude_m = 1.6;                 // camera height above the floor
  double overlap = 0.3;                    // fraction of the footprint shared by neighbouring windows
  double coverage_height_m = 0.0;          // plane the coverage is computed on (the highest support)
  int width_px = 640, height_px = 480;
  double fx = 525, fy = 525;
};

struct ScanPlan {
  std::vector<Eigen::Vector2d> windows;  // camera xy at each window, in flight order
  Eigen::Vector2d footprint_m{0, 0};     // (along x, along y) on the coverage plane
  Eigen::Vector2d spacing_m{0, 0};
};

// Throws std::invalid_argument for an empty area, overlap outside [0, 0.9] or an altitude not above the
// coverage plane.
ScanPlan plan_lawnmower(const ScanConfig& cfg);

}  // namespace gf::mission
