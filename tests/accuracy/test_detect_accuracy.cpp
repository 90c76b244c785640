// Detection against the simulator's ground truth: blob centres, back-projected points (graphs/detect.json)
// and the lying / standing decision (circularity in graphs/top_grasp.json).
//
//   - Scan frames: camera looking down from 0.5-1.5 m, one lying red cylinder anywhere in the image (whole).
//     Blob centre vs the true silhouette's centre (object ids): <= 0.5 px; vs the projection of the object's
//     centre: <= 2 px mean, and the ray through the blob centre passes within 1 cm of the object's centre
//     (the off-axis silhouette of a 3D object is shifted by its visible side wall; 1 cm is well inside what
//     the approach corrects). Back-projected point vs the analytic
//     point (the ray through the blob centre intersected with the true cylinder surface): <= 3 mm with
//     exact depth (one pixel at 1.5 m is 2.9 mm); Kinect noise printed, and bounded by the 1.5 cm the
//     approach tolerates.
//   - Classification: 100 random poses, lying and standing, 0.5-1.5 m, about a third cut by the image
//     border: never a wrong class (a refusal with a reason is allowed), every whole blob classified right.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "../integration/scenes.hpp"

namespace {

using gf::testing::Stats;

// First hit of the ray o + t d (t > 0) with a capped cylinder; +inf when it misses.
double ray_cylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& a, double r, double half_len) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d w = o - c;
  const Eigen::Vector3d dp = d - d.dot(a) * a, wp = w - w.dot(a) * a;
  const double A = dp.squaredNorm(), B = 2 * dp.dot(wp), C = wp.squaredNorm() - r * r;
  const double disc = B * B - 4 * A * C;
  if (A > 1e-15 && disc >= 0) {
    for (double t : {(-B - std::sqrt(disc)) / (2 * A), (-B + std::sqrt(disc)) / (2 * A)})
      if (t > 0 && std::abs((w + t * d).dot(a)) <= half_len) best = std::min(best, t);
  }
  for (double s : {-half_len, half_len}) {
    const double den = d.dot(a);
    if (std::abs(den) < 1e-15) continue;
    const double t = (s - w.dot(a)) / den;
    const Eigen::Vector3d q = w + t * d;
    if (t > 0 && (q - q.dot(a) * a).norm() <= r) best = std::min(best, t);
  }
  return best;
}

bool touches_border(const cv::Mat& mask) {
  const int w = mask.cols, h = mask.rows;
  return cv::countNonZero(mask.row(0)) || cv::countNonZero(mask.row(h - 1)) ||
         cv::countNonZero(mask.col(0)) || cv::countNonZero(mask.col(w - 1));
}

struct DetectFigures {
  Stats centre_px, mask_centre_px, ray_miss_m, point_m;
  int missed = 0;
};

