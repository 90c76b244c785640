// circularity: disks (standing cylinders from the top) -> standing, 8 x 20 cm rectangles (lying cylinders)
// in any rotation -> lying, for every size a drone sees them at; blobs cut by the image border are never
// given the wrong class (standing / lying, or unknown with a reason).
#include "graspflow/stages/vision/circularity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/vision/blob_detect.hpp"

using gf::BlobClass;
using gf::vision::classify_circularity;

namespace {

constexpr int kShift = 8;  // sub-pixel drawing
cv::Point sub(cv::Point2d p) {
  return {int(std::lround(p.x * (1 << kShift))), int(std::lround(p.y * (1 << kShift)))};
}

gf::Blobs disk(cv::Point2d c, double r) {
  cv::Mat m(480, 640, CV_8UC1, cv::Scalar(0));
  cv::circle(m, sub(c), int(std::lround(r * (1 << kShift))), 255, cv::FILLED, cv::LINE_8, kShift);
  return gf::vision::blob_detect(m);
}

gf::Blobs rect(cv::Point2d c, double len, double wid, double angle_deg) {
  cv::Mat m(480, 640, CV_8UC1, cv::Scalar(0));
  cv::Point2f pts[4];
  cv::RotatedRect(cv::Point2f(float(c.x), float(c.y)), cv::Size2f(float(len), float(wid)), float(angle_deg))
      .points(pts);
  std::vector<cv::Point> poly;
  for (auto& p : pts) poly.push_back(sub(p));
  cv::fillConvexPoly(m, poly, 255, cv::LINE_8, kShift);
  return gf::vision::blob_detect(m);
}

}  // namespace

TEST(Circularity, DisksOfRadius8To80AreStanding) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> frac(0, 1);
  double lo = 9, hi = 0;
  for (int r = 8; r <= 80; r += 2) {
    for (int k = 0; k < 3; ++k) {
      const gf::Blobs b = disk({320 + frac(rng), 240 + frac(rng)}, r + frac(rng));
      ASSERT_EQ(b.items.size(), 1u);
      const BlobClass c = classify_circularity(b);
      EXPECT_EQ(c.kind, BlobClass::Standing) << "r " << r << " C " << c.circularity;
      EXPECT_TRUE(c.reason.empty());
      lo = std::min(lo, c.circularity), hi = std::max(hi, c.circularity);
    }
  }
  std::cout << "disks r 8..80 px: circularity " << lo << " .. " << hi << "\n";
  // The corrected outline length makes a digital disk's circularity close to 1 (arcLength gives ~0.9).
  EXPECT_GT(lo, 0.92);
  EXPECT_LT(hi, 1.08);
}

TEST(Circularity, LyingCylindersInAnyRotationAreLying) {
  // 8 cm x 20 cm seen from 0.3 m to 2 m with f = 525: 21..140 px wide.
  double lo = 9, hi = 0;
  for (double wid : {16.0, 21.0, 40.0, 64.0, 140.0}) {
    double wlo = 9, whi = 0;
    for (double a = 0; a < 180; a += 7.5) {
      const gf::Blobs b = rect({320.3, 240.6}, 2.5 * wid, wid, a);
      ASSERT_EQ(b.items.size(), 1u);
      const BlobClass c = classify_circularity(b);
      EXPECT_EQ(c.kind, BlobClass::Lying) << "width " << wid << " angle " << a << " C " << c.circularity;
      wlo = std::min(wlo, c.circularity), whi = std::max(whi, c.circularity);
    }
    std::cout << "8 x 20 rectangle " << wid << " px wide: circularity " << wlo << " .. " << whi << "\n";
    lo = std::min(lo, wlo), hi = std::max(hi, whi);
  }
  std::cout << "8 x 20 rectangles: circularity " << lo << " .. " << hi << " (ideal 0.641)\n";
  // Ideal 4 pi (2.5 w^2) / (7 w)^2 = 0.641; the outline estimator's error depends on the edge angle (a few
  // per cent of P, twice that in C), and what matters is the margin below the 0.8 threshold: >= 0.08.
  EXPECT_GT(lo, 0.59);
  EXPECT_LT(hi, 0.72);
}

// Cut objects: the centre is placed so that 5 %..60 % of the object's extent lies past a border.
TEST(Circularity, CutObjectsAreNeverMisclassified) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  int disks = 0, disks_unknown = 0, rects = 0, rects_unknown = 0;
  for (int k = 0; k < 200; ++k) {
    const int side = k % 4;
    const double cut = 0.05 + 0.55 * u(rng);
    auto place = [&](double half) {
      const double inside = half - 2 * half * cut;  // centre distance from the border (negative: outside)
      cv::Point2d c(100 + 440 * u(rng), 100 + 280 * u(rng));
      if (side == 0) c.x = inside;
      if (side == 1) c.y = inside;
      if (side == 2) c.x = 639 - inside;
      if (side == 3) c.y = 479 - inside;
      return c;
    };
    const double r = 12 + 60 * u(rng);
    const gf::Blobs d = disk(place(r), r);
    if (!d.items.empty()) {
      const BlobClass c = classify_circularity(d);
      ++disks;
      EXPECT_NE(c.kind, BlobClass::Lying) << "disk r " << r << " cut " << cut << ": " << c.reason;
      if (c.kind == BlobClass::Unknown) {
        ++disks_unknown;
        EXPECT_FALSE(c.reason.empty());
      }
    }
    const double wid = 20 + 60 * u(rng), a = 180 * u(rng);
    const double th = a * M_PI / 180,
                 extent = 0.5 * std::max(std::abs(2.5 * wid * std::cos(th)) + std::abs(wid * std::sin(th)),
                                         std::abs(2.5 * wid * std::sin(th)) + std::abs(wid * std::cos(th)));
    const gf::Blobs b = rect(place(extent), 2.5 * wid, wid, a);
    if (!b.items.empty()) {
      const BlobClass c = classify_circularity(b);
      ++rects;
      EXPECT_NE(c.kind, BlobClass::Standing)
          << "rect w " << wid << " angle " << a << " cut " << cut << ": " << c.reason;
      if (c.kind == BlobClass::Unknown) {
        ++rects_unknown;
        EXPECT_FALSE(c.reason.empty());
      }
    }
  }
  std::cout << "cut disks: " << disks << ", unknown " << disks_unknown << "; cut rectangles: " << rects
            << ", unknown " << rects_unknown << "\n";
  // Most cut objects still get their class; unknown is the exception.
  EXPECT_LE(disks_unknown, disks / 5);
  EXPECT_LE(rects_unknown, rects / 5);
}

TEST(Circularity, NoBlobIsUnknownWithReason) {
  const BlobClass c =
      classify_circularity(gf::vision::blob_detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))));
  EXPECT_EQ(c.kind, BlobClass::Unknown);
  EXPECT_EQ(c.reason, "no blob (empty mask)");
  const BlobClass d = classify_circularity(disk({320, 240}, 30), {0.8, 1, 2});
  EXPECT_EQ(d.kind, BlobClass::Unknown);
  EXPECT_EQ(d.reason, "no blob at index 1 (1 blobs)");
}

TEST(Circularity, ThresholdDecides) {
  const gf::Blobs b = rect({320, 240}, 100, 40, 0);
  EXPECT_EQ(classify_circularity(b, {0.8, 0, 2}).kind, BlobClass::Lying);
  EXPECT_EQ(classify_circularity(b, {0.5, 0, 2}).kind, BlobClass::Standing);
}
