// select and accept_cylinders (stages/vision/select.hpp): each policy's winner, why each other candidate
// lost, fits that bar a candidate, duplicates, bad input.
#include <gtest/gtest.h>

#include <stdexcept>

#include "graspflow/stages/vision/select.hpp"

using namespace gf;
using namespace gf::vision;

namespace {

Blob blob(double u, double v, double area) {
  Blob b;
  b.center = {u, v};
  b.area_px = area;
  return b;
}

Blobs three() {
  Blobs b;
  b.image_size = {640, 480};
  b.items = {blob(40, 50, 3000), blob(330, 250, 1200), blob(500, 400, 800)};  // largest first
  return b;
}

Cylinder fit(double r, double ratio, double arc, bool valid = true) {
  Cylinder c;
  c.valid = valid;
  c.radius_m = r;
  c.inlier_ratio = ratio;
  c.arc_deg = arc;
  c.axis = Eigen::Vector3d::UnitZ();
  if (!valid) c.reason = "inlier normals cover 30 deg around the axis < min_arc_deg 60: flat faces";
  return c;
}

}  // namespace

TEST(Select, Largest) {
  const Selection s = select_candidate(three(), {}, {});
  EXPECT_EQ(s.index, 0);
  ASSERT_EQ(s.rejected.items.size(), 2u);
  EXPECT_EQ(s.rejected.policy, "largest");
  EXPECT_EQ(s.rejected.items[0].index, 1);
  EXPECT_EQ(s.rejected.items[0].reason, "area 1200 px < 3000 px of candidate 0");
}

TEST(Select, NearestCenterUsesThePrincipalPointOrTheImageCentre) {
  SelectConfig cfg;
  cfg.policy = SelectPolicy::NearestCenter;
  const Selection s = select_candidate(three(), {}, cfg);  // image centre (319.5, 239.5)
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.rejected.items[0].index, 0);
  EXPECT_NE(s.rejected.items[0].reason.find("from the image centre >"), std::string::npos);
  const cv::Point2d pp(480, 380);
  EXPECT_EQ(select_candidate(three(), {}, cfg, &pp).index, 2);
  Blobs unknown = three();
  unknown.image_size = {};
  EXPECT_THROW(select_candidate(unknown, {}, cfg), std::invalid_argument);
}

// best_fit: the fit closest to a cylinder of the expected radius wins; a refused fit never does, whatever
// the policy, and its reason is passed on.
// With a target and one 3-D point per blob, nearest_center compares the points with the target: the
// blob whose point is nearest wins whatever the projections, a blob without a point is barred with its
// reason, and without any point (or without a target) the image rule holds.
TEST(Select, NearestCenterInThreeDimensionsWithATarget) {
  SelectConfig cfg;
  cfg.policy = SelectPolicy::NearestCenter;
  const Blobs b = three();  // blob 1 sits at the image centre
  const Eigen::Vector3d target(1.0, 0.0, 0.9);
  std::vector<CandidatePoint> pts{{true, {1.02, 0.01, 0.9}, ""},
                                  {true, {1.25, 0.05, 0.9}, ""},
                                  {false, {}, "too few depth points: 3 < min_points 20"}};
  const cv::Point2d pp(320, 240);
  Selection s = select_candidate(b, {}, cfg, &pp, &pts, &target);
  EXPECT_EQ(s.index, 0);
  ASSERT_EQ(s.rejected.items.size(), 2u);
  EXPECT_NE(s.rejected.items[0].reason.find("m from the target >"), std::string::npos)
      << s.rejected.items[0].reason;
  EXPECT_NE(s.rejected.items[1].reason.find("no 3-D point to compare with the target: too few depth"),
            std::string::npos)
      << s.rejected.items[1].reason;
  // No point at all, or no target: the blob nearest the principal point.
  for (auto& q : pts) q.valid = false;
  EXPECT_EQ(select_candidate(b, {}, cfg, &pp, &pts, &target).index, 1);
  EXPECT_EQ(select_candidate(b, {}, cfg, &pp, nullptr, &target).index, 1);
  pts.resize(2);
  EXPECT_THROW(select_candidate(b, {}, cfg, &pp, &pts, &target), std::invalid_argument);
}

