#include "graspflow/stages/vision/hsv_threshold.hpp"

#include <bit>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>

#include <opencv2/imgproc.hpp>

namespace gf::vision {

static_assert(std::endian::native == std::endian::little, "apply() reads pixels as little-endian words");

namespace {

void check_range(const char* name, std::pair<int, int> r, int max, bool ordered) {
  auto bad = [&](const std::string& why) {
    throw std::invalid_argument(std::string("hsv_threshold: ") + name + " [" + std::to_string(r.first) +
                                ", " + std::to_string(r.second) + "] " + why);
  };
  if (r.first < 0 || r.second < 0 || r.first > max || r.second > max)
    bad("lies outside [0, " + std::to_string(max) + "]");
  if (ordered && r.first > r.second) bad("has lo > hi (only the hue range may wrap)");
}

bool in_box(const uint8_t* hsv, const HsvConfig& c) {
  const int h = hsv[0], s = hsv[1], v = hsv[2];
  const bool hue_ok = c.hue.first <= c.hue.second ? (h >= c.hue.first && h <= c.hue.second)
                                                  : (h >= c.hue.first || h <= c.hue.second);
  return hue_ok && s >= c.saturation.first && s <= c.saturation.second && v >= c.value.first &&
         v <= c.value.second;
}

using Bits = std::vector<uint64_t>;

// The table for one box: OpenCV's own conversion of every colour, so the decision is exactly OpenCV's.
std::shared_ptr<const Bits> build_table(const HsvConfig& c) {
  auto bits = std::make_shared<Bits>(std::size_t(1) << 18, 0);
  cv::Mat plane(256, 256, CV_8UC3), hsv;  // one blue value: row g, column r
  for (int b = 0; b < 256; ++b) {
    for (int g = 0; g < 256; ++g) {
      uint8_t* p = plane.ptr<uint8_t>(g);
      for (int r = 0; r < 256; ++r, p += 3) p[0] = uint8_t(r), p[1] = uint8_t(g), p[2] = uint8_t(b);
    }
    cv::cvtColor(plane, hsv, cv::COLOR_RGB2HSV);
    const uint8_t* h = hsv.ptr<uint8_t>(0);  // continuous: index g * 256 + r
    uint64_t* word = bits->data() + (std::size_t(b) << 10);
    for (int i = 0; i < 65536; ++i, h += 3)
      if (in_box(h, c)) word[i >> 6] |= uint64_t(1) << (i & 63);
  }
  return bits;
}

// Tables are shared between nodes with the same box (graphs often repeat one colour).
std::shared_ptr<const Bits> table_for(const HsvConfig& c) {
  static std::mutex mutex;
  static std::map<std::tuple<int, int, int, int, int, int>, std::weak_ptr<const Bits>> cache;
  const auto key = std::make_tuple(c.hue.first, c.hue.second, c.saturation.first, c.saturation.second,
                                   c.value.first, c.value.second);
  std::lock_guard<std::mutex> lock(mutex);
  if (auto hit = cache[key].lock()) return hit;
  auto table = build_table(c);
  cache[key] = table;
  return table;
}

void check_image(const cv::Mat& rgb) {
  if (rgb.empty()) throw std::invalid_argument("hsv_threshold: the image is empty");
  if (rgb.type() != CV_8UC3)
    throw std::invalid_argument("hsv_threshold: expected a CV_8UC3 RGB image, got type " +
                                cv::typeToString(rgb.type()));
}

}  // namespace

HsvThreshold::HsvThreshold(const HsvConfig& config) : config_(config) {
  check_range("hue", config.hue, 179, false);
  check_range("saturation", config.saturation, 255, true);
  check_range("value", config.value, 255, true);
  bits_ = table_for(config_);
}

void HsvThreshold::apply(const cv::Mat& rgb, cv::Mat& mask) const {
  check_image(rgb);
  mask.create(rgb.size(), CV_8UC1);
  const uint64_t* bits = bits_->data();
  auto put = [bits](uint32_t i) {
    return uint8_t(0u - uint8_t((bits[i >> 6] >> (i & 63)) & 1u));
  };  // 0 or 255
  int rows = rgb.rows, cols = rgb.cols;
  if (rgb.isContinuous() && mask.isContinuous()) cols *= rows, rows = 1;
  for (int y = 0; y < rows; ++y) {
    const uint8_t* s = rgb.ptr<uint8_t>(y);
    uint8_t* d = mask.ptr<uint8_t>(y);
    for (int x = 0; x + 1 < cols; ++x, s += 3) {
      uint32_t w;
      std::memcpy(&w, s, 4);  // r | g << 8 | b << 16 | (next pixel's r) << 24 on little-endian machines
      d[x] = put(w & 0xFFFFFFu);
    }
    d[cols - 1] =
        put((uint32_t(s[2]) << 16) | (uint32_t(s[1]) << 8) | s[0]);  // the 4-byte load would overrun
  }
}

cv::Mat HsvThreshold::apply(const cv::Mat& rgb) const {
  cv::Mat mask;
  apply(rgb, mask);
  return mask;
}

cv::Mat hsv_threshold(const cv::Mat& rgb, const HsvConfig& config) {
  return HsvThreshold(config).apply(rgb);
}

cv::Mat hsv_threshold_reference(const cv::Mat& rgb, const HsvConfig& c) {
  check_image(rgb);
  cv::Mat hsv, mask;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV);
  const cv::Scalar lo_sv(0, c.saturation.first, c.value.first), hi_sv(0, c.saturation.second, c.value.second);
  if (c.hue.first <= c.hue.second) {
    cv::inRange(hsv, cv::Scalar(c.hue.first, lo_sv[1], lo_sv[2]),
                cv::Scalar(c.hue.second, hi_sv[1], hi_sv[2]), mask);
  } else {
    cv::Mat upper, lower;
    cv::inRange(hsv, cv::Scalar(c.hue.first, lo_sv[1], lo_sv[2]), cv::Scalar(179, hi_sv[1], hi_sv[2]), upper);
    cv::inRange(hsv, cv::Scalar(0, lo_sv[1], lo_sv[2]), cv::Scalar(c.hue.second, hi_sv[1], hi_sv[2]), lower);
    cv::bitwise_or(upper, lower, mask);
  }
  return mask;
}

}  // namespace gf::vision
