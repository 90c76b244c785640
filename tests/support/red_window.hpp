// A colour inside detect_red's window (hue within 8 of red, of 180; saturation 130-230; value 90-210),
// drawn at random: reddish wood, a red carpet, a red-brown table. For generated scenes whose surfaces
// are of the objects' colour.
#pragma once

#include <array>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

namespace gf::test {

// RGB 0-255. Three draws, in the order hue, saturation, value.
inline std::array<int, 3> random_red_window_color(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  const double h = (std::lround(16 * U(rng)) + 172) % 180;
  const double s = 130 + 100 * U(rng);
  const double v = 90 + 120 * U(rng);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(h, s, v)), rgb;
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
  const cv::Vec3b c = rgb.at<cv::Vec3b>(0, 0);
  return {c[0], c[1], c[2]};
}

}  // namespace gf::test
