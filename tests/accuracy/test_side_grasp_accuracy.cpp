// Side grasp against the simulator's ground truth, through the shipped graphs/side_grasp.json.
//
// Protocol: a shelf 0.5 x 1.2 x 0.8 m (front edge at x = 1.75 m), one 8 x 20 cm red cylinder standing on it;
// the camera looks straight down from 0.7-1.0 m above the shelf top, within 3 cm (horizontally) of the
// object, at a random body yaw (the mission's approach before the side branch, high enough that the image
// shows 0.25 m of shelf around the object: nearer the image border plane_contour refuses, rightly, because
// the true edge may be out of view).
//   - Edge distance: 50 objects at random places on the front half of the shelf; |plane_edge.distance_m -
//     true horizontal distance from the axis to the nearest top edge| <= 0.5 cm (exact depth).
//   - Feasibility: 50 objects whose distance to the front edge runs evenly over 0.05-0.25 m (straddling
//     d_max = 0.15 m); the side/none decision must be right in every trial.
// Exact depth and Kinect noise; figures in GF_BINARY_DIR/accuracy/side_grasp.json.
#include <gtest/gtest.h>

#include <cmath>

#include "../integration/scenes.hpp"
#include "graspflow/stages/geometry/back_project.hpp"
#include "graspflow/stages/grasp/pose_estimator.hpp"

