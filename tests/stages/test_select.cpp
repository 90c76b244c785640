// select and accept_cylinders (stages/vision/select.hpp): each policy's winner, why each other candidate
// lost, fits that bar a candidate, duplicates, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/vision/contour_tools.hpp"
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

// The outline of a filled region drawn by `draw` into a 640 x 480 image.
template <class Draw>
std::vector<cv::Point> outline_of(Draw draw) {
  cv::Mat m = cv::Mat::zeros(480, 640, CV_8UC1);
  draw(m);
  return outer_contour(m);
}

// A whole ellipse of semi-axes a, b (px) at angle `deg`, centred at `c` (sub-pixel: cv::ellipse's shift).
std::vector<cv::Point> ellipse_outline(cv::Point2d c, double a, double b, double deg) {
  return outline_of([&](cv::Mat& m) {
    constexpr int kShift = 4, kOne = 1 << kShift;
    cv::ellipse(m, cv::Point(int(c.x * kOne), int(c.y * kOne)), cv::Size(int(a * kOne), int(b * kOne)), deg,
                0, 360, 255, cv::FILLED, cv::LINE_8, kShift);
  });
}

// A cylinder of radius r and length len (px) seen at `tilt_deg` from its axis (orthographic): the convex
// hull of its two end ellipses (semi-axes r and r cos(tilt)), whose centres lie len sin(tilt) apart along
// the ellipses' minor axis; the image axis at `deg`.
std::vector<cv::Point> cylinder_outline(cv::Point2d c, double r, double len, double tilt_deg, double deg) {
  const double t = tilt_deg * CV_PI / 180, th = deg * CV_PI / 180;
  const cv::Point2d major(std::cos(th), std::sin(th)), minor(-std::sin(th), std::cos(th));
  std::vector<cv::Point> pts;
  for (int end : {-1, 1})
    for (int k = 0; k < 720; ++k) {
      const double phi = 2 * CV_PI * k / 720;
      const cv::Point2d q = c + end * 0.5 * len * std::sin(t) * minor + r * std::cos(phi) * major +
                            r * std::cos(t) * std::sin(phi) * minor;
      pts.push_back(cv::Point(int(std::lround(q.x * 16)), int(std::lround(q.y * 16))));
    }
  std::vector<cv::Point> hull;
  cv::convexHull(pts, hull);
  return outline_of([&](cv::Mat& m) { cv::fillConvexPoly(m, hull, 255, cv::LINE_8, 4); });
}

}  // namespace

// ellipse_rms_px over generated outlines: whole ellipses (semi-axes 8-60 px, aspect 0.3-1, 150 px or
// more, any angle, sub-pixel centre), 95 % within find_cylinders' max_ellipse_rms_px (0.33 px), the rest
// within 0.4 (the thinnest and smallest, where the pixel grid weighs most); cylinders seen 25 deg or more
// from their axis (radius 12-60 px, so 400 px or more; length 1-6 radii: a tuna tin to a tall can), every
// one 0.04 px or more beyond it. Measured: ellipses 95 % 0.30, max 0.36; cylinders min 0.39 (a squat tin
// seen 26 deg from its axis, 0.42 radii of wall showing), 5 % 1.2.
TEST(EllipseRms, EllipsesFitCylinderOutlinesDoNot) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<double> ell, cyl;
  for (int i = 0; i < 2000; ++i) {
    const cv::Point2d c(320 + U(rng), 240 + U(rng));
    const double a = 8 + 52 * U(rng), b = std::max(48 / a, a * (0.3 + 0.7 * U(rng)));
    ell.push_back(ellipse_rms_px(ellipse_outline(c, a, b, 180 * U(rng))));
    const double r = 12 + 48 * U(rng), len = r * (1 + 5 * U(rng)), tilt = 25 + 65 * U(rng);
    cyl.push_back(ellipse_rms_px(cylinder_outline(c, r, len, tilt, 180 * U(rng))));
  }
  std::sort(ell.begin(), ell.end());
  std::sort(cyl.begin(), cyl.end());
  const double ell95 = ell[ell.size() * 95 / 100], cyl5 = cyl[cyl.size() * 5 / 100];
  std::printf("ellipses: 95 %% %.3f px, max %.3f; cylinders: min %.3f px, 5 %% %.3f\n", ell95, ell.back(),
              cyl.front(), cyl5);
  constexpr double kThreshold = 0.33;
  EXPECT_LT(ell95, kThreshold);
  EXPECT_LT(ell.back(), 0.4);
  EXPECT_GE(cyl.front(), kThreshold + 0.04);
  EXPECT_TRUE(std::isinf(ellipse_rms_px({{1, 1}, {2, 2}, {3, 3}})));
}

// accept_cylinders with max_ellipse_rms_px: a valid fit on a blob whose outline is a whole ellipse is
// refused with the measured figure; on a cylinder's outline, and with the test off, it is kept.
TEST(AcceptCylinders, AFitOnAnEllipticOutlineIsABallOrAFruit) {
  Blobs b = three();
  b.items.resize(2);
  b.items[0].contour = ellipse_outline({300.3, 200.6}, 30, 22, 35);
  b.items[1].contour = cylinder_outline({100.2, 300.4}, 20, 60, 60, 80);
  Cylinder f = fit(0.03, 0.9, 120), g = fit(0.03, 0.9, 120);
  f.center = {0, 0, 0};
  g.center = {0.5, 0, 0};
  const std::vector<CandidateFit> fits{{&f, ""}, {&g, ""}};
  AcceptConfig cfg;
  cfg.max_ellipse_rms_px = 0.33;
  const Acceptance x = accept_cylinders(b, fits, {}, cfg);
  EXPECT_EQ(x.accepted, (std::vector<int>{1}));
  ASSERT_EQ(x.rejected.items.size(), 1u);
  EXPECT_EQ(x.rejected.items[0].index, 0);
  const double e = ellipse_rms_px(b.items[0].contour);
  char want[220];
  std::snprintf(want, sizeof want,
                "its outline is an ellipse within %.2f px rms <= max_ellipse_rms_px 0.33 (a cylinder's has "
                "straight sides): a ball or a fruit seen whole, not a cylinder",
                e);
  EXPECT_EQ(x.rejected.items[0].reason, want);
  EXPECT_EQ(accept_cylinders(b, fits, {}).accepted, (std::vector<int>{0, 1}));  // off by default
}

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
