// hsv_threshold: select the pixels of an RGB image whose HSV colour lies inside a box.
//
// The mask is bit for bit what OpenCV gives for
//   cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV); cv::inRange(hsv, {h0, s0, v0}, {h1, s1, v1}, mask);
// and, when the hue range wraps around 180 (h0 > h1, e.g. [170, 10] for red), the OR of the two ranges
// [h0, 179] and [0, h1]. It is computed without any HSV image: the constructor runs cv::cvtColor once over
// all 2^24 RGB colours (exact by construction; about 0.1 s, shared between nodes with the same box) and keeps
// the decision in a 2 MiB bit table indexed b << 16 | g << 8 | r, which is the low 24 bits of a 32-bit
// little-endian load at the pixel. apply() is then one load, one mask and one bit test per pixel
// (about 0.2 ms for 640x480 on one core, 3x faster than cvtColor + inRange: tests/bench/vision/bench_blobs).
// A two-level table (8x8x8 blocks, 64 KiB) was measured too: fewer cache misses but more instructions per
// pixel, and 40 % slower on these frames.
// Before the table, an exact reject: the table also records the smallest channel spread max - min and the
// smallest max(r, g, b) of any colour it selects; a pixel below either cannot be selected. With SSE2 that
// test runs on 5 pixels per 16-byte load (channel max/min by byte shifts), 15 pixels written as one store
// of zeros when none is a candidate; otherwise those and the next 45 pixels go to the table directly, so
// where candidates are dense (a coloured background) the test costs one check per 60 pixels. A grey floor
// is rejected outright: 4.0 -> 1.6 M instructions on bench_graph's top_grasp frame; bench_blobs' scan
// frames, mostly candidates, measure as before (hsv_vs_cvtcolor_inrange_speedup 2.81-2.89 vs 2.84-2.96).
//
//   gf::vision::HsvThreshold red({.hue = {170, 10}, .saturation = {120, 255}, .value = {70, 255}});
//   cv::Mat mask = red.apply(rgb);  // CV_8UC1, 255 inside the box
//
// Thread safety: apply() is const and may run on several frames at once.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace gf::vision {

struct HsvConfig {
  std::pair<int, int> hue{170, 10};          // OpenCV units 0-179; lo > hi wraps around 180
  std::pair<int, int> saturation{120, 255};  // 0-255, lo <= hi
  std::pair<int, int> value{70, 255};        // 0-255, lo <= hi
};

class HsvThreshold {
 public:
  // Throws std::invalid_argument when a bound lies outside its range or saturation/value lo > hi.
  explicit HsvThreshold(const HsvConfig& config);

  // rgb: CV_8UC3 in RGB order. Throws std::invalid_argument on another type or an empty image.
  cv::Mat apply(const cv::Mat& rgb) const;
  void apply(const cv::Mat& rgb, cv::Mat& mask) const;

  // The decision for one colour.
  bool selects(uint8_t r, uint8_t g, uint8_t b) const {
    const uint32_t i = (uint32_t(b) << 16) | (uint32_t(g) << 8) | r;
    return ((*bits_)[i >> 6] >> (i & 63)) & 1u;
  }
  const HsvConfig& config() const { return config_; }

 private:
  HsvConfig config_;
  std::shared_ptr<const std::vector<uint64_t>> bits_;  // 2^24 bits, index b << 16 | g << 8 | r
  // Every selected colour has max - min >= min_spread_ and max >= min_max_ (256 when none is selected).
  int min_spread_ = 0, min_max_ = 0;
};

// One-shot form (builds the table each call: use HsvThreshold for a stream).
cv::Mat hsv_threshold(const cv::Mat& rgb, const HsvConfig& config);

// The OpenCV reference: cvtColor + inRange (two OR-ed when the hue wraps). Tests and benches compare with it.
cv::Mat hsv_threshold_reference(const cv::Mat& rgb, const HsvConfig& config);

}  // namespace gf::vision
