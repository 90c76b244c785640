// support_cut (stages/geometry/support_cut.hpp): the flat surfaces larger than any object go from a colour
// mask, what stands or lies on them stays. On simulated frames with Kinect noise (the simulator's object
// ids give each pixel's truth), from random views 0.9-1.5 m away:
// - red objects alone (cans, boxes, balls at least 5 cm apart on a grey floor) come back untouched;
// - on a red table or floor of a random reddish colour, the support's pixels go and the cans and the box
//   on it keep theirs;
// - bad input is refused with both sizes named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "graspflow/stages/geometry/pinhole.hpp"
#include "graspflow/stages/geometry/support_cut.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "graspflow/stages/vision/blob_detect.hpp"
#include "graspflow/stages/vision/hsv_threshold.hpp"
#include "red_objects.hpp"
#include "red_window.hpp"
#include "tabletop_view.hpp"

namespace {

// detect_red.json's front end: the red window, its blobs merged within 15 px.
struct Red {
  cv::Mat mask;
  gf::Blobs blobs;
};
Red red_of(const cv::Mat& rgb) {
  gf::vision::HsvConfig hc;
  hc.hue = {170, 10};
  hc.saturation = {120, 255};
  hc.value = {50, 255};
  Red r;
  r.mask = gf::vision::HsvThreshold(hc).apply(rgb);
  gf::vision::BlobConfig bc;
  bc.max_blobs = 64;
  r.blobs = gf::vision::blob_detect(r.mask, bc);
  return r;
}

// The footprint radius of an object (a circle around it on the floor).
double reach(const gf::sim::Object& o) {
  if (o.shape == gf::sim::Shape::Box) return 0.5 * std::hypot(o.size.x(), o.size.y());
  if (o.shape == gf::sim::Shape::Cylinder && !o.standing) return std::hypot(o.length / 2, o.radius);
  return o.radius;
}

// Places `o` in the square of half-size `half` around the origin, at least 5 cm from every object placed.
bool place(gf::sim::Object& o, std::vector<gf::sim::Object>& placed, double half, double top,
           std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  for (int tries = 0; tries < 200; ++tries) {
    const Eigen::Vector2d p(U(rng) * (half - reach(o)), U(rng) * (half - reach(o)));
    bool clear = true;
    for (const auto& q : placed) clear &= (q.position.head<2>() - p).norm() > reach(q) + reach(o) + 0.05;
    if (!clear) continue;
    o.position = {p.x(), p.y(), o.position.z() + top};
    placed.push_back(o);
    return true;
  }
  return false;
}

int count(const cv::Mat& ids, const cv::Mat& mask, int32_t id) {
  int n = 0;
  for (int v = 0; v < ids.rows; ++v)
    for (int u = 0; u < ids.cols; ++u) n += ids.at<int32_t>(v, u) == id && mask.at<uchar>(v, u);
  return n;
}

}  // namespace

// No blob is longer than max_object_m: the mask comes back as it went in, pixel for pixel.
TEST(SupportCut, RedObjectsAloneAreUntouched) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  int frames = 0, pixels = 0;
  for (int i = 0; i < 40; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    const int n = 1 + int(4 * U(rng)) % 4;
    for (int k = 0; k < n; ++k) {
      const double s = U(rng);
      const auto shape = s < 0.5   ? gf::sim::Shape::Cylinder
                         : s < 0.8 ? gf::sim::Shape::Box
                                   : gf::sim::Shape::Sphere;
      gf::sim::Object o = gf::test::random_red_object(std::string("o").append(std::to_string(k)), shape, rng);
      place(o, w.objects, 0.3, 0, rng);
    }
    gf::sim::Simulator sim(w, 100 + unsigned(i));
    const gf::sim::Frame f = sim.render(gf::test::random_tabletop_view(rng, {0, 0, 0.05}), 1'000'000'000);
    const Red red = red_of(f.rgb);
    if (red.blobs.items.empty()) continue;
    const gf::geometry::SupportCut cut =
        gf::geometry::support_cut(red.mask, red.blobs, f.depth, sim.camera());
    EXPECT_EQ(cv::countNonZero(cut.mask != red.mask), 0) << "scene " << i;
    EXPECT_TRUE(cut.planes.empty()) << "scene " << i;
    ++frames;
    pixels += cv::countNonZero(red.mask);
  }
  EXPECT_GE(frames, 36);
  std::printf("%d frames, %d red pixels, none cut\n", frames, pixels);
}

