// The Kinect-like noise model and the two clocks: axial noise statistics against the model at 1 m and
// 2 m, missing depth at grazing angles and at object borders, determinism, and depth-minus-rgb stamps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace sim = gf::sim;

namespace {

sim::World floor_world() {
  sim::World w;
  w.camera.depth_noise = sim::DepthNoise::Kinect;
  w.camera.depth_jitter_ms = 0;
  return w;
}

struct Stats {
  double mean = 0, sd = 0;
  int n = 0, missing = 0;
};

Stats residuals(const sim::Frame& noisy, const sim::Frame& exact) {
  Stats s;
  double sum = 0, sum2 = 0;
  for (int v = 0; v < noisy.depth.rows; ++v)
    for (int u = 0; u < noisy.depth.cols; ++u) {
      float z = noisy.depth.at<float>(v, u), z0 = exact.depth.at<float>(v, u);
      if (std::isnan(z)) {
        s.missing++;
        continue;
      }
      double r = double(z) - double(z0);
      sum += r;
      sum2 += r * r;
      s.n++;
    }
  s.mean = sum / s.n;
  s.sd = std::sqrt(sum2 / s.n - s.mean * s.mean);
  return s;
}

}  // namespace

TEST(SimNoise, AxialSigmaFollowsTheModelAt1And2Metres) {
  sim::World w = floor_world();
  sim::Simulator s(w, 42);
  for (double h : {1.0, 2.0}) {
    Eigen::Isometry3d T =
        sim::camera_pose({0, 0, h}, {0, 0, 0});  // looking straight down: depth == h everywhere
    Stats st = residuals(s.render(T, 1000), s.render_exact(T, 1000));
    double model = s.kinect().sigma_m(h);
    std::printf("  z = %.1f m: %d px, mean %.2e m, sigma %.5f m (model %.5f m)\n", h, st.n, st.mean, st.sd,
                model);
    EXPECT_EQ(st.missing, 0);                    // a flat floor seen at <= 38 deg incidence loses nothing
    EXPECT_LT(std::abs(st.mean), 0.02 * model);  // 0.02 sigma is 11 standard errors of the mean here
    EXPECT_NEAR(st.sd, model, 0.2 * model);
  }
  EXPECT_NEAR(s.kinect().sigma_m(1.0), 0.0012 + 0.0019 * 0.36, 1e-15);
}

TEST(SimNoise, DeterministicPerSeedAndTime) {
  sim::World w = floor_world();
  w.objects.push_back(sim::builtin_world("two_cylinders").objects[0]);
  Eigen::Isometry3d T = sim::camera_pose({0.8, 1.1, 1.0}, {0, 0, 0});
  sim::Simulator a(w, 7), b(w, 7), c(w, 8);
  sim::Frame f1 = a.render(T, 5'000'000);
  a.render(T, 9'000'000);  // what was rendered in between does not matter
  sim::Frame f2 = a.render(T, 5'000'000), f3 = b.render(T, 5'000'000), f4 = c.render(T, 5'000'000);
  auto same = [](const cv::Mat& x, const cv::Mat& y) {
    return std::memcmp(x.data, y.data, x.total() * x.elemSize()) == 0;
  };
  EXPECT_TRUE(same(f1.depth, f2.depth));
  EXPECT_TRUE(same(f1.depth, f3.depth));
  EXPECT_FALSE(same(f1.depth, f4.depth));
  EXPECT_TRUE(same(f1.object_ids, f4.object_ids));  // ground truth is exact whatever the noise
}

TEST(SimNoise, GrazingAnglesLoseDepth) {
  sim::World w = floor_world();
  w.camera.grazing_limit_deg = 75;
  // Pitched up 60 deg: incidence on the floor ranges from about 40 deg (bottom rows) to 90 deg (horizon).
  Eigen::Isometry3d T = sim::camera_pose({0, 0, 1.0}, {0, -60, 0});
  sim::Simulator s(w, 1);
  sim::Frame f = s.render(T, 0), e = s.render_exact(T, 0);
  const Eigen::Vector3d up = T.linear().transpose() * Eigen::Vector3d::UnitZ();  // floor normal, camera frame
  int wrong = 0, grazing = 0, seen = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      if (e.object_ids.at<int32_t>(v, u) != sim::kFloorId) continue;
      Eigen::Vector3d d((u - 319.5) / 525, (v - 239.5) / 525, 1);
      double angle = std::acos(std::abs(up.dot(d.normalized()))) * 180 / M_PI;
      if (std::abs(angle - 75) < 0.05) continue;  // float rounding at the limit
      bool missing = std::isnan(f.depth.at<float>(v, u));
      wrong += missing != (angle > 75 || e.depth.at<float>(v, u) > 10.0);
      grazing += angle > 75;
      seen++;
    }
  std::printf("  %d floor px, %d beyond 75 deg, %d wrongly kept or dropped\n", seen, grazing, wrong);
  EXPECT_GT(grazing, 10000);
  EXPECT_LT(grazing, seen - 10000);
  EXPECT_EQ(wrong, 0);
}

