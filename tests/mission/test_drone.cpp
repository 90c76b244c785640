// The drone model: frames of the two flight modes, collisions, and the statistics of the noisy odometry
// (hover wander: standard deviation, time constant, bound; reported odometry: delay and white noise).
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "graspflow/mission/drone.hpp"

using namespace gf::mission;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(DroneFrames, CameraLooksDownInTricopterAndForwardInHorizontalMode) {
  DroneModel m;
  Drone d(m, BodyPose{{1, 2, 1.5}, kPi / 2, 0}, 1);
  Eigen::Isometry3d T = d.camera_from(BodyPose{{1, 2, 1.5}, kPi / 2, 0});
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);  // optical axis down
  EXPECT_LT((T.linear().col(1) - Eigen::Vector3d(0, -1, 0)).norm(),
            1e-9);  // image down = backward (heading +y)
  Eigen::Isometry3d H = d.camera_from(BodyPose{{1, 2, 1.5}, kPi / 2, kPi / 2});
  EXPECT_LT((H.linear().col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-9);   // optical axis along the heading
  EXPECT_LT((H.linear().col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);  // image down = world down
  EXPECT_EQ(BodyPose({{0, 0, 0}, 0, kPi / 2}).mode(), FlightMode::Horizontal);
  // The gripper: below the body in tricopter mode, ahead of it in horizontal mode.
  EXPECT_LT((d.gripper_from({{0, 0, 1}, 0, 0}) - Eigen::Vector3d(0, 0, 1 - 0.35)).norm(), 1e-9);
  EXPECT_LT((d.gripper_from({{0, 0, 1}, 0, kPi / 2}) - Eigen::Vector3d(0.35, 0, 1)).norm(), 1e-9);
}

TEST(DroneFrames, PerfectOdometryIsTheTruePose) {
  DroneModel m;
  Drone d(m, BodyPose{{0, 0, 1}, 0, 0}, 3);
  d.fly_to(BodyPose{{1, 0.5, 1.2}, 0.3, 0});
  EXPECT_LT((d.true_pose().p - Eigen::Vector3d(1, 0.5, 1.2)).norm(), 1e-9);
  EXPECT_LT((d.odometry().p - d.true_pose().p).norm(), 1e-12);
  EXPECT_GT(d.distance_flown_m(), 1.1);
}

TEST(DroneCollisions, BoxOverlapAndFlightIntoAShelf) {
  Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_TRUE(boxes_overlap({0, 0, 0}, I, {1, 1, 1}, {1.9, 0, 0}, I, {1, 1, 1}));
  EXPECT_FALSE(boxes_overlap({0, 0, 0}, I, {1, 1, 1}, {2.1, 0, 0}, I, {1, 1, 1}));
  Eigen::Matrix3d R = Eigen::AngleAxisd(kPi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // A 45-degree box reaches sqrt(2) along x.
  EXPECT_TRUE(boxes_overlap({0, 0, 0}, I, {1, 1, 1}, {2.3, 0, 0}, R, {1, 1, 1}));
  EXPECT_FALSE(boxes_overlap({0, 0, 0}, I, {1, 1, 1}, {2.5, 0, 0}, R, {1, 1, 1}));

  DroneModel m;
  Obstacle shelf{"shelf", {2, 0, 0.4}, {0.6, 1.2, 0.8}, 0};
  Drone over(m, BodyPose{{0, 0, 1.5}, 0, 0}, 1, {shelf});
  over.fly_to(BodyPose{{4, 0, 1.5}, 0, 0});  // well above the shelf top (0.8 m)
  EXPECT_EQ(over.collisions(), 0);
  Drone through(m, BodyPose{{0, 0, 0.5}, 0, 0}, 1, {shelf});
  through.fly_to(BodyPose{{4, 0, 0.5}, 0, 0});
  EXPECT_EQ(through.collisions(), 1);  // one contact, however many control steps it lasts
  ASSERT_EQ(through.collision_log().size(), 1u);
  EXPECT_NE(through.collision_log()[0].find("shelf"), std::string::npos);
}

TEST(DroneNoise, HoverWanderStatistics) {
  DroneModel m;
  m.odometry = Odometry::Noisy;
  Drone d(m, BodyPose{{0, 0, 1}, 0, 0}, 42);
  const double dt = 1.0 / m.control_rate_hz;
  std::vector<Eigen::Vector3d> w;
  const int n = int(2000 / dt);  // 2000 s of hovering: ~2000 time constants
  for (int i = 0; i < n; ++i) {
    d.hover(dt);
    w.push_back(d.true_pose().p - d.setpoint().p);
  }
  double peak = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), var = Eigen::Vector3d::Zero();
  for (const auto& v : w) {
    peak = std::max(peak, v.norm());
    mean += v / n;
  }
  for (const auto& v : w) var += (v - mean).cwiseAbs2() / n;
  EXPECT_LE(peak, m.hover_peak_m + 1e-12);  // peaks within +-7 cm
  EXPECT_GT(peak, 0.05);                    // and they do get there
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mean(i), 0.0, 0.004) << "axis " << i;
    // Stationary sigma (the bound clips a little of the tail).
    EXPECT_NEAR(std::sqrt(var(i)), m.hover_sigma_m, 0.15 * m.hover_sigma_m) << "axis " << i;
  }
  // Time constant: autocorrelation at a 1 s lag of the low-passed OU process,
  // (tau e^{-L/tau} - ts e^{-L/ts}) / (tau - ts).
  const int lag = int(1.0 / dt);
  double c0 = 0, c1 = 0;
  for (int i = 0; i + lag < n; ++i) {
    c0 += (w[std::size_t(i)].x() - mean.x()) * (w[std::size_t(i)].x() - mean.x());
    c1 += (w[std::size_t(i)].x() - mean.x()) * (w[std::size_t(i + lag)].x() - mean.x());
  }
  const double tau = m.hover_tau_s, ts = m.hover_smooth_s;
  const double expected = (tau * std::exp(-1.0 / tau) - ts * std::exp(-1.0 / ts)) / (tau - ts);
  EXPECT_NEAR(c1 / c0, expected, 0.08);
}

