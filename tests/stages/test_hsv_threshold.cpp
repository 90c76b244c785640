// hsv_threshold: the mask must be bit for bit OpenCV's cvtColor(RGB2HSV) + inRange (OR of two ranges when
// the hue wraps), on every one of the 2^24 colours, on random images and on a real TUM frame.
#include "graspflow/stages/vision/hsv_threshold.hpp"

#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

using gf::vision::hsv_threshold_reference;
using gf::vision::HsvConfig;
using gf::vision::HsvThreshold;

namespace {

int mismatches(const cv::Mat& a, const cv::Mat& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.type(), b.type());
  cv::Mat diff;
  cv::compare(a, b, diff, cv::CMP_NE);
  return cv::countNonZero(diff);
}

// Every RGB colour once: 4096 x 4096, pixel (x, y) = colour y * 4096 + x.
cv::Mat all_colours() {
  cv::Mat m(4096, 4096, CV_8UC3);
  for (int y = 0; y < 4096; ++y) {
    uint8_t* p = m.ptr<uint8_t>(y);
    for (int x = 0; x < 4096; ++x, p += 3) {
      const uint32_t c = uint32_t(y) * 4096 + x;
      p[0] = uint8_t(c >> 16), p[1] = uint8_t(c >> 8), p[2] = uint8_t(c);
    }
  }
  return m;
}

}  // namespace

TEST(HsvThreshold, EveryColourMatchesOpenCV) {
  const cv::Mat colours = all_colours();
  const HsvConfig configs[] = {
      {{170, 10}, {120, 255}, {70, 255}},   // red, wrapping
      {{35, 85}, {80, 255}, {50, 255}},     // green
      {{112, 130}, {100, 255}, {60, 255}},  // blue
      {{0, 179}, {0, 255}, {0, 255}},       // everything
      {{179, 0}, {0, 0}, {255, 255}},       // wrap at the very ends, one saturation, one value
      {{90, 90}, {1, 254}, {1, 254}},       // a single hue
  };
  for (const auto& c : configs) {
    const cv::Mat ours = HsvThreshold(c).apply(colours);
    const cv::Mat ref = hsv_threshold_reference(colours, c);
    EXPECT_EQ(mismatches(ours, ref), 0) << "hue [" << c.hue.first << ", " << c.hue.second << "]";
    EXPECT_GT(cv::countNonZero(ref), 0);
  }
}

TEST(HsvThreshold, RandomImagesAndBoxesMatchOpenCV) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> hue(0, 179), byte(0, 255);
  for (int k = 0; k < 12; ++k) {
    cv::Mat img(480, 640, CV_8UC3);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
    HsvConfig c;
    c.hue = {hue(rng), hue(rng)};  // half of them wrap
    int s0 = byte(rng), s1 = byte(rng), v0 = byte(rng), v1 = byte(rng);
    c.saturation = {std::min(s0, s1), std::max(s0, s1)};
    c.value = {std::min(v0, v1), std::max(v0, v1)};
    EXPECT_EQ(mismatches(HsvThreshold(c).apply(img), hsv_threshold_reference(img, c)), 0) << "case " << k;
  }
}

TEST(HsvThreshold, RealTumFrameMatchesOpenCV) {
  cv::Mat bgr = cv::imread(GF_TEST_DATA "/o3d_tum_frame/TUM_color.png", cv::IMREAD_COLOR), rgb;
  ASSERT_FALSE(bgr.empty());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  for (const HsvConfig& c :
       {HsvConfig{{170, 10}, {120, 255}, {70, 255}}, HsvConfig{{35, 85}, {80, 255}, {50, 255}}}) {
    const cv::Mat ref = hsv_threshold_reference(rgb, c);
    EXPECT_EQ(mismatches(HsvThreshold(c).apply(rgb), ref), 0);
    EXPECT_GT(cv::countNonZero(ref), 500);  // the toy / the bottles are there
  }
}

TEST(HsvThreshold, NonContinuousRoi) {
  cv::Mat img(200, 300, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
  const cv::Mat roi = img(cv::Rect(13, 7, 101, 77));
  ASSERT_FALSE(roi.isContinuous());
  const HsvConfig c{{170, 10}, {50, 255}, {50, 255}};
  EXPECT_EQ(mismatches(HsvThreshold(c).apply(roi), hsv_threshold_reference(roi, c)), 0);
}

// apply() tests 5 pixels per 16-byte load and finishes each row pixel by pixel: every row width around the
// group size, as ROIs (rows not continuous) of a random image, with a box that selects no colour at all too.
TEST(HsvThreshold, EveryNarrowWidthAndAnEmptyBox) {
  cv::Mat img(9, 40, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
  const HsvConfig boxes[] = {{{0, 179}, {0, 255}, {0, 255}},
                             {{170, 10}, {50, 255}, {50, 255}},
                             {{90, 90}, {255, 255}, {0, 0}}};  // saturated and black: nothing
  for (const auto& c : boxes) {
    const HsvThreshold t(c);
    for (int w = 1; w <= 23; ++w) {
      const cv::Mat roi = img(cv::Rect(1, 1, w, 7));
      EXPECT_EQ(mismatches(t.apply(roi), hsv_threshold_reference(roi, c)), 0) << "width " << w;
    }
  }
  EXPECT_EQ(cv::countNonZero(HsvThreshold(boxes[2]).apply(img)), 0);
}

TEST(HsvThreshold, RejectsBadInputWithAMessage) {
  const HsvThreshold t(HsvConfig{});
  try {
    t.apply(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CV_8UC3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(t.apply(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(HsvThreshold(HsvConfig{{0, 180}, {0, 255}, {0, 255}}), std::invalid_argument);
  EXPECT_THROW(HsvThreshold(HsvConfig{{0, 179}, {200, 100}, {0, 255}}), std::invalid_argument);
}