TEST(Select, BestFitAndRefusedFits) {
  const Cylinder a = fit(0.09, 0.9, 160), b = fit(0.041, 0.8, 150), c = fit(0.04, 0.9, 20, false);
  const std::vector<CandidateFit> fits{{&a, ""}, {&b, ""}, {&c, ""}};
  SelectConfig cfg;
  cfg.policy = SelectPolicy::BestFit;
  const Selection s = select_candidate(three(), fits, cfg);
  EXPECT_EQ(s.index, 1);
  EXPECT_NEAR(s.score, 0.8 * std::exp(-0.5 * 0.01), 1e-9);
  ASSERT_EQ(s.rejected.items.size(), 2u);
  EXPECT_NE(s.rejected.items[0].reason.find("fit score"), std::string::npos) << s.rejected.items[0].reason;
  EXPECT_NE(s.rejected.items[0].reason.find("radius 0.0900 m"), std::string::npos);
  EXPECT_EQ(s.rejected.items[1].reason, "fit refused: " + c.reason);
  // largest among the candidates with a valid fit
  cfg.policy = SelectPolicy::Largest;
  const std::vector<CandidateFit> failed{{nullptr, "masked_cloud threw: boom"}, {&b, ""}, {&a, ""}};
  const Selection l = select_candidate(three(), failed, cfg);
  EXPECT_EQ(l.index, 1);
  EXPECT_EQ(l.rejected.items[0].reason, "no fit: masked_cloud threw: boom");
  // best_fit without fits, or a fit count that does not match, is a usage error
  cfg.policy = SelectPolicy::BestFit;
  EXPECT_THROW(select_candidate(three(), {}, cfg), std::invalid_argument);
  EXPECT_THROW(select_candidate(three(), {{&a, ""}}, cfg), std::invalid_argument);
}

TEST(Select, NoCandidate) {
  Blobs none;
  none.reason = "empty mask";
  const Selection s = select_candidate(none, {}, {});
  EXPECT_EQ(s.index, -1);
  EXPECT_EQ(s.reason, "no candidate (empty mask)");
  const Cylinder c = fit(0.04, 0.9, 20, false);
  Blobs one = three();
  one.items.resize(1);
  const Selection t = select_candidate(one, {{&c, ""}}, {});
  EXPECT_EQ(t.index, -1);
  EXPECT_EQ(t.reason, "no candidate is eligible (1 refused)");
  ASSERT_EQ(t.rejected.items.size(), 1u);
  EXPECT_EQ(t.rejected.items[0].reason, "fit refused: " + c.reason);
  EXPECT_THROW(parse_select_policy("biggest"), std::invalid_argument);
  EXPECT_EQ(parse_select_policy("nearest_center"), SelectPolicy::NearestCenter);
}