TEST(DroneNoise, OdometryIsDelayedTruePosePlusWhiteNoise) {
  DroneModel m;
  m.odometry = Odometry::Noisy;
  Drone d(m, BodyPose{{0, 0, 1}, 0, 0}, 7);
  const double dt = 1.0 / m.control_rate_hz;
  const int delay_steps = int(std::lround(m.odom_delay_ms * 1e-3 / dt));
  std::vector<BodyPose> truth;
  std::vector<double> ex, eyaw, ex_now;
  for (int i = 0; i < 60000; ++i) {
    d.hover(dt);
    truth.push_back(d.true_pose());
    BodyPose o = d.odometry();
    if (int(truth.size()) > delay_steps + 1) {
      const BodyPose& delayed = truth[truth.size() - 1 - std::size_t(delay_steps)];
      // 30 ms at 50 Hz is 1.5 steps: interpolate between the two neighbours.
      const BodyPose& older = truth[truth.size() - 2 - std::size_t(delay_steps)];
      Eigen::Vector3d ref = 0.5 * (delayed.p + older.p);
      ex.push_back(o.p.x() - ref.x());
      ex_now.push_back(o.p.x() - truth.back().p.x());
      eyaw.push_back(o.yaw - truth.back().yaw);
    }
  }
  auto stats = [](const std::vector<double>& v) {
    double m = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()), s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::pair{m, std::sqrt(s / double(v.size()))};
  };
  auto [mx, sx] = stats(ex);
  EXPECT_NEAR(mx, 0, 0.0005);
  EXPECT_NEAR(sx, m.odom_sigma_m, 0.05 * m.odom_sigma_m);  // white noise about the delayed pose
  auto [myaw, syaw] = stats(eyaw);
  EXPECT_NEAR(myaw, 0, 0.001);
  EXPECT_NEAR(syaw * 180 / kPi, m.odom_yaw_sigma_deg, 0.05 * m.odom_yaw_sigma_deg);
  // Against the current true pose the error is larger (the delay adds the wander's motion) but not by much:
  // the wander is band-limited.
  auto [mn, sn] = stats(ex_now);
  EXPECT_GT(sn, sx);
  EXPECT_LT(sn, 1.3 * sx);
  // White: consecutive errors about the delayed pose are uncorrelated.
  double c0 = 0, c1 = 0;
  for (std::size_t i = 0; i + 1 < ex.size(); ++i) {
    c0 += (ex[i] - mx) * (ex[i] - mx);
    c1 += (ex[i] - mx) * (ex[i + 1] - mx);
  }
  EXPECT_LT(std::abs(c1 / c0), 0.05);
  (void)mn;
}

TEST(DroneNoise, ParametersAreDescribed) {
  DroneModel m;
  m.odometry = Odometry::Noisy;
  std::string s = m.describe();
  for (const char* key :
       {"tau 1.00 s", "sigma 2.3 cm", "peak 7.0 cm", "delay 30 ms", "1.0 cm/axis", "0.50 deg"})
    EXPECT_NE(s.find(key), std::string::npos) << key << " missing from: " << s;
  EXPECT_THROW(parse_odometry("bumpy"), std::invalid_argument);
}
