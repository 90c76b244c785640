// bench_blobs: hsv_threshold + blob_detect against cv::cvtColor + cv::inRange (two, OR-ed: red wraps) +
// cv::SimpleBlobDetector, on the same 640x480 frames of red cylinders (drawn: shaded rectangles for lying
// ones, shaded disks for standing ones, on a noisy floor with a few red specks), in one process.
//
// Both sides run on one thread (cv::setNumThreads(1)). SimpleBlobDetector is given its best chance:
// parameters adapted to a binary mask (one threshold, white blobs, no shape filters, area 150 px and up) so
// that it finds the same blob; its centres are compared to blob_detect's. Figures: per-call medians in ms,
// the speed-up, and whether each finds a 160x40 px blob with SimpleBlobDetector's default parameters.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_figures.hpp"
#include "graspflow/stages/vision/blob_detect.hpp"
#include "graspflow/stages/vision/hsv_threshold.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// One frame: RGB, a red cylinder (lying: shaded rectangle across its width; standing: shaded disk).
cv::Mat draw_frame(std::mt19937& rng, cv::Point2d* centre) {
  std::uniform_real_distribution<double> u(0, 1);
  cv::Mat rgb(480, 640, CV_8UC3);
  cv::randn(rgb, cv::Scalar(150, 145, 135), cv::Scalar(8, 8, 8));  // grey floor with sensor noise
  for (int k = 0; k < 6; ++k)  // red specks (noise the size filter must drop)
    cv::circle(rgb, cv::Point(int(640 * u(rng)), int(480 * u(rng))), 2, cv::Scalar(190, 30, 30), cv::FILLED);
  const cv::Point2d c(160 + 320 * u(rng), 120 + 240 * u(rng));
  *centre = c;
  const double width = 40 + 30 * u(rng);
  if (u(rng) < 0.7) {
    const double a = M_PI * u(rng), len = 2.5 * width;
    const cv::Point2d ax(std::cos(a), std::sin(a)), across(-ax.y, ax.x);
    for (int s = -int(width / 2); s <= int(width / 2); ++s) {  // Lambertian shading across the cylinder
      const double shade = 0.45 + 0.55 * std::sqrt(std::max(0.0, 1 - std::pow(2.0 * s / width, 2)));
      const cv::Point2d o = c + across * double(s);
      cv::line(rgb, o - ax * (len / 2), o + ax * (len / 2), cv::Scalar(220 * shade, 25 * shade, 30 * shade),
               2);
    }
  } else {
    for (int r = int(width / 2); r > 0; --r) {
      const double shade = 0.6 + 0.4 * (1 - double(r) / width);
      cv::circle(rgb, cv::Point(c), r, cv::Scalar(220 * shade, 25 * shade, 30 * shade), cv::FILLED);
    }
  }
  return rgb;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

template <typename F>
double ms_per_call(F&& f) {
  const auto t0 = Clock::now();
  f();
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

cv::Ptr<cv::SimpleBlobDetector> adapted_simple_blob_detector() {
  cv::SimpleBlobDetector::Params p;
  p.minThreshold = 127;
  p.maxThreshold = 128;  // one binarisation of the 0/255 mask
  p.thresholdStep = 10;
  p.minRepeatability = 1;
  p.filterByColor = true;
  p.blobColor = 255;
  p.filterByArea = true;
  p.minArea = 150;
  p.maxArea = 640 * 480;
  p.filterByCircularity = false;
  p.filterByInertia = false;
  p.filterByConvexity = false;
  return cv::SimpleBlobDetector::create(p);
}

}  // namespace

int main() {
  cv::setNumThreads(1);  // one core for both sides (the pipeline's budget is per core); OpenCV would use more
  const gf::vision::HsvConfig red{{170, 10}, {120, 255}, {70, 255}};
  const gf::vision::BlobConfig blobs_cfg{150, 15, 16};
  const double table_ms = ms_per_call([&] {
    gf::vision::HsvThreshold warm({{171, 9}, {121, 255}, {71, 255}});
  });
  const gf::vision::HsvThreshold threshold(red);

  std::mt19937 rng(42);
  const int n_frames = 60, rounds = 5;
  std::vector<cv::Mat> frames;
  std::vector<cv::Point2d> truth(n_frames);
  for (int i = 0; i < n_frames; ++i) frames.push_back(draw_frame(rng, &truth[i]));

  auto sbd = adapted_simple_blob_detector();
  std::vector<double> t_hsv, t_blobs, t_ours, t_cvt, t_sbd, t_base;
  double centre_diff_sum = 0, centre_diff_max = 0;
  int same = 0, ours_found = 0, sbd_found = 0;
  cv::Mat mask, hsv, m1, m2, ref_mask;
  for (int round = 0; round < rounds; ++round) {
    for (int i = 0; i < n_frames; ++i) {
      const cv::Mat& rgb = frames[i];
      gf::Blobs b;
      const double a = ms_per_call([&] { threshold.apply(rgb, mask); });
      const double c = ms_per_call([&] { b = gf::vision::blob_detect(mask, blobs_cfg); });
      std::vector<cv::KeyPoint> kp;
      const double d = ms_per_call([&] {
        cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV);
        cv::inRange(hsv, cv::Scalar(170, 120, 70), cv::Scalar(179, 255, 255), m1);
        cv::inRange(hsv, cv::Scalar(0, 120, 70), cv::Scalar(10, 255, 255), m2);
        cv::bitwise_or(m1, m2, ref_mask);
      });
      const double e = ms_per_call([&] { sbd->detect(ref_mask, kp); });
      t_hsv.push_back(a), t_blobs.push_back(c), t_ours.push_back(a + c);
      t_cvt.push_back(d), t_sbd.push_back(e), t_base.push_back(d + e);
      if (round > 0) continue;
      ours_found += !b.items.empty();
      sbd_found += !kp.empty();
      if (b.items.empty() || kp.empty()) continue;
      const auto big =
          std::max_element(kp.begin(), kp.end(), [](auto& x, auto& y) { return x.size < y.size; });
      const double diff = std::hypot(big->pt.x - b.items[0].center.x, big->pt.y - b.items[0].center.y);
      centre_diff_sum += diff, centre_diff_max = std::max(centre_diff_max, diff);
      same += diff < 2.0;
    }
  }

  // A 160x40 px side-view blob: SimpleBlobDetector with its defaults (dark blobs: given the inverted mask)
  // against blob_detect.
  cv::Mat elongated(480, 640, CV_8UC1, cv::Scalar(0));
  cv::rectangle(elongated, cv::Rect(240, 220, 160, 40), 255, cv::FILLED);
  std::vector<cv::KeyPoint> kp_default, kp_default_white;
  cv::SimpleBlobDetector::create()->detect(255 - elongated, kp_default);
  cv::SimpleBlobDetector::create()->detect(elongated, kp_default_white);
  const bool sbd_elongated = !kp_default.empty() || !kp_default_white.empty();
  const bool ours_elongated = gf::vision::blob_detect(elongated, blobs_cfg).items.size() == 1;

  const double ours = median(t_ours), base = median(t_base);
  nlohmann::json fig = {
      {"blobs_vs_simpleblob_speedup", base / ours},
      {"hsv_vs_cvtcolor_inrange_speedup", median(t_cvt) / median(t_hsv)},
      {"hsv_threshold_ms", median(t_hsv)},
      {"blob_detect_ms", median(t_blobs)},
      {"graspflow_blobs_ms", ours},
      {"cvtcolor_inrange_ms", median(t_cvt)},
      {"simpleblob_ms", median(t_sbd)},
      {"opencv_blobs_ms", base},
      {"hsv_table_build_ms", table_ms},
      {"frames", n_frames},
      {"rounds", rounds},
      {"blob_detect_found_frames", ours_found},
      {"simpleblob_adapted_found_frames", sbd_found},
      {"same_blob_frames", same},
      {"centre_difference_px_mean",
       same > 0 ? centre_diff_sum / std::max(1, std::min(ours_found, sbd_found)) : -1},
      {"centre_difference_px_max", centre_diff_max},
      {"simpleblob_finds_elongated", sbd_elongated ? 1 : 0},
      {"blob_detect_finds_elongated", ours_elongated ? 1 : 0},
  };
  gf::bench::write_figures("bench_blobs", fig);
  return 0;
}