// accept_cylinders: valid fits are kept in candidate order; verdicts and refusals give the reasons; one
// cylinder split into two blobs is reported once (the candidate with more inliers).
TEST(AcceptCylinders, KeepsValidRefusesOthersAndDuplicates) {
  Cylinder a = fit(0.033, 0.9, 160), b = fit(0.034, 0.8, 150), c = fit(0.04, 0.9, 20, false);
  a.center = {0, 0, 0.1};
  a.inliers = 500;
  b.center = {0.003, 0, 0.2};  // same axis line (z through the origin, 3 mm off), 1 mm more radius
  b.inliers = 300;
  Blobs four = three();
  four.items.push_back(blob(600, 20, 500));
  Cylinder d = fit(0.033, 0.9, 160);
  d.center = {0.2, 0, 0.1};  // parallel, 20 cm away: another can
  d.inliers = 100;
  const std::vector<CandidateFit> fits{{&a, ""}, {&b, ""}, {&c, ""}, {&d, ""}};
  const Acceptance x = accept_cylinders(four, fits, {});
  EXPECT_EQ(x.accepted, (std::vector<int>{0, 3}));
  ASSERT_EQ(x.rejected.items.size(), 2u);
  EXPECT_EQ(x.rejected.items[0].reason, "the same cylinder as candidate 0 (which has more inliers)");
  EXPECT_EQ(x.rejected.items[1].reason, c.reason);
  Verdict cut{false, "blob touches the top border (margin 2 px)"}, ok{true, ""};
  const Acceptance y =
      accept_cylinders(four, fits, {{&cut, ""}, {&ok, ""}, {&ok, ""}, {nullptr, "verify threw"}});
  EXPECT_EQ(y.accepted, (std::vector<int>{1}));
  ASSERT_EQ(y.rejected.items.size(), 3u);
  EXPECT_EQ(y.rejected.items[0].reason, cut.reason);
  EXPECT_EQ(y.rejected.items[2].reason, "no verdict: verify threw");
  // refuse_on_verdict off: a cylinder cut by the border is still reported; the verdict prefixes refusals.
  AcceptConfig keep;
  keep.refuse_on_verdict = false;
  const Acceptance z = accept_cylinders(four, fits, {{&cut, ""}, {&ok, ""}, {&cut, ""}, {&ok, ""}}, keep);
  EXPECT_EQ(z.accepted, (std::vector<int>{0, 3}));
  ASSERT_EQ(z.rejected.items.size(), 2u);
  EXPECT_EQ(z.rejected.items[1].reason, cut.reason + "; " + c.reason);
  EXPECT_THROW(accept_cylinders(four, {{&a, ""}}, {}), std::invalid_argument);
}

// Second fits (two cans in one region): a valid one is accepted after the first fits as candidate n + i,
// under its blob's verdict; a duplicate of an accepted fit and a refused one are dropped without a
// rejection of their own.
TEST(AcceptCylinders, SecondFitsOfARegion) {
  Cylinder a = fit(0.033, 0.9, 160), other = fit(0.03, 0.8, 150), dup = fit(0.033, 0.9, 160);
  Cylinder refused = fit(0.03, 0.2, 20, false), c = fit(0.04, 0.9, 160);
  a.center = {0, 0, 0.1};
  a.inliers = 500;
  other.center = {0.07, 0, 0.1};  // beside it
  dup.center = {0.002, 0, 0.1};
  dup.inliers = 100;
  c.center = {0.4, 0, 0.1};
  const Blobs b = three();
  const std::vector<CandidateFit> fits{{&a, ""}, {&c, ""}, {nullptr, "masked_cloud threw"}};
  const Acceptance x = accept_cylinders(b, fits, {}, {}, {{&other, ""}, {&dup, ""}, {&refused, ""}});
  EXPECT_EQ(x.accepted, (std::vector<int>{0, 1, 3}));  // a, c, then blob 0's second
  ASSERT_EQ(x.rejected.items.size(), 1u);              // only blob 2's own fit
  EXPECT_EQ(x.rejected.items[0].reason, "no fit: masked_cloud threw");
  Verdict cut{false, "blob touches the top border (margin 2 px)"}, ok{true, ""};
  const Acceptance y = accept_cylinders(b, fits, {{&cut, ""}, {&ok, ""}, {&ok, ""}}, {},
                                        {{&other, ""}, {&dup, ""}, {&refused, ""}});
  // Blob 0's verdict refuses its second fit too; blob 1's second (dup) no longer duplicates an accepted fit.
  EXPECT_EQ(y.accepted, (std::vector<int>{1, 4}));
  EXPECT_THROW(accept_cylinders(b, fits, {}, {}, {{&other, ""}}), std::invalid_argument);
}