TEST(DetectAccuracy, BlobCentreAndBackProjection) {
  gf::Graph g = gf::testing::load_graph("graphs/detect.json");
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> h(0.5, 1.5), u(-1, 1), yaw(-90, 90), body(-180, 180);
  DetectFigures exact, kinect;
  int64_t ts = 1'000'000'000;
  int trials = 0;
  while (trials < 50) {
    const double height = h(rng);
    const Eigen::Vector3d cam(1.0, 1.0, height);
    // Object anywhere in view: the footprint is about 0.9 h x 1.2 h at height h.
    gf::sim::World w = gf::testing::floor_world(gf::sim::DepthNoise::None);
    w.objects.push_back(
        gf::testing::lying_cylinder(1.0 + 0.40 * height * u(rng), 1.0 + 0.55 * height * u(rng), yaw(rng)));
    const Eigen::Isometry3d T = gf::testing::look_down(cam, body(rng));
    gf::sim::Simulator sim_exact(w, 3);
    const gf::sim::Frame fe = sim_exact.render_exact(T, ts);
    if (touches_border(gf::sim::object_mask(fe.object_ids, 0)) || cv::countNonZero(fe.object_ids == 0) < 300)
      continue;  // this protocol is about whole objects
    ++trials;
    w.camera.depth_noise = gf::sim::DepthNoise::Kinect;
    gf::sim::Simulator sim_noisy(w, 3 + uint64_t(trials));
    const gf::sim::Frame fk = sim_noisy.render(T, ts);
    const gf::Camera camera = sim_exact.camera();
    const gf::sim::Object& o = w.objects[0];
    for (auto [frame, fig] : {std::pair{&fe, &exact}, std::pair{&fk, &kinect}}) {
      const gf::Frame out = g.run(gf::testing::graph_inputs(*frame, camera), ts);
      const auto& blobs = out.output("blobs").get<gf::Blobs>();
      const auto& pts = out.output("points").get<gf::Points>();
      if (blobs.items.size() != 1 || pts.xyz.size() != 1 || (!pts.valid.empty() && !pts.valid[0])) {
        ++fig->missed;
        continue;
      }
      const cv::Point2d c = blobs.items[0].center;
      const auto proj = gf::sim::project(camera, T, o.position);
      ASSERT_TRUE(proj.has_value());
      fig->centre_px.add(std::hypot(c.x - proj->x, c.y - proj->y));
      const cv::Moments mo = cv::moments(gf::sim::object_mask(frame->object_ids, 0), true);
      fig->mask_centre_px.add(std::hypot(c.x - mo.m10 / mo.m00, c.y - mo.m01 / mo.m00));
      const Eigen::Vector3d d_cam((c.x - camera.cx) / camera.fx, (c.y - camera.cy) / camera.fy, 1);
      const Eigen::Vector3d d = T.linear() * d_cam;
      const Eigen::Vector3d to_centre = o.position - T.translation();
      fig->ray_miss_m.add((to_centre - to_centre.dot(d.normalized()) * d.normalized()).norm());
      const double t =
          ray_cylinder(T.translation(), d, o.position, gf::sim::object_axis(o), o.radius, o.length / 2);
      ASSERT_TRUE(std::isfinite(t)) << "the blob centre's ray misses the cylinder";
      fig->point_m.add((pts.xyz[0] - (T.translation() + t * d)).norm());
    }
    ts += 33'000'000;
  }
  gf::testing::write_results(
      "detect",
      {{"protocol", "50 whole lying cylinders anywhere in view, camera looking down from 0.5-1.5 m"},
       {"exact_depth",
        {{"missed", exact.missed},
         {"blob_centre_error_px", exact.centre_px.to_json()},
         {"blob_centre_vs_true_silhouette_px", exact.mask_centre_px.to_json()},
         {"blob_centre_ray_miss_of_object_centre_cm", exact.ray_miss_m.to_json(100)},
         {"back_projection_error_mm", exact.point_m.to_json(1000)}}},
       {"kinect_noise",
        {{"missed", kinect.missed},
         {"blob_centre_error_px", kinect.centre_px.to_json()},
         {"blob_centre_vs_true_silhouette_px", kinect.mask_centre_px.to_json()},
         {"blob_centre_ray_miss_of_object_centre_cm", kinect.ray_miss_m.to_json(100)},
         {"back_projection_error_mm", kinect.point_m.to_json(1000)}}}});
  EXPECT_EQ(exact.missed, 0);
  EXPECT_EQ(kinect.missed, 0);
  // The blob is the object's silhouette: its centre matches the true silhouette's to a fraction of a pixel.
  EXPECT_LE(exact.mask_centre_px.max(), 0.5);
  // The silhouette of a 3D object seen off-axis is not centred on its projected centre (the visible side
  // wall shifts it): a few pixels, bounded where it matters, on the object: the ray through the blob centre
  // passes within 1 cm of the object's centre.
  EXPECT_LE(exact.centre_px.mean(), 2.0);
  EXPECT_LE(exact.ray_miss_m.max(), 0.01);
  EXPECT_LE(exact.point_m.max(), 0.003);
  EXPECT_LE(kinect.point_m.max(), 0.015);
}

