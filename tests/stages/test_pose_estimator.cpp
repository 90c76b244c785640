// pose_estimator (stages/grasp/pose_estimator.hpp): the decision rules and the geometry of the plans.
#include <gtest/gtest.h>

#include <cmath>

#include "graspflow/stages/grasp/pose_estimator.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;

gf::BlobClass cls(gf::BlobClass::Kind k) {
  gf::BlobClass c;
  c.kind = k;
  c.circularity = k == gf::BlobClass::Standing ? 0.95 : 0.5;
  return c;
}

gf::Cylinder lying_cylinder(double yaw_deg) {
  gf::Cylinder c;
  c.valid = true;
  c.axis = {std::cos(yaw_deg * kPi / 180), std::sin(yaw_deg * kPi / 180), 0};
  c.center = {1.0, 0.5, 0.04};
  c.radius_m = 0.0402;
  c.length_m = 0.19;
  c.yaw_deg = yaw_deg;
  c.inliers = 900;
  return c;
}

gf::Cylinder standing_cylinder() {
  gf::Cylinder c;
  c.valid = true;
  c.axis = {0, 0, 1};
  c.center = {2.0, 0.1, 0.90};
  c.radius_m = 0.0398;
  c.length_m = 0.18;
  c.yaw_deg = 90;
  c.inliers = 700;
  return c;
}

// Shelf edge 0.1 m in front of an object at (2.0, 0.1), outward -x (towards the drone at x < 2).
gf::PlaneEdge feasible_edge() {
  gf::PlaneEdge e;
  e.valid = true;
  e.feasible = true;
  e.edge_point = {1.9, 0.1, 0.8};
  e.outward = {-1, 0, 0};
  e.distance_m = 0.10;
  e.support_height_m = 0.8;
  e.approach.translation() = Eigen::Vector3d(1.2, 0.1, 0.8);
  e.approach.linear() = Eigen::Matrix3d::Identity();  // body x along +x: facing the object
  e.approach_yaw_deg = 0;
  return e;
}

TEST(PoseEstimator, TopGraspAtTheAxisSegmentCentreNotTheVisibleCentroid) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Lying);
  in.cylinder = lying_cylinder(30);
  gf::WorldPoint centroid;
  centroid.valid = true;
  centroid.p =
      in.cylinder->center + Eigen::Vector3d(0, 0, kPi * 0.04 / 4);  // the visible surface, above the axis
  in.centroid = centroid;
  const gf::Grasp g = gf::estimate_grasp(in, {});
  ASSERT_EQ(g.mode, gf::Grasp::Top) << g.reason;
  EXPECT_LT((g.point - in.cylinder->center).norm(), 1e-12);
  EXPECT_EQ(g.point_source, "cylinder");
  EXPECT_DOUBLE_EQ(g.yaw_deg, 30);
  // Approach: 0.30 m above the point, gripper z down, gripper x along the cylinder axis.
  EXPECT_LT((g.approach.translation() - (g.point + Eigen::Vector3d(0, 0, 0.30))).norm(), 1e-12);
  EXPECT_NEAR(g.approach.linear().col(2).dot(Eigen::Vector3d(0, 0, -1)), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(g.approach.linear().col(0).dot(in.cylinder->axis)), 1.0, 1e-12);
  EXPECT_NEAR(g.approach.linear().determinant(), 1.0, 1e-12);
}

TEST(PoseEstimator, TopGraspRefusesWithoutAValidCylinder) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Lying);
  gf::Grasp g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_NE(g.reason.find("no cylinder"), std::string::npos) << g.reason;

  gf::Cylinder bad;
  bad.reason = "too few points for a fit (12 < 30)";
  in.cylinder = bad;
  g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_EQ(g.reason, "cylinder: too few points for a fit (12 < 30)");
}

TEST(PoseEstimator, RefusesACylinderOfTheWrongRadiusOrOrientation) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Lying);
  in.cylinder = lying_cylinder(0);
  in.cylinder->radius_m = 0.065;  // a red box fitted as a cylinder
  gf::Grasp g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_NE(g.reason.find("radius 0.065 m is off the expected 0.040 m"), std::string::npos) << g.reason;

  in.cylinder = lying_cylinder(0);
  in.cylinder->axis = Eigen::Vector3d(1, 0, 1).normalized();  // 45 deg from horizontal
  g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_NE(g.reason.find("45.0 deg from horizontal"), std::string::npos) << g.reason;
}