TEST(SimNoise, ObjectBordersWithADepthJumpLoseDepth) {
  sim::World w = floor_world();
  sim::Object box;
  box.id = "box";
  box.shape = sim::Shape::Box;
  box.size = {0.2, 0.2, 0.2};
  box.position = {0, 0, 0.1};
  w.objects = {box};
  sim::Simulator s(w, 3);
  Eigen::Isometry3d T = sim::camera_pose({0, 0, 1.0}, {0, 0, 0});
  sim::Frame f = s.render(T, 0), e = s.render_exact(T, 0);
  // Seen from straight above, the box top (z 0.8) borders the floor (z 1.0): a 0.2 m jump.
  int border = 0, border_missing = 0, inner_missing = 0;
  for (int v = 1; v < 479; ++v)
    for (int u = 1; u < 639; ++u) {
      int id = e.object_ids.at<int32_t>(v, u);
      bool on_border = id != e.object_ids.at<int32_t>(v, u + 1) || id != e.object_ids.at<int32_t>(v, u - 1) ||
                       id != e.object_ids.at<int32_t>(v + 1, u) || id != e.object_ids.at<int32_t>(v - 1, u);
      bool missing = std::isnan(f.depth.at<float>(v, u));
      if (on_border) {
        border++;
        border_missing += missing;
      } else {
        inner_missing += missing;
      }
    }
  std::printf("  %d border px, %d missing; %d missing elsewhere\n", border, border_missing, inner_missing);
  EXPECT_GT(border, 400);
  EXPECT_EQ(border_missing, border);
  EXPECT_EQ(inner_missing, 0);
}

TEST(SimNoise, QuantizationStepsLikeAKinect) {
  sim::KinectModel k;
  // The disparity step of 1/8 px at f b = 43.5 px m gives a depth step of z^2 / 348 near z: 2.9 mm at 1 m.
  double z1 = k.quantize(1.0), z2 = k.quantize(1.0 + 0.004);
  EXPECT_NEAR(std::abs(z2 - z1), 1.0 / 348, 4e-4);
  EXPECT_NEAR(k.quantize(z1), z1, 1e-12);  // quantised values are fixed points
  sim::World w = floor_world();
  w.camera.depth_quantization = true;
  sim::Simulator s(w, 1);
  sim::Frame f = s.render(sim::camera_pose({0, 0, 1.0}, {0, 0, 0}), 0);
  std::set<float> levels;
  for (int v = 0; v < 480; v += 4)
    for (int u = 0; u < 640; u += 4) levels.insert(f.depth.at<float>(v, u));
  EXPECT_LT(levels.size(), 12u);  // sigma 1.9 mm over 2.9 mm steps: a handful of levels
}

TEST(SimNoise, RgbNoiseIsOptional) {
  sim::World w = floor_world();
  sim::Simulator quiet(w, 1);
  w.camera.rgb_noise = 3;
  sim::Simulator noisy(w, 1);
  Eigen::Isometry3d T = sim::camera_pose({0, 0, 1.0}, {0, 0, 0});
  cv::Mat a = quiet.render(T, 0).rgb, b = noisy.render(T, 0).rgb, c = noisy.render_exact(T, 0).rgb;
  cv::Mat diff;
  cv::absdiff(a, c, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  cv::Mat d;
  a.convertTo(d, CV_64F);
  cv::Mat bd;
  b.convertTo(bd, CV_64F);
  cv::Scalar mean, sd;
  cv::Mat r = bd - d;
  cv::meanStdDev(r.reshape(1), mean, sd);
  EXPECT_NEAR(sd[0], 3.0, 0.3);
}

TEST(SimClock, DepthStampIsRgbPlusDelayPlusJitter) {
  for (auto kind : {sim::JitterKind::Uniform, sim::JitterKind::Gaussian}) {
    sim::World w;
    w.camera.width = 16;
    w.camera.height = 12;
    w.camera.cx = 7.5;
    w.camera.cy = 5.5;
    w.camera.depth_delay_ms = 12;
    w.camera.depth_jitter_ms = 3;
    w.camera.depth_jitter = kind;
    sim::Simulator s(w, 11);
    Eigen::Isometry3d T = sim::camera_pose({0, 0, 1}, {0, 0, 0});
    const int n = 4000;
    double sum = 0, sum2 = 0, worst = 0;
    for (int k = 0; k < n; ++k) {
      int64_t t = int64_t(k) * 33'333'333;
      sim::Frame f = s.render(T, t);
      EXPECT_EQ(f.rgb_ts_ns, t);
      double off = (f.depth_ts_ns - f.rgb_ts_ns) * 1e-6;
      sum += off;
      sum2 += off * off;
      worst = std::max(worst, std::abs(off - 12));
    }
    double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    double expect_sd = kind == sim::JitterKind::Uniform ? 3 / std::sqrt(3.0) : 3;
    std::printf("  %s: offset mean %.3f ms, sd %.3f ms (expected 12, %.3f), max |off - 12| %.2f ms\n",
                sim::to_string(kind), mean, sd, expect_sd, worst);
    EXPECT_NEAR(mean, 12, 5 * expect_sd / std::sqrt(n));
    EXPECT_NEAR(sd, expect_sd, 0.1 * expect_sd);
    if (kind == sim::JitterKind::Uniform) {
      EXPECT_LE(worst, 3.0 + 1e-6);
    }
    sim::Frame exact = s.render_exact(T, 1'000'000'000);
    EXPECT_EQ(exact.depth_ts_ns - exact.rgb_ts_ns, 12'000'000);
  }
}