TEST(DetectAccuracy, CircularityOverHundredPosesIncludingCutObjects) {
  gf::Graph g = gf::testing::load_graph("graphs/top_grasp.json");
  std::mt19937_64 rng(5150);
  std::uniform_real_distribution<double> h(0.5, 1.5), u(-1, 1), yaw(-90, 90), body(-180, 180);
  std::bernoulli_distribution standing(0.5);
  int cut_refused_by_graph = 0;
  int whole = 0, cut = 0, right = 0, refused = 0, wrong = 0, whole_right = 0;
  std::vector<std::string> wrong_notes, refusals;
  nlohmann::json cases = nlohmann::json::array();
  int64_t ts = 1'000'000'000;
  for (int i = 0; i < 100;) {
    const double height = h(rng);
    const bool is_standing = standing(rng);
    gf::sim::World w = gf::testing::floor_world(gf::sim::DepthNoise::Kinect);
    // Up to 0.55 h x 0.70 h off the optical axis: a good share of the objects is cut by the border.
    const double x = 1.0 + 0.55 * height * u(rng), y = 1.0 + 0.70 * height * u(rng);
    w.objects.push_back(is_standing ? gf::testing::standing_cylinder(x, y, 0.0)
                                    : gf::testing::lying_cylinder(x, y, yaw(rng)));
    gf::sim::Simulator sim(w, uint64_t(i) + 1);
    const Eigen::Isometry3d T =
        gf::testing::look_down({1.0, 1.0, height + (is_standing ? 0.2 : 0.0)}, body(rng));
    const gf::sim::Frame f = sim.render(T, ts);
    ts += 33'000'000;
    const cv::Mat m = gf::sim::object_mask(f.object_ids, 0);
    if (cv::countNonZero(m) < 400) continue;  // mostly out of view: not a classification trial
    ++i;
    const bool is_cut = touches_border(m);
    (is_cut ? cut : whole)++;
    const gf::Frame out = g.run(gf::testing::graph_inputs(f, sim.camera()), ts);
    const auto& cls = out.output("class").get<gf::BlobClass>();
    // Whatever the class, the graph never plans a grasp on a blob cut by the border: verify refuses it.
    if (is_cut) {
      const auto& grasp = out.output("grasp").get<gf::Grasp>();
      EXPECT_EQ(grasp.mode, gf::Grasp::None) << grasp.reason;
      cut_refused_by_graph += grasp.mode == gf::Grasp::None;
    }
    const auto truth = is_standing ? gf::BlobClass::Standing : gf::BlobClass::Lying;
    cases.push_back({{"truth", gf::to_string(truth)},
                     {"cut", is_cut},
                     {"height_m", height},
                     {"class", gf::to_string(cls.kind)},
                     {"circularity", cls.circularity}});
    if (cls.kind == truth) {
      ++right;
      whole_right += !is_cut;
    } else if (cls.kind == gf::BlobClass::Unknown) {
      ++refused;
      EXPECT_FALSE(cls.reason.empty());
      refusals.push_back(cls.reason);
    } else {
      ++wrong;
      wrong_notes.push_back(std::string(is_standing ? "standing" : "lying") + (is_cut ? " (cut)" : "") +
                            " classified " + gf::to_string(cls.kind) +
                            ", C = " + std::to_string(cls.circularity) + " (" + cls.reason + ")");
    }
  }
  gf::testing::write_results("circularity",
                             {{"protocol", "100 poses 0.5-1.5 m above, lying or standing, Kinect"},
                              {"whole", whole},
                              {"cut_by_border", cut},
                              {"cut_with_no_grasp_planned", cut_refused_by_graph},
                              {"correct", right},
                              {"refused_with_reason", refused},
                              {"wrong", wrong},
                              {"wrong_cases", wrong_notes},
                              {"refusals", refusals},
                              {"cases", cases}});
  EXPECT_GE(cut, 20) << "the set must hold partially visible objects";
  EXPECT_EQ(wrong, 0) << ::testing::PrintToString(wrong_notes);
  EXPECT_EQ(whole_right, whole);
}

}  // namespace
