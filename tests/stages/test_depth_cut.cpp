// depth_cut (stages/geometry/depth_cut.hpp): a mask pixel stays when its depth is valid and no 4-neighbour
// in the mask jumps by more than max_jump_m + jump_per_m x z. Checked against that rule written out pixel
// by pixel, on random masks and depths (NaN holes, pixels on every border, masks from empty to full), and
// on a can in front of a box: the two come apart, two pixels between them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "graspflow/stages/geometry/depth_cut.hpp"
#include "graspflow/stages/geometry/pinhole.hpp"

using gf::geometry::depth_cut;
using gf::geometry::DepthCutConfig;

namespace {

cv::Mat by_the_rule(const cv::Mat& mask, const cv::Mat& depth, const DepthCutConfig& cfg) {
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (!mask.at<uchar>(v, u) || !std::isfinite(z)) continue;
      bool keep = true;
      for (const auto& d : {cv::Point(-1, 0), cv::Point(1, 0), cv::Point(0, -1), cv::Point(0, 1)}) {
        const cv::Point q(u + d.x, v + d.y);
        if (q.x < 0 || q.y < 0 || q.x >= mask.cols || q.y >= mask.rows || !mask.at<uchar>(q)) continue;
        const float n = depth.at<float>(q);
        if (std::isfinite(n) && std::abs(n - z) > cfg.max_jump_m + cfg.jump_per_m * z) keep = false;
      }
      if (keep) out.at<uchar>(v, u) = 255;
    }
  return out;
}

}  // namespace

TEST(DepthCut, EqualsTheRuleOnRandomMasksAndDepths) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 40; ++i) {
    const int w = 1 + int(80 * U(rng)), h = 1 + int(60 * U(rng));
    const double fill = i == 0 ? 0.0 : i == 1 ? 1.0 : U(rng);
    cv::Mat mask(h, w, CV_8UC1), depth(h, w, CV_32FC1);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        mask.at<uchar>(v, u) = U(rng) < fill ? 255 : 0;
        // Smooth depth with steps and holes.
        const double z = 0.8 + 0.002 * u + (U(rng) < 0.05 ? 0.05 * U(rng) : 0.0);
        depth.at<float>(v, u) = U(rng) < 0.05 ? nan : float(z);
      }
    const DepthCutConfig cfg{0.005 + 0.01 * U(rng), 0.01 * U(rng)};
    const cv::Mat got = depth_cut(mask, depth, cfg), want = by_the_rule(mask, depth, cfg);
    EXPECT_EQ(cv::countNonZero(got != want), 0) << "case " << i << " (" << w << "x" << h << ")";
  }
}

TEST(DepthCut, ACanInFrontOfABoxComesApart) {
  // One red region: columns 0-19 a box face at 1.0 m, columns 20-39 a can's front at 0.9 m.
  cv::Mat mask(20, 40, CV_8UC1, cv::Scalar(255)), depth(20, 40, CV_32FC1, cv::Scalar(1.0f));
  depth.colRange(20, 40).setTo(0.9f);
  const cv::Mat out = depth_cut(mask, depth);
  EXPECT_EQ(cv::countNonZero(out.col(19)), 0);
  EXPECT_EQ(cv::countNonZero(out.col(20)), 0);
  EXPECT_EQ(cv::countNonZero(out.colRange(0, 19)), 19 * 20);
  EXPECT_EQ(cv::countNonZero(out.colRange(21, 40)), 19 * 20);
  EXPECT_THROW(depth_cut(mask, cv::Mat(20, 40, CV_64FC1)), std::invalid_argument);
}

// mask_pixels (pinhole.hpp), which depth_cut and concave_cut visit the mask with: the same pixels in the
// same order as cv::findNonZero, on widths that are and are not a multiple of its 8-byte step, on a mask
// that is a view into a larger one (rows not contiguous), from empty to full, single pixels at the row
// ends included.
TEST(DepthCut, MaskPixelsAreFindNonZerosPixels) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  for (int trial = 0; trial < 60; ++trial) {
    const int w = 1 + int(U(rng) * 70), h = 1 + int(U(rng) * 20);
    cv::Mat big(h + 4, w + 9, CV_8UC1, cv::Scalar(255));
    cv::Mat m = big(cv::Rect(3, 2, w, h));
    const double density = trial % 6 == 0 ? 0.0 : trial % 6 == 1 ? 1.0 : U(rng) * 0.3;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) m.at<uchar>(v, u) = U(rng) < density ? uchar(1 + U(rng) * 254) : 0;
    if (trial % 6 == 2) m.at<uchar>(0, w - 1) = 7, m.at<uchar>(h - 1, 0) = 9;
    std::vector<cv::Point> want, got;
    if (cv::countNonZero(m) > 0) cv::findNonZero(m, want);
    gf::geometry::mask_pixels(m, got);
    ASSERT_EQ(got, want) << "trial " << trial << ": " << w << "x" << h << ", density " << density;
  }
  std::vector<cv::Point> got;
  EXPECT_THROW(gf::geometry::mask_pixels(cv::Mat(4, 4, CV_32FC1), got), std::invalid_argument);
}
