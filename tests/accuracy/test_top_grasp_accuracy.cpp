// Top grasp against the simulator's ground truth, through the shipped graphs/top_grasp.json.
//
// Protocol (DESIGN.md section 6, mission poses): one 8 x 20 cm red cylinder lying on the floor at a random
// yaw, 0.8-1.2 m from the origin in x and y; the camera looks straight down from 0.5-1.0 m above the floor,
// within 5 cm (horizontally) of the object, at a random body yaw. 50 trials with exact depth, the same 50
// with Kinect noise. Bounds (exact depth, the targets): cylinder yaw error <= 0.1 deg mean and
// <= 0.3 deg max; grasp point <= 1 cm 3D and <= 0.5 cm across the approach (xy). The noisy figures and the
// cheap contour_axis yaw are measured and printed next to them (GF_BINARY_DIR/accuracy/top_grasp.json).
#include <gtest/gtest.h>

#include <cmath>

#include "../integration/scenes.hpp"
#include "graspflow/stages/vision/contour_axis.hpp"

namespace {

using gf::testing::Stats;

double yaw_error_deg(double a, double b) {
  double d = std::fmod(std::abs(a - b), 180.0);
  return std::min(d, 180.0 - d);
}

struct Trial {
  double yaw_deg;
  Eigen::Vector3d object;
  Eigen::Isometry3d T_world_camera;
};

std::vector<Trial> trials(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> yaw(-90, 90), xy(0.8, 1.2), h(0.5, 1.0), off(-0.05, 0.05),
      body(-180, 180);
  std::vector<Trial> t;
  for (int i = 0; i < n; ++i) {
    Trial x;
    x.yaw_deg = yaw(rng);
    x.object = {xy(rng), xy(rng), 0.04};
    const Eigen::Vector3d cam(x.object.x() + off(rng), x.object.y() + off(rng), h(rng));
    x.T_world_camera = gf::testing::look_down(cam, body(rng));
    t.push_back(x);
  }
  return t;
}

struct Figures {
  Stats yaw, contour_yaw, point_3d, point_2d, centroid_3d;
  int planned = 0, refused = 0;
  std::vector<std::string> reasons;
};

Figures run(gf::sim::DepthNoise noise, const std::vector<Trial>& set) {
  gf::Graph g = gf::testing::load_graph("graphs/top_grasp.json");
  Figures f;
  int64_t ts = 1'000'000'000;
  for (const Trial& t : set) {
    gf::sim::World w = gf::testing::floor_world(noise);
    w.objects.push_back(gf::testing::lying_cylinder(t.object.x(), t.object.y(), t.yaw_deg));
    gf::sim::Simulator sim(w, 7);
    const gf::Camera cam = sim.camera();
    const gf::sim::Frame fr = noise == gf::sim::DepthNoise::None ? sim.render_exact(t.T_world_camera, ts)
                                                                 : sim.render(t.T_world_camera, ts);
    const gf::Frame out = g.run(gf::testing::graph_inputs(fr, cam), ts);
    ts += 33'000'000;
    const auto& grasp = out.output("grasp").get<gf::Grasp>();
    const auto& cyl = out.output("cylinder").get<gf::Cylinder>();
    if (grasp.mode != gf::Grasp::Top) {
      ++f.refused;
      f.reasons.push_back(grasp.reason);
      continue;
    }
    ++f.planned;
    f.yaw.add(yaw_error_deg(cyl.yaw_deg, t.yaw_deg));
    f.point_3d.add((grasp.point - t.object).norm());
    f.point_2d.add((grasp.point - t.object).head<2>().norm());
    const auto& centroid = out.output("centroid").get<gf::WorldPoint>();
    if (centroid.valid) f.centroid_3d.add((centroid.p - t.object).norm());
    gf::Pose pose{fr.T_world_camera};
    const auto axis = gf::vision::contour_axis(out.output("blobs").get<gf::Blobs>(), {}, &cam, &pose);
    if (axis.cylinder.valid) f.contour_yaw.add(yaw_error_deg(axis.yaw_deg, t.yaw_deg));
  }
  return f;
}

nlohmann::json to_json(const Figures& f) {
  return {{"trials_planned", f.planned},
          {"trials_refused", f.refused},
          {"refusal_reasons", f.reasons},
          {"cylinder_yaw_error_deg", f.yaw.to_json()},
          {"contour_axis_yaw_error_deg", f.contour_yaw.to_json()},
          {"grasp_point_error_3d_cm", f.point_3d.to_json(100)},
          {"grasp_point_error_2d_cm", f.point_2d.to_json(100)},
          {"visible_centroid_error_3d_cm", f.centroid_3d.to_json(100)}};
}

TEST(TopGraspAccuracy, FiftyRandomYawsExactAndKinect) {
  const auto set = trials(50, 20261212);
  const Figures exact = run(gf::sim::DepthNoise::None, set);
  const Figures kinect = run(gf::sim::DepthNoise::Kinect, set);
  gf::testing::write_results("top_grasp", {{"protocol",
                                            "50 lying cylinders, random yaw, camera 0.5-1.0 m above, "
                                            "looking down, within 5 cm horizontally"},
                                           {"exact_depth", to_json(exact)},
                                           {"kinect_noise", to_json(kinect)}});

  // Every trial is a whole, centred object: all must be planned.
  EXPECT_EQ(exact.planned, 50) << ::testing::PrintToString(exact.reasons);
  EXPECT_LE(exact.yaw.mean(), 0.1);
  EXPECT_LE(exact.yaw.max(), 0.3);
  EXPECT_LE(exact.point_3d.max(), 0.01);
  EXPECT_LE(exact.point_2d.max(), 0.005);
  // With Kinect noise the plan must still be made and stay within the 3D grasp margin.
  EXPECT_EQ(kinect.planned, 50) << ::testing::PrintToString(kinect.reasons);
  EXPECT_LE(kinect.point_3d.max(), 0.01);
}

}  // namespace
