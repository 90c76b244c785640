// Contour and moment helpers shared by blob_detect, circularity, contour_axis and verify (one copy each).
//
// Conventions: contours are OpenCV point lists through the centres of a region's boundary pixels
// (cv::findContours with CHAIN_APPROX_NONE, so consecutive points are 8-neighbours); image x right, y down.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::vision {

// The outer contour (CHAIN_APPROX_NONE) of the largest 8-connected region of `binary` (non-zero = in),
// shifted by `offset` (the ROI's origin in the full image). Empty when `binary` has no pixel.
std::vector<cv::Point> outer_contour(const cv::Mat& binary, cv::Point offset = {0, 0});

// Length of the region's outline estimated from its 8-connected contour, for circularity.
// cv::arcLength of a pixel contour is biased twice: the 8-chain over-estimates the length of a smooth curve
// by about 5.5 % (8(2 sqrt 2 - 2) / 2 pi for a circle), and the contour runs through the boundary pixels'
// centres, half a pixel inside the region whose pixel count is the area. This estimate uses the
// Vossepoel-Smeulders corner-count formula (0.980 n_even + 1.406 n_odd - 0.091 n_corners, unbiased for
// straight and smooth edges at any angle) and adds pi (the outline pushed out by half a pixel). A
// digital disk of radius 8..80 px then has 4 pi A / P^2 within a few per cent of 1.
double outline_length_px(const std::vector<cv::Point>& contour);

// 4 pi A / P^2 with A = area_px (pixel count) and P = outline_length_px(contour).
double circularity_of(double area_px, const std::vector<cv::Point>& contour);

// Second-moment principal axis of the region a contour encloses (polygon moments, Green's theorem).
struct PrincipalAxis {
  bool valid = false;                 // false for a degenerate contour (zero area)
  cv::Point2d center;                 // centroid of the polygon
  double angle_rad = 0;               // major axis from +x toward +y (image down), in (-pi/2, pi/2]
  double major_px = 0, minor_px = 0;  // extents of the uniform rectangle with these moments: sqrt(12 lambda)
  double elongation() const { return minor_px > 0 ? major_px / minor_px : 0; }
};
PrincipalAxis principal_axis(const std::vector<cv::Point>& contour);

// Least-squares circle through points (algebraic Kasa fit), with the RMS radial residual.
struct CircleFit {
  bool valid = false;
  cv::Point2d center;
  double radius = 0, rms = 0;
  double span_rad = 0;  // angle the points cover around the centre (largest gap removed), 0..2 pi
};
CircleFit fit_circle(const std::vector<cv::Point>& points);

// How far a contour lies from the ellipse that fits it (cv::fitEllipseDirect, Fitzgibbon's direct fit):
// the RMS of each point's first-order (Sampson) distance to it, px. A whole ellipse drawn in pixels gives
// about 0.26 px (its boundary pixels' centres lie within half a pixel of it); an outline with straight
// sides meeting curved ends (a cylinder's, seen from the side or obliquely) lies farther from any ellipse.
// Infinity for fewer than 6 points or a degenerate fit.
double ellipse_rms_px(const std::vector<cv::Point>& contour);

// Which image borders a box comes within `margin_px` of: "left", "top", "right", "bottom" (in that order).
std::vector<std::string> borders_touched(const cv::Rect& bbox, cv::Size image, int margin_px);
// "left", "left and top", "left, top and right".
std::string join_words(const std::vector<std::string>& words);

// The blob a stage works on, or null with `why` set: "no blob (empty mask)" (the list's own reason), or
// "no blob at index 2 (2 blobs)".
const Blob* select_blob(const Blobs& blobs, int index, std::string& why);

// Angle folded into (-90, 90] degrees (an axis has no sign).
double fold_axis_deg(double deg);

}  // namespace gf::vision