// A table (or the floor) of a reddish colour inside the red window, with one or two cans standing or lying
// and sometimes a red box on it: one red region. The support's pixels go, the objects' stay.
TEST(SupportCut, ASupportGoesAndWhatStandsOnItStays) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> U(0, 1);
  double worst_support = 1, worst_object = 1, worst_height = 0;
  int scenes = 0;
  for (int i = 0; i < 40; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    const gf::sim::Color shade = gf::test::random_red_window_color(rng);
    const bool table = i % 2 == 0;
    double top = 0, half = 0.3;
    if (table) {
      gf::sim::Shelf s;
      s.size = {0.6 + 0.6 * U(rng), 0.6 + 0.4 * U(rng), 0.35 + 0.45 * U(rng)};
      s.center = {0, 0, s.size.z() / 2};
      s.color = shade;
      w.shelves.push_back(s);
      top = s.size.z();
      half = std::min(s.size.x(), s.size.y()) / 2 - 0.06;
    } else {
      w.floor.color = shade;
    }
    const int cans = 1 + (U(rng) < 0.5);
    for (int k = 0; k < cans; ++k) {
      gf::sim::Object can = gf::test::random_red_object(std::string("can").append(std::to_string(k)),
                                                        gf::sim::Shape::Cylinder, rng);
      place(can, w.objects, half, top, rng);
    }
    if (U(rng) < 0.5) {
      gf::sim::Object box = gf::test::random_red_object("box", gf::sim::Shape::Box, rng);
      place(box, w.objects, half, top, rng);
    }
    gf::sim::Simulator sim(w, 200 + unsigned(i));
    const gf::sim::Frame f =
        sim.render(gf::test::random_tabletop_view(rng, {0, 0, top + 0.05}), 1'000'000'000);
    const Red red = red_of(f.rgb);
    const gf::geometry::SupportCut cut =
        gf::geometry::support_cut(red.mask, red.blobs, f.depth, sim.camera());
    const int32_t support = table ? gf::sim::shelf_id(0) : gf::sim::kFloorId;
    const int s_before = count(f.object_ids, red.mask, support),
              s_after = count(f.object_ids, cut.mask, support);
    ASSERT_GT(s_before, 20000) << "scene " << i << ": the support fills most of the view";
    const double gone = 1 - double(s_after) / s_before;
    worst_support = std::min(worst_support, gone);
    EXPECT_GE(gone, 0.99) << "scene " << i << ": " << s_after << " of " << s_before << " support pixels left";
    EXPECT_FALSE(cut.planes.empty());
    for (std::size_t k = 0; k < w.objects.size(); ++k) {
      const int before = count(f.object_ids, red.mask, int32_t(k));
      if (before < 200) continue;  // hidden or off the image
      const double kept = double(count(f.object_ids, cut.mask, int32_t(k))) / before;
      worst_object = std::min(worst_object, kept);
      // What an object loses is the band where it meets the support: within the distance threshold of
      // the support's plane (1 cm here), where the normal's step reaches the support and mixes the two.
      const gf::Camera& cam = sim.camera();
      double highest = 0;
      for (int v = 0; v < f.depth.rows; ++v)
        for (int u = 0; u < f.depth.cols; ++u) {
          const float z = f.depth.at<float>(v, u);
          if (f.object_ids.at<int32_t>(v, u) != int32_t(k) || !red.mask.at<uchar>(v, u) ||
              cut.mask.at<uchar>(v, u) || !std::isfinite(z))
            continue;
          const Eigen::Vector3d p = f.T_world_camera * gf::geometry::pixel_to_camera(u, v, z, cam);
          highest = std::max(highest, p.z() - top);
        }
      worst_height = std::max(worst_height, highest);
      EXPECT_LE(highest, 0.015) << "scene " << i << ": " << w.objects[k].id << " lost a pixel " << highest
                                << " m above the support";
      EXPECT_GE(kept, 0.75) << "scene " << i << ": " << w.objects[k].id << " keeps " << kept << " of "
                            << before << " px";
    }
    ++scenes;
  }
  std::printf(
      "%d scenes: at least %.4f of each support's pixels cut; at least %.3f of each object's kept, none lost "
      "higher than %.1f mm above the support\n",
      scenes, worst_support, worst_object, 1000 * worst_height);
}