namespace {

using gf::testing::Stats;

constexpr double kDMax = 0.15;

struct Trial {
  Eigen::Vector3d object;  // centre of the standing cylinder
  Eigen::Isometry3d T_world_camera;
};

gf::sim::Shelf the_shelf() {
  return gf::testing::shelf(2.0, 0.0);
}

Trial make_trial(double x, double y, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> h(0.7, 1.0), off(-0.03, 0.03), body(-180, 180);
  const double top = gf::sim::shelf_top_z(the_shelf());
  Trial t;
  t.object = {x, y, top + 0.10};
  t.T_world_camera = gf::testing::look_down({x + off(rng), y + off(rng), top + h(rng)}, body(rng));
  return t;
}

struct Figures {
  Stats edge_error, approach_yaw_error, point_2d, point_3d;
  int correct = 0, wrong = 0, invalid_edge = 0;
  std::vector<std::string> notes;
};

Figures run(gf::sim::DepthNoise noise, const std::vector<Trial>& set) {
  gf::Graph g = gf::testing::load_graph("graphs/side_grasp.json");
  Figures f;
  int64_t ts = 1'000'000'000;
  for (const Trial& t : set) {
    gf::sim::World w = gf::testing::floor_world(noise);
    w.shelves.push_back(the_shelf());
    w.objects.push_back(
        gf::testing::standing_cylinder(t.object.x(), t.object.y(), gf::sim::shelf_top_z(w.shelves[0])));
    gf::sim::Simulator sim(w, 11);
    const gf::sim::Frame fr = noise == gf::sim::DepthNoise::None ? sim.render_exact(t.T_world_camera, ts)
                                                                 : sim.render(t.T_world_camera, ts);
    const gf::Frame out = g.run(gf::testing::graph_inputs(fr, sim.camera()), ts);
    ts += 33'000'000;
    const auto& edge = out.output("plane_edge").get<gf::PlaneEdge>();
    const auto& grasp = out.output("grasp").get<gf::Grasp>();
    Eigen::Vector3d edge_point;
    const double truth = gf::sim::distance_to_shelf_edge(w.shelves[0], t.object, &edge_point);
    const bool feasible = truth <= kDMax;
    if (!edge.valid) {
      ++f.invalid_edge;
      f.notes.push_back("edge invalid at d = " + std::to_string(truth) + ": " + edge.reason);
    } else {
      f.edge_error.add(std::abs(edge.distance_m - truth));
    }
    const bool decided_side = grasp.mode == gf::Grasp::Side;
    if (decided_side == feasible) {
      ++f.correct;
    } else {
      ++f.wrong;
      f.notes.push_back("d = " + std::to_string(truth) + " m: got " + gf::to_string(grasp.mode) + " " +
                        grasp.reason);
    }
    if (decided_side) {
      // The drone faces the object: against the true outward direction from the object to the edge.
      Eigen::Vector3d out_dir = edge_point - t.object;
      out_dir.z() = 0;
      const double true_yaw = std::atan2(-out_dir.y(), -out_dir.x()) * 180 / M_PI;
      double dy = std::fmod(std::abs(grasp.yaw_deg - true_yaw), 360.0);
      f.approach_yaw_error.add(std::min(dy, 360 - dy));
      if (std::min(dy, 360 - dy) > 1.0)
        f.notes.push_back("approach yaw error " + std::to_string(std::min(dy, 360 - dy)) +
                          " deg at d = " + std::to_string(truth) + " m; edge point error " +
                          std::to_string((edge.edge_point - edge_point).head<2>().norm()) + " m, outward (" +
                          std::to_string(edge.outward.x()) + ", " + std::to_string(edge.outward.y()) + ")");
      // 2D: across the approach direction (lateral + vertical); 3D: everything.
      const Eigen::Vector3d e = grasp.point - t.object;
      const Eigen::Vector3d along = -out_dir.normalized();
      f.point_3d.add(e.norm());
      f.point_2d.add((e - e.dot(along) * along).norm());
    }
  }
  return f;
}

nlohmann::json to_json(const Figures& f) {
  return {{"decisions_correct", f.correct},
          {"decisions_wrong", f.wrong},
          {"edge_invalid", f.invalid_edge},
          {"notes", f.notes},
          {"edge_distance_error_cm", f.edge_error.to_json(100)},
          {"approach_yaw_error_deg", f.approach_yaw_error.to_json()},
          {"grasp_point_error_2d_cm", f.point_2d.to_json(100)},
          {"grasp_point_error_3d_cm", f.point_3d.to_json(100)}};
}

TEST(SideGraspAccuracy, EdgeDistanceOnTheFrontHalfOfTheShelf) {
  std::mt19937_64 rng(424242);
  std::uniform_real_distribution<double> x(1.75 + 0.05, 2.0), y(-0.5, 0.5);
  std::vector<Trial> set;
  for (int i = 0; i < 50; ++i) {
    const double xi = x(rng), yi = y(rng);
    set.push_back(make_trial(xi, yi, rng));
  }
  const Figures exact = run(gf::sim::DepthNoise::None, set);
  const Figures kinect = run(gf::sim::DepthNoise::Kinect, set);
  gf::testing::write_results("side_grasp_edge",
                             {{"protocol",
                               "50 standing cylinders on the front half of a shelf, camera 0.7-1.0 m "
                               "above the shelf top, looking down"},
                              {"exact_depth", to_json(exact)},
                              {"kinect_noise", to_json(kinect)}});
  EXPECT_EQ(exact.invalid_edge, 0) << ::testing::PrintToString(exact.notes);
  EXPECT_LE(exact.edge_error.max(), 0.005);
  EXPECT_EQ(kinect.invalid_edge, 0) << ::testing::PrintToString(kinect.notes);
  // Kinect: printed (see side_grasp_edge.json); the 0.5 cm bound is the exact-depth target.
  // The side grasp point: on the axis at mid-height, within the 1 cm grasp margin (exact depth).
  EXPECT_EQ(exact.point_3d.v.size(), exact.point_2d.v.size());
  EXPECT_LE(exact.point_3d.max(), 0.01);
  EXPECT_LE(exact.point_2d.max(), 0.002);
}

TEST(SideGraspAccuracy, FeasibilityStraddlingDMax) {
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> y(-0.3, 0.3);
  std::vector<Trial> set;
  for (int i = 0; i < 50; ++i) {
    const double d = 0.05 + 0.20 * (i + 0.5) / 50;  // 0.052 .. 0.248 m from the front edge (x = 1.75)
    const double yi = y(rng);
    set.push_back(make_trial(1.75 + d, yi, rng));
  }
  const Figures exact = run(gf::sim::DepthNoise::None, set);
  const Figures kinect = run(gf::sim::DepthNoise::Kinect, set);
  gf::testing::write_results(
      "side_grasp_feasibility",
      {{"protocol", "50 standing cylinders 0.05-0.25 m from the front edge (d_max 0.15 m)"},
       {"exact_depth", to_json(exact)},
       {"kinect_noise", to_json(kinect)}});
  EXPECT_EQ(exact.correct, 50) << ::testing::PrintToString(exact.notes);
  EXPECT_EQ(kinect.correct, 50) << ::testing::PrintToString(kinect.notes);
}

// The forward view (horizontal mode, camera at the approach pose facing the object, at its height): the
// grasp point from the visible-surface centroid pushed back onto the axis (pose_estimator's fallback when
// no cylinder fit is available). 50 objects on the front half of the shelf; the camera 0.70 m out from the
// front edge, +-3 cm laterally, +-2 cm in height, +-5 deg in yaw. Bounds (exact depth): the DESIGN
// targets for a side grasp, <= 0.2 cm across the approach (lateral + vertical) and <= 1 cm 3D.
TEST(SideGraspAccuracy, ForwardViewCentroidPushedOntoTheAxis) {
  gf::Graph detect = gf::testing::load_graph("graphs/detect.json");
  std::mt19937_64 rng(31337);
  std::uniform_real_distribution<double> x(1.80, 2.0), y(-0.4, 0.4), lat(-0.03, 0.03), dz(-0.02, 0.02),
      yaw(-5, 5);
  Stats exact_2d, exact_3d, kinect_2d, kinect_3d, raw_centroid_3d;
  int64_t ts = 1'000'000'000;
  for (int i = 0; i < 50; ++i) {
    const double top = gf::sim::shelf_top_z(the_shelf());
    const Eigen::Vector3d object(x(rng), y(rng), top + 0.10);
    const Eigen::Vector3d eye(1.75 - 0.70, object.y() + lat(rng), object.z() + dz(rng));
    const double a = yaw(rng) * M_PI / 180;
    const Eigen::Isometry3d T = gf::sim::look_at(eye, eye + Eigen::Vector3d(std::cos(a), std::sin(a), 0));
    gf::PlaneEdge edge;  // what plane_contour gives from the view above (exact: the front edge)
    edge.valid = edge.feasible = true;
    edge.outward = {-1, 0, 0};
    edge.edge_point = {1.75, object.y(), top};
    edge.distance_m = object.x() - 1.75;
    edge.support_height_m = top;
    edge.approach = Eigen::Translation3d(1.05, object.y(), object.z()) * Eigen::Isometry3d::Identity();
    for (auto noise : {gf::sim::DepthNoise::None, gf::sim::DepthNoise::Kinect}) {
      gf::sim::World w = gf::testing::floor_world(noise);
      w.shelves.push_back(the_shelf());
      w.objects.push_back(gf::testing::standing_cylinder(object.x(), object.y(), top));
      gf::sim::Simulator sim(w, uint64_t(i) + 1);
      const auto f = noise == gf::sim::DepthNoise::None ? sim.render_exact(T, ts) : sim.render(T, ts);
      const gf::Frame out = detect.run(gf::testing::graph_inputs(f, sim.camera()), ts);
      const auto& blobs = out.output("blobs").get<gf::Blobs>();
      ASSERT_FALSE(blobs.items.empty()) << blobs.reason;
      gf::PoseEstimatorInputs in;
      in.cls.kind = gf::BlobClass::Standing;  // known from the view above
      in.plane_edge = edge;
      in.centroid = gf::geometry::centroid(blobs, 0, f.depth, sim.camera(), T);
      in.camera_position = T.translation();
      ASSERT_TRUE(in.centroid->valid) << in.centroid->reason;
      const gf::Grasp g = gf::estimate_grasp(in, {});
      ASSERT_EQ(g.mode, gf::Grasp::Side) << g.reason;
      EXPECT_EQ(g.point_source, "centroid");
      const Eigen::Vector3d e = g.point - object;
      const Eigen::Vector3d along = (object - eye).normalized();
      const double e2 = (e - e.dot(along) * along).norm();
      if (noise == gf::sim::DepthNoise::None) {
        exact_2d.add(e2);
        exact_3d.add(e.norm());
        raw_centroid_3d.add((in.centroid->p - object).norm());
      } else {
        kinect_2d.add(e2);
        kinect_3d.add(e.norm());
      }
    }
    ts += 33'000'000;
  }
  gf::testing::write_results(
      "side_grasp_forward_view",
      {{"protocol",
        "50 standing cylinders, camera 0.7 m out from the front edge at object height, facing it"},
       {"exact_depth",
        {{"grasp_point_error_2d_cm", exact_2d.to_json(100)},
         {"grasp_point_error_3d_cm", exact_3d.to_json(100)},
         {"visible_centroid_error_3d_cm", raw_centroid_3d.to_json(100)}}},
       {"kinect_noise",
        {{"grasp_point_error_2d_cm", kinect_2d.to_json(100)},
         {"grasp_point_error_3d_cm", kinect_3d.to_json(100)}}}});
  EXPECT_LE(exact_2d.max(), 0.002);
  EXPECT_LE(exact_3d.max(), 0.01);
}

}  // namespace