TEST(PoseEstimator, RefusesACylinderFarFromTheCentroid) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Lying);
  in.cylinder = lying_cylinder(0);
  gf::WorldPoint c;
  c.valid = true;
  c.p = in.cylinder->center + Eigen::Vector3d(0.3, 0, 0);
  in.centroid = c;
  const gf::Grasp g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_NE(g.reason.find("from the blob centroid"), std::string::npos) << g.reason;
}

TEST(PoseEstimator, VerifyRefusalAndUnknownClassWinOverEverything) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Lying);
  in.cylinder = lying_cylinder(10);
  gf::Verdict v;
  v.reason = "blob touches the left border (margin 2 px)";
  in.verdict = v;
  gf::Grasp g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_EQ(g.reason, "verify: blob touches the left border (margin 2 px)");

  in.verdict->ok = true;
  in.cls = gf::BlobClass{};
  in.cls.reason = "no blob";
  g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_EQ(g.reason, "class unknown: no blob");
}

TEST(PoseEstimator, SideGraspFromCylinderAndPlaneEdge) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Standing);
  in.cylinder = standing_cylinder();
  in.plane_edge = feasible_edge();
  const gf::Grasp g = gf::estimate_grasp(in, {});
  ASSERT_EQ(g.mode, gf::Grasp::Side) << g.reason;
  EXPECT_EQ(g.point_source, "cylinder");
  EXPECT_LT((g.point - in.cylinder->center).norm(), 1e-12);
  // Approach from the plane edge, at the object's height.
  EXPECT_NEAR(g.approach.translation().x(), 1.2, 1e-12);
  EXPECT_NEAR(g.approach.translation().y(), 0.1, 1e-12);
  EXPECT_NEAR(g.approach.translation().z(), 0.90, 1e-12);
  EXPECT_DOUBLE_EQ(g.yaw_deg, 0);
}

TEST(PoseEstimator, SideGraspInfeasibleCarriesTheEdgeReason) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Standing);
  in.cylinder = standing_cylinder();
  in.plane_edge = feasible_edge();
  in.plane_edge->feasible = false;
  in.plane_edge->distance_m = 0.23;
  in.plane_edge->reason = "distance 0.23 m > d_max 0.15 m";
  gf::Grasp g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_EQ(g.reason, "side grasp infeasible: distance 0.23 m > d_max 0.15 m");

  in.plane_edge->reason.clear();  // plane_contour leaves it empty and records its d_max
  in.plane_edge->d_max_m = 0.15;
  g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.reason, "side grasp infeasible: distance 0.23 m > d_max 0.15 m");

  in.plane_edge = gf::PlaneEdge{};
  in.plane_edge->reason = "plane not found";
  g = gf::estimate_grasp(in, {});
  EXPECT_EQ(g.mode, gf::Grasp::None);
  EXPECT_EQ(g.reason, "plane edge: plane not found");
}

// The centroid fallback puts the point back on the axis: the centroid of the visible surface of a standing
// cylinder, computed here by casting pixel-uniform rays in the horizontal plane exactly as a depth camera
// samples it, lands within a millimetre of the axis once pushed back.
TEST(PoseEstimator, SideFallbackPushesTheCentroidOntoTheAxis) {
  const double r = 0.04;
  const Eigen::Vector3d axis_xy(2.0, 0.1, 0.0);
  for (double D : {0.3, 0.5, 0.7, 1.2}) {
    const Eigen::Vector3d cam = axis_xy - Eigen::Vector3d(D, 0, 0) + Eigen::Vector3d(0, 0, 0.9);
    // Cast 640 columns of a 525 px camera facing +x; keep those that hit the circle; weight 1/depth (rows).
    double sw = 0, sx = 0, sy = 0;
    for (int u = 0; u < 640; ++u) {
      const double t = (u - 319.5) / 525.0;  // lateral slope: ray direction (1, t)
      const double dx = 1 / std::sqrt(1 + t * t), dy = t * dx;
      const double b = D * dx;  // ray from the camera, axis at (D, 0) relative to it
      const double disc = b * b - (D * D - r * r);
      if (disc < 0) continue;
      const double s = b - std::sqrt(disc);
      const double px = s * dx, py = s * dy;  // px is the depth along the optical axis
      const double w = 1 / px;
      sw += w;
      sx += w * px;
      sy += w * py;
    }
    ASSERT_GT(sw, 0);
    gf::WorldPoint c;
    c.valid = true;
    c.p = Eigen::Vector3d(cam.x() + sx / sw, cam.y() + sy / sw, 0.9);
    gf::PoseEstimatorInputs in;
    in.cls = cls(gf::BlobClass::Standing);
    in.plane_edge = feasible_edge();
    in.centroid = c;
    in.camera_position = cam;
    const gf::Grasp g = gf::estimate_grasp(in, {});
    ASSERT_EQ(g.mode, gf::Grasp::Side) << g.reason;
    EXPECT_EQ(g.point_source, "centroid");
    const double err = (Eigen::Vector2d(g.point.x(), g.point.y()) - axis_xy.head<2>()).norm();
    EXPECT_LT(err, 0.001) << "camera " << D << " m from the axis: centroid was " << (axis_xy.x() - c.p.x())
                          << " m off, pushed point " << err << " m off";
  }
}

