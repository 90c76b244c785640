#include "graspflow/stages/vision/hsv_threshold.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>

#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// The bits and, over the selected colours, the smallest channel spread (max - min) and channel max.
struct Table {
  std::shared_ptr<const Bits> bits;
  int min_spread = 256, min_max = 256;
};

// The table for one box: OpenCV's own conversion of every colour, so the decision is exactly OpenCV's.
Table build_table(const HsvConfig& c) {
  auto bits = std::make_shared<Bits>(std::size_t(1) << 18, 0);
  Table t;
  cv::Mat plane(256, 256, CV_8UC3), hsv;  // one blue value: row g, column r
  for (int b = 0; b < 256; ++b) {
    for (int g = 0; g < 256; ++g) {
      uint8_t* p = plane.ptr<uint8_t>(g);
      for (int r = 0; r < 256; ++r, p += 3) p[0] = uint8_t(r), p[1] = uint8_t(g), p[2] = uint8_t(b);
    }
    cv::cvtColor(plane, hsv, cv::COLOR_RGB2HSV);
    const uint8_t* h = hsv.ptr<uint8_t>(0);  // continuous: index g * 256 + r
    uint64_t* word = bits->data() + (std::size_t(b) << 10);
    for (int i = 0; i < 65536; ++i, h += 3) {
      if (!in_box(h, c)) continue;
      word[i >> 6] |= uint64_t(1) << (i & 63);
      const int r = i & 255, g = i >> 8;
      const int mx = std::max({r, g, b}), mn = std::min({r, g, b});
      t.min_spread = std::min(t.min_spread, mx - mn);
      t.min_max = std::min(t.min_max, mx);
    }
  }
  t.bits = std::move(bits);
  return t;
}

// Tables are shared between nodes with the same box (graphs often repeat one colour).
Table table_for(const HsvConfig& c) {
  struct Cached {
    std::weak_ptr<const Bits> bits;
    int min_spread = 256, min_max = 256;
  };
  static std::mutex mutex;
  static std::map<std::tuple<int, int, int, int, int, int>, Cached> cache;
  const auto key = std::make_tuple(c.hue.first, c.hue.second, c.saturation.first, c.saturation.second,
                                   c.value.first, c.value.second);
  std::lock_guard<std::mutex> lock(mutex);
  Cached& entry = cache[key];
  if (auto hit = entry.bits.lock()) return {hit, entry.min_spread, entry.min_max};
  Table table = build_table(c);
  entry = {table.bits, table.min_spread, table.min_max};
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
  const Table table = table_for(config_);
  bits_ = table.bits;
  min_spread_ = table.min_spread;
  min_max_ = table.min_max;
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
#if defined(__SSE2__)
  // Channel max / min of pixel i land in byte 3i of max/min(v, v >> 1 byte, v >> 2 bytes): 5 pixels per
  // 16-byte load (the load reads one byte past the group's 15). x >= t for unsigned bytes is max(x, t) == x.
  const __m128i spread_lo = _mm_set1_epi8(char(std::min(min_spread_, 255)));
  const __m128i max_lo = _mm_set1_epi8(char(std::min(min_max_, 255)));
  const int keep = min_spread_ > 255 || min_max_ > 255 ? 0 : 0x1249;  // bytes 0, 3, 6, 9, 12; 0: no colour
  auto candidates = [&](const uint8_t* p) {  // bit 3k: pixel k of the group may be selected
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    const __m128i v1 = _mm_srli_si128(v, 1), v2 = _mm_srli_si128(v, 2);
    const __m128i mx = _mm_max_epu8(_mm_max_epu8(v, v1), v2), mn = _mm_min_epu8(_mm_min_epu8(v, v1), v2);
    const __m128i spread = _mm_subs_epu8(mx, mn);
    const __m128i ok = _mm_and_si128(_mm_cmpeq_epi8(_mm_max_epu8(spread, spread_lo), spread),
                                     _mm_cmpeq_epi8(_mm_max_epu8(mx, max_lo), mx));
    return _mm_movemask_epi8(ok) & keep;
  };
#endif
  for (int y = 0; y < rows; ++y) {
    const uint8_t* s = rgb.ptr<uint8_t>(y);
    uint8_t* d = mask.ptr<uint8_t>(y);
    int x = 0;
#if defined(__SSE2__)
    // 15 pixels at a time; when none is a candidate, one 16-byte store of zeros (the 16th is rewritten next).
    // Otherwise these and the next 45 pixels go straight to the table (candidates come in regions: an
    // object, or a coloured background where the test would only add work), then the test resumes.
    while (x + 16 <= cols) {
      if ((candidates(s) | candidates(s + 15) | candidates(s + 30)) == 0) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(d + x), _mm_setzero_si128());
        x += 15, s += 45;
        continue;
      }
      for (const int end = std::min(x + 60, cols - 1); x < end; ++x, s += 3) {
        uint32_t w;
        std::memcpy(&w, s, 4);
        d[x] = put(w & 0xFFFFFFu);
      }
    }
#endif
    for (; x + 1 < cols; ++x, s += 3) {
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