// Two red boxes as high as a red can is wide, the can lying between them along the row, its lids touching
// both: one red region longer than max_object_m, and the two box tops and the can's top strip lie in one
// plane and touch in the image. Found in MixedRedTabletops (seed 8802, scene 5): box tops and cans at their
// height were cut as a support, and two cans with them. The can's strip (4-6 cm wide) joins the tops
// through a neck narrower than min_support_width_m, so no wide part of the plane spans more than an object:
// nothing is cut. (Where the neck is short, a can across a narrow gap between the boxes, the opening's
// discs reach across it and the three tops are one wide part, as a small table would be: the rule does not
// claim that case.) With the width test off (min_support_width_m 0, the rule before) the scenes are cut.
TEST(SupportCut, BoxTopsJoinedByACanAtTheirHeightAreNoSupport) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(0, 1);
  int scenes = 0, cut_before = 0;
  for (int i = 0; i < 12; ++i) {
    gf::sim::World w;
    w.camera.depth_jitter_ms = 0;
    const double r = 0.027 + 0.013 * U(rng), yaw = 360 * U(rng), c = std::cos(yaw * M_PI / 180),
                 s = std::sin(yaw * M_PI / 180);
    const double a = 0.10 + 0.04 * U(rng), b = 0.10 + 0.04 * U(rng), depth = 0.10 + 0.04 * U(rng),
                 len = 0.08 + 0.04 * U(rng);
    auto at = [&](double x) { return Eigen::Vector3d(c * x, s * x, 0); };
    gf::sim::Object box_a, can, box_b;
    box_a.id = "box_a", box_a.shape = gf::sim::Shape::Box, box_a.size = {a, depth, 2 * r};
    box_a.position = at(-len / 2 - 0.001 - a / 2) + Eigen::Vector3d(0, 0, r), box_a.yaw_deg = yaw;
    can.id = "can", can.shape = gf::sim::Shape::Cylinder, can.radius = r, can.length = len;
    can.position = {0, 0, r}, can.yaw_deg = yaw;
    box_b = box_a, box_b.id = "box_b", box_b.size = {b, depth, 2 * r};
    box_b.position = at(len / 2 + 0.001 + b / 2) + Eigen::Vector3d(0, 0, r);
    w.objects = {box_a, can, box_b};
    gf::sim::Simulator sim(w, 300 + unsigned(i));
    const gf::sim::Frame f = sim.render(gf::test::random_tabletop_view(rng, {0, 0, 0.05}), 1'000'000'000);
    const Red red = red_of(f.rgb);
    const gf::geometry::SupportCut cut =
        gf::geometry::support_cut(red.mask, red.blobs, f.depth, sim.camera());
    EXPECT_TRUE(cut.planes.empty()) << "scene " << i << ": " << cut.planes.size() << " supports, the first "
                                    << (cut.planes.empty() ? 0 : cut.planes[0].span_m) << " m";
    for (std::size_t k = 0; k < w.objects.size(); ++k) {
      const int before = count(f.object_ids, red.mask, int32_t(k));
      if (before < 200) continue;
      EXPECT_EQ(count(f.object_ids, cut.mask, int32_t(k)), before)
          << "scene " << i << ": " << w.objects[k].id;
    }
    gf::geometry::SupportCutConfig old;
    old.min_support_width_m = 0;
    cut_before += !gf::geometry::support_cut(red.mask, red.blobs, f.depth, sim.camera(), old).planes.empty();
    ++scenes;
  }
  EXPECT_GE(cut_before, 3) << "the scenes no longer hold what the width test is for";
  std::printf("%d scenes of box tops joined by a can: none cut (%d cut without the width test)\n", scenes,
              cut_before);
}

TEST(SupportCut, RefusesAMaskAndDepthOfDifferentSizes) {
  const cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0)), depth(240, 320, CV_32FC1, cv::Scalar(1.0f));
  try {
    gf::geometry::support_cut(mask, gf::Blobs{}, depth, gf::Camera{});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "support_cut: the mask (640x480) and the depth (320x240) differ in size");
  }
}