TEST(PoseEstimator, SideFallbackWithoutCameraUsesTheFarLimitAgainstOutward) {
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Standing);
  in.cylinder = standing_cylinder();
  in.cylinder->axis = {1, 0, 0};  // a horizontal fit on a standing object: not used
  in.plane_edge = feasible_edge();
  gf::WorldPoint c;
  c.valid = true;
  c.p = {1.97, 0.1, 0.9};
  in.centroid = c;
  const gf::Grasp g = gf::estimate_grasp(in, {});
  ASSERT_EQ(g.mode, gf::Grasp::Side) << g.reason;
  EXPECT_EQ(g.point_source, "centroid");
  EXPECT_NEAR(g.point.x(), 1.97 + kPi * 0.04 / 4, 1e-12);
  EXPECT_NEAR(g.point.y(), 0.1, 1e-12);

  in.centroid.reset();
  const gf::Grasp none = gf::estimate_grasp(in, {});
  EXPECT_EQ(none.mode, gf::Grasp::None);
  EXPECT_NE(none.reason.find("no valid centroid"), std::string::npos) << none.reason;
}

// Seen from above, a standing cylinder shows its top cap (normals up) and a sliver of wall: the cap's mean
// is the axis; the height is half-way between the cap and the support.
TEST(PoseEstimator, SideGraspFromTheTopCap) {
  gf::Points cloud;
  const Eigen::Vector3d axis(2.0, 0.1, 0);
  for (int i = -8; i <= 8; ++i)
    for (int j = -8; j <= 8; ++j) {
      const Eigen::Vector2d d(i * 0.005, j * 0.005);
      if (d.norm() > 0.04) continue;
      cloud.xyz.emplace_back(axis.x() + d.x(), axis.y() + d.y(), 1.0);
      cloud.normals.emplace_back(0, 0, 1);
    }
  for (int k = 0; k < 200; ++k) {  // wall points on the side facing -x, all below the cap
    const double a = kPi * (0.75 + 0.5 * k / 200.0);
    cloud.xyz.emplace_back(axis.x() + 0.04 * std::cos(a), axis.y() + 0.04 * std::sin(a), 0.95 - 0.0005 * k);
    cloud.normals.emplace_back(std::cos(a), std::sin(a), 0);
  }
  gf::PoseEstimatorInputs in;
  in.cls = cls(gf::BlobClass::Standing);
  in.plane_edge = feasible_edge();  // support top at 0.8 m
  gf::Cylinder refused;
  refused.reason = "inlier share 0.21 < 0.5";
  in.cylinder = refused;
  in.object_cloud = &cloud;
  const gf::Grasp g = gf::estimate_grasp(in, {});
  ASSERT_EQ(g.mode, gf::Grasp::Side) << g.reason;
  EXPECT_EQ(g.point_source, "cap");
  EXPECT_NEAR(g.point.x(), 2.0, 1e-9);
  EXPECT_NEAR(g.point.y(), 0.1, 1e-9);
  EXPECT_NEAR(g.point.z(), 0.9, 1e-9);
  EXPECT_NEAR(g.approach.translation().z(), 0.9, 1e-9);
}

TEST(PoseEstimator, VisibleCentroidOffsetLimits) {
  // Far away: pixel-uniform samples of a half circle average to pi r / 4 from the centre.
  EXPECT_NEAR(gf::visible_centroid_offset_m(0.04, 1000), kPi * 0.04 / 4, 1e-6);
  EXPECT_EQ(gf::visible_centroid_offset_m(0.04, 0.03), 0);  // camera inside the cylinder: nothing to push
  // Nearer, less of the circle is seen but the near middle weighs more (1/depth): always between pi r/4 and
  // r.
  for (double D = 0.1; D < 3; D += 0.05) {
    const double o = gf::visible_centroid_offset_m(0.04, D);
    EXPECT_GT(o, kPi * 0.04 / 4 - 1e-9) << D;
    EXPECT_LT(o, 0.04) << D;
  }
}

}  // namespace
