// A cylinder's radius from its depth and its colour outline together. Depth alone leaves a narrow arc
// (a can half hidden by another, or seen at the edge of a noisy depth image) free to trade its radius
// against the depth of its axis: the sliver of a can behind another fits 10 mm small in the simulator's
// Kinect noise, and the part-hidden YCB soup can 7 mm large on its Xtion depth, with residuals as small as
// the truth's. The colour image fixes what depth cannot: where the surface turns away from the camera (its
// limb), the line of sight is tangent to the cylinder, and the colour outline there is sharp to a pixel,
// while depth there is missing or noisy (grazing angles).
//
// refine_with_outline looks for the limbs of a fitted cylinder at `stations` cross-sections over the
// middle 70% of its fitted length. At each, for either limb, it walks the colour mask across the projected
// limb (search_frac radii either way, 4 pixels at least) for the boundary nearest to it: inside for 2
// pixels, outside for 2. A boundary counts as a limb only when what lies beyond it is farther than the
// cylinder or has no depth: something nearer hides the cylinder there (an occluding edge, not its limb),
// and a mask that does not end (a touching object of the same colour) tells nothing. Each limb found is a
// line of sight tangent to the cylinder.
//
// The depth points are the pixels of the mask (every stride_px) whose points lie within point_tolerance_m
// of the surface and within the fitted length less end_trim_m at either end (no lid, no rim). The axis
// point (2 DOF across the axis) and the radius are then fitted to both, Gauss-Newton on the points'
// radial residuals and the limbs' (distance of the line of sight to the axis, less the radius), each
// weighted by its noise: the points' robust sigma, a limb's pixel_sigma_px at its depth. The points are
// re-selected and the limbs sought again around the new fit, `rounds` times. The axis direction stays.
//
// With fewer than min_limbs limbs the fit passes unchanged (nothing to tell). It is refused when, after
// the joint fit, the limbs still sit more than max_limb_px out of or into where the fit puts them: the
// median signed offset of each side, averaged over the sides seen, so that an offset between the colour
// and the depth image (real RGB-D cameras register them to 1-3 px; it moves one side out and the other in)
// does not count. Then the outline and the depth disagree, and no cylinder explains both.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct OutlineConfig {
  int stations = 9;                  // cross-sections over the middle 70% of the fitted length
  double search_frac = 0.5;          // look for a limb this many radii either side of the fitted one
  double pixel_sigma_px = 1.0;       // a limb's position noise in the colour image
  double point_tolerance_m = 0.006;  // a depth point this close to the surface is on it
  int stride_px = 2;                 // depth points: every stride_px-th pixel of the mask, both ways
  double end_trim_m = 0.01;          // depth points: not this close to either end (lids, rims)
  int min_limbs = 2;                 // fewer limbs found: the fit passes unchanged
  double max_limb_px = 2.5;          // limbs this far from the joint fit (median): refused
  int rounds = 3;                    // limbs and points found again around each new fit
};

struct OutlineReport {
  int limbs = 0;               // limbs found (both sides, all stations) in the last round
  int points = 0;              // depth points used in the last round
  double radius_in_m = 0;      // the fit's radius before
  double limb_px_in = 0;       // median distance of the limbs from where the input fit puts them, pixels
  double limb_px_out = 0;      // ... from where the joint fit puts them
  double disagreement_px = 0;  // mean over the sides seen of the median signed offset (+ out) of their limbs
};

// The cylinder with its axis point and radius fitted to its depth and its limbs, unchanged when too few
// limbs show, or valid = false with the reason when the two disagree. `mask`: CV_8UC1 colour mask (the
// object's colour, before any depth test: a limb has no depth); `depth`: CV_32FC1 metres (NaN = missing),
// both registered to `cam`; `T_world_camera`: the cylinder's frame. A cylinder already invalid is
// returned as it is. Throws std::invalid_argument when the images are not of those types and one size.
Cylinder refine_with_outline(const Cylinder& cylinder, const cv::Mat& mask, const cv::Mat& depth,
                             const Camera& cam, const Eigen::Isometry3d& T_world_camera,
                             const OutlineConfig& cfg = {}, OutlineReport* report = nullptr);

}  // namespace gf::geometry
