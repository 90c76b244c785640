// The occupancy map built from simulated depth frames: over generated rooms (a shelf of random size, yaw
// and place), with perfect and noisy pose estimates, the shelf is blocked inside, its top occupied, the
// floor and the open space above it free, what was never seen below the scan layer blocked, and a bad
// frame is a clear error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "graspflow/mission/occupancy_map.hpp"
#include "graspflow/stages/sim/simulator.hpp"
#include "test_map_env.hpp"

using namespace gf::mission;
using test_support::room_config;
using test_support::scan_world;
using test_support::shelf;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

// Signed distance of p from a shelf's box in the horizontal plane (< 0 inside the footprint).
double footprint_distance(const gf::sim::Shelf& s, const Eigen::Vector3d& p) {
  Eigen::Vector2d d = p.head<2>() - s.center.head<2>();
  const double c = std::cos(s.yaw_deg * kDeg), sn = std::sin(s.yaw_deg * kDeg);
  Eigen::Vector2d l(c * d.x() + sn * d.y(), -sn * d.x() + c * d.y());
  Eigen::Vector2d e = l.cwiseAbs() - s.size.head<2>() / 2;
  return e.maxCoeff() < 0 ? e.maxCoeff() : e.cwiseMax(0.0).norm();
}

struct Tally {
  int inside = 0, inside_blocked = 0, top = 0, top_occupied = 0, open = 0, open_free = 0;
};

Tally measure(const gf::sim::World& w, const OccupancyMap& map, uint64_t seed) {
  const auto& s = w.shelves.front();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-0.4, 2.4), uy(-1.2, 1.2), u01(0, 1);
  Tally t;
  for (int i = 0; i < 12000; ++i) {
    Eigen::Vector3d p(ux(rng), uy(rng), 0);
    const double d = footprint_distance(s, p);
    const double top = s.center.z() + s.size.z() / 2;
    if (d < -0.08) {  // well inside the footprint: inside the box, and on its top face
      p.z() = 0.1 + u01(rng) * (top - 0.18);
      ++t.inside;
      t.inside_blocked += map.blocked(p);
      // The hits on the top face land in the voxel of the top height, or the one below it.
      ++t.top;
      p.z() = top + 0.02;
      bool occ = map.cell(p) == OccupancyMap::Cell::Occupied;
      p.z() = top - 0.02;
      t.top_occupied += occ || map.cell(p) == OccupancyMap::Cell::Occupied;
    } else if (d > 0.15) {  // open floor: from just above the floor to the scan layer
      p.z() = 0.1 + u01(rng) * 1.1;
      ++t.open;
      t.open_free += !map.blocked(p);
    }
  }
  return t;
}

gf::sim::World random_room(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  gf::sim::World w;
  const double h = 0.4 + 0.8 * u(rng);
  w.shelves.push_back(shelf({0.8 + 0.4 * u(rng), -0.2 + 0.4 * u(rng), h / 2},
                            {0.3 + 0.6 * u(rng), 0.3 + 0.9 * u(rng), h}, 180 * u(rng)));
  return w;
}

void expect_room(bool noisy) {
  std::mt19937_64 rng(noisy ? 11 : 7);
  for (int k = 0; k < 6; ++k) {
    gf::sim::World w = random_room(rng);
    OccupancyMap map(room_config());
    scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4, noisy ? 0.01 : 0, noisy ? 0.5 : 0, 3 + k);
    Tally t = measure(w, map, 100 + k);
    SCOPED_TRACE(::testing::Message() << "room " << k << (noisy ? " noisy" : " perfect") << ": shelf at ("
                                      << w.shelves[0].center.transpose() << ") size ("
                                      << w.shelves[0].size.transpose() << ") yaw " << w.shelves[0].yaw_deg);
    ASSERT_GT(t.inside, 100);
    ASSERT_GT(t.open, 1000);
    EXPECT_EQ(t.inside_blocked, t.inside);  // every point of the shelf's inside
    EXPECT_GE(t.top_occupied, 0.97 * t.top);
    EXPECT_GE(t.open_free, 0.97 * t.open) << t.open_free << "/" << t.open << " open points free";
    // The floor is in the octree (occupied) but not an obstacle; what was never seen is blocked below the
    // scan layer and free above it.
    const Eigen::Vector3d floor(-0.3, -1.1, 0.02);
    EXPECT_EQ(map.cell(floor), OccupancyMap::Cell::Occupied);
    EXPECT_FALSE(map.blocked(floor));
    EXPECT_TRUE(map.blocked({3.8, 0, 0.6}));
    EXPECT_FALSE(map.blocked({3.8, 0, 1.5}));
    EXPECT_TRUE(map.blocked({20, 20, 0.6}));
  }
}

TEST(OccupancyMap, ShelfOccupiedFloorFreePerfectPose) {
  expect_room(false);
}

TEST(OccupancyMap, ShelfOccupiedFloorFreeNoisyPose) {
  expect_room(true);
}

// One frame from 2 m over an empty floor, with the octree's rays 16 px apart (6.4 cm on the floor: more
// than a voxel): every column under the view is open below the scan layer, because the end point of every
// second pixel marks its column seen. With the end points as sparse as the rays, some columns stay
// unknown, hence blocked, in the middle of an empty floor.
TEST(OccupancyMap, EveryColumnInViewIsOpenThoughTheRaysAreSparse) {
  for (int column_step : {2, 16}) {
    gf::sim::World w;
    OccupancyMapConfig c = room_config();
    c.pixel_step = 16;
    c.column_step = column_step;
    OccupancyMap map(c);
    gf::sim::Simulator sim(w, 3);
    const gf::Camera cam = sim.camera();
    const Eigen::Isometry3d T = test_support::down_camera({1.0, 0.0, 2.0});
    map.insert_depth(sim.render(T, 33000000).depth, {cam.fx, cam.fy, cam.cx, cam.cy}, T);
    // The view's footprint on the floor is about 2.4 x 1.8 m; test its inner 1.6 x 1.2 m.
    int n = 0, open = 0;
    for (double x = 0.2; x <= 1.8; x += 0.013)
      for (double y = -0.6; y <= 0.6; y += 0.017) {
        ++n;
        open += !map.blocked({x, y, 0.3});
      }
    SCOPED_TRACE(::testing::Message() << "column_step " << column_step);
    if (column_step == 2)
      EXPECT_EQ(open, n);
    else
      EXPECT_LT(open, n);  // the failure this guards against
  }
}

// A blocked voxel says why, in words a person can check against the room.
TEST(OccupancyMap, WhyAVoxelIsBlocked) {
  gf::sim::World w;
  w.shelves.push_back(shelf({1.0, 0, 0.4}, {0.6, 1.0, 0.8}));
  OccupancyMap map(room_config());
  scan_world(w, map, 0.2, 1.8, -0.4, 0.4, 1.6, 0.4);
  EXPECT_TRUE(map.why_blocked({1.0, 0.0, 0.82}) == "seen occupied" ||
              map.why_blocked({1.0, 0.0, 0.78}) == "seen occupied");
  EXPECT_EQ(map.why_blocked({1.0, 0.0, 0.4}).substr(0, 33), "unknown, under something seen at ");
  EXPECT_EQ(map.why_blocked({3.8, 1.8, 0.4}), "unknown, its column never seen");
  EXPECT_EQ(map.why_blocked({30, 0, 0.4}), "outside the map, below the scan layer");
}

// Under a surface seen from above (the inside of a box, its shadow) nothing is assumed free, even right
// beside the edge; the box check finds it.
TEST(OccupancyMap, BoxCheckAgainstAShelf) {
  gf::sim::World w;
  w.shelves.push_back(shelf({1.0, 0, 0.4}, {0.6, 1.0, 0.8}));
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4);
  const Eigen::Vector3d h(0.35, 0.35, 0.08);
  OrientedBox b{{0.3, 0, 0.5}, Eigen::Matrix3d::Identity(), h};
  // The box ends 0.05 m before the shelf's face (x = 0.7): free; 0.1 m further in: blocked.
  b.c.x() = 0.7 - 0.05 - 0.35;
  EXPECT_FALSE(map.box_blocked(b));
  EXPECT_NEAR(map.box_clearance(b, 0.3), 0.05, map.resolution());
  b.c.x() += 0.1;
  Eigen::Vector3d where;
  EXPECT_TRUE(map.box_blocked(b, 0, &where));
  EXPECT_GT(where.x(), 0.65);
  EXPECT_DOUBLE_EQ(map.box_clearance(b, 0.3), 0.0);
  // Above the shelf top the same box is free.
  b.c.z() = 0.8 + 0.08 + 0.1;
  EXPECT_FALSE(map.box_blocked(b));
  // Excused: the voxels inside the excuse's zone are ignored while the box is no nearer to them than its
  // start; a box that moves further in is blocked by them.
  b.c.z() = 0.5;
  const OrientedBox zone{{1.0, 0, 0.4}, Eigen::Matrix3d::Identity(), {0.5, 0.7, 0.6}};
  const Excuse excuse{zone, b};
  EXPECT_FALSE(map.box_blocked(b, 0, nullptr, &excuse));
  OrientedBox out = b, in = b;
  out.c.x() -= 0.02;
  in.c.x() += 0.02;
  EXPECT_FALSE(map.box_blocked(out, 0, nullptr, &excuse));
  EXPECT_TRUE(map.box_blocked(in, 0, nullptr, &excuse));
}

// A surface counts where it was seen, not at the face of the voxel it fell in: a shelf face 2 cm inside
// a voxel ([0.70, 0.75) in x) is 2 cm from a box ending at the voxel's face, and a box ending 1 cm before
// the surface is free, 1 cm into it blocked; the same at 30 deg of yaw. With whole voxels the 1 cm gap
// would be blocked (and its clearance 0), and any box within a voxel of a surface refused.
TEST(OccupancyMap, ASurfaceCountsWhereItWasSeenNotAtItsVoxel) {
  gf::sim::World w;
  w.shelves.push_back(shelf({1.02, 0, 0.4}, {0.6, 1.0, 0.8}));  // face at x = 0.72
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4);
  const Eigen::Vector3d h(0.35, 0.2, 0.08);
  OrientedBox b{{0.72 - 0.35 - 0.02, 0, 0.5}, Eigen::Matrix3d::Identity(), h};
  EXPECT_FALSE(map.box_blocked(b));
  EXPECT_NEAR(map.box_clearance(b, 0.3), 0.02, 0.008);
  b.c.x() = 0.72 - 0.35 - 0.01;
  EXPECT_FALSE(map.box_blocked(b));
  b.c.x() = 0.72 - 0.35 + 0.01;
  EXPECT_TRUE(map.box_blocked(b));
  EXPECT_DOUBLE_EQ(map.box_clearance(b, 0.3), 0.0);
  // Yawed 30 deg: the box's nearest corner reaches x = c + 0.35 cos 30 + 0.2 sin 30.
  b.R = Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double reach = 0.35 * std::cos(30 * kDeg) + 0.2 * std::sin(30 * kDeg);
  b.c.x() = 0.72 - reach - 0.012;
  EXPECT_FALSE(map.box_blocked(b));
  b.c.x() = 0.72 - reach + 0.012;
  EXPECT_TRUE(map.box_blocked(b));
}

// A face at an angle to the voxel grid counts where it was seen too. A column's points on such a face
// fill part of its square; the x and y extents of those points span a rectangle whose corner reaches out
// of the face by up to 0.7 voxels (3.5 cm at 45 deg), and a body beside a shelf at that angle was held
// 4 cm nearer to it than it was (a lying can beside a shelf refused at 0.04 m where the truth clears
// 0.08 m: seed 26001, world 48). The extents along the diagonals cut those corners off. At every yaw, a
// body parallel to the face at a gap of 4 or 8 cm is measured within 1.5 cm short of the gap, and never
// more than 0.5 cm beyond it; with the x and y extents alone (`diagonal_extents` off) it falls more than
// 2.5 cm short at 35-54 deg.
TEST(OccupancyMap, AnObliqueFaceCountsWhereItWasSeenNotAtItsVoxelsCorners) {
  for (double yaw_deg : {0.0, 10.0, 22.5, 35.0, 45.0, 54.0, 67.5, 80.0}) {
    gf::sim::World w;
    const Eigen::Vector3d sc(1.2, 0.05, 0.4);
    w.shelves.push_back(shelf(sc, {0.5, 0.9, 0.8}, yaw_deg));  // face at x = -0.25 in its frame
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d h(0.35, 0.35, 0.08);
    for (bool diagonals : {true, false}) {
      OccupancyMapConfig cfg = room_config();
      cfg.diagonal_extents = diagonals;
      OccupancyMap map(cfg);
      scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4);
      double worst = 0;  // the most the clearance falls short of the gap
      for (double gap : {0.04, 0.08})
        for (double along : {-0.2, 0.0, 0.2}) {
          SCOPED_TRACE(::testing::Message() << "yaw " << yaw_deg << " deg, gap " << gap << " m, " << along
                                            << " m along the face, diagonals " << diagonals);
          const OrientedBox b{sc + R * Eigen::Vector3d(-0.25 - gap - h.x(), along, 0.1), R, h};
          const double d = map.box_clearance(b, 0.3);
          worst = std::max(worst, gap - d);
          EXPECT_LE(d, gap + 0.005);
          if (diagonals) {
            EXPECT_GE(d, gap - 0.015);
          }
        }
      if (!diagonals && yaw_deg >= 35 && yaw_deg <= 54) {
        EXPECT_GT(worst, 0.025) << "yaw " << yaw_deg;
      }
    }
  }
  // The cut corners are the points' own: a shelf's corner at 45 deg, square to a body's face, is where it
  // is (the corner is at x = -0.7 / sqrt 2 of the centre, y = 0.2 / sqrt 2).
  gf::sim::World w;
  const Eigen::Vector3d sc(1.2, 0.05, 0.4);
  w.shelves.push_back(shelf(sc, {0.5, 0.9, 0.8}, 45));
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4);
  const Eigen::Vector3d corner = sc + Eigen::Vector3d(-0.7, 0.2, 0) / std::sqrt(2.0);
  for (double gap : {0.04, 0.08}) {
    const Eigen::Vector3d h(0.35, 0.35, 0.08);
    const OrientedBox b{{corner.x() - gap - h.x(), corner.y(), 0.5}, Eigen::Matrix3d::Identity(), h};
    const double d = map.box_clearance(b, 0.3);
    EXPECT_LE(d, gap + 0.005) << "gap " << gap;
    EXPECT_GE(d, gap - 0.015) << "gap " << gap;
  }
}

// A face seen head-on from 100 frames, one of them inserted with its pose 3 cm off towards the camera:
// that frame's hits (1 % of the column's) do not move the face, so a box 2 cm before it is free and 2 cm
// clear (to the 1 cm bin the face's points fall in); when 15 of 100 frames put it 3 cm nearer, it is there
// (the tail rule leaves out 2 % of the points on each side).
TEST(OccupancyMap, AFewFramesWithAPoseOffDoNotMoveASurface) {
  gf::sim::World w;
  w.shelves.push_back(shelf({1.045, 0, 0.4}, {0.6, 1.0, 0.8}));  // face at x = 0.745
  gf::sim::Simulator sim(w, 1);
  const gf::Camera cam = sim.camera();
  const PinholeIntrinsics k{cam.fx, cam.fy, cam.cx, cam.cy};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // at (0, 0, 0.4), looking along +x
  T.linear().col(0) = -Eigen::Vector3d::UnitY();
  T.linear().col(1) = -Eigen::Vector3d::UnitZ();
  T.linear().col(2) = Eigen::Vector3d::UnitX();
  T.translation() = Eigen::Vector3d(0, 0, 0.4);
  const gf::sim::Frame f = sim.render(T, 0);
  Eigen::Isometry3d off = T;
  off.translation().x() -= 0.03;
  const OrientedBox b{{0.725 - 0.2, 0, 0.4}, Eigen::Matrix3d::Identity(), {0.2, 0.2, 0.08}};
  for (int outliers : {1, 15}) {
    SCOPED_TRACE(outliers);
    OccupancyMap map(room_config());
    for (int i = 0; i < 100; ++i) map.insert_depth(f.depth, k, i < outliers ? off : T);
    if (outliers == 1) {
      EXPECT_FALSE(map.box_blocked(b));
      EXPECT_NEAR(map.box_clearance(b, 0.3), 0.02, 0.006);
    } else {
      EXPECT_TRUE(map.box_blocked(b)) << "clearance " << map.box_clearance(b, 0.3);
    }
  }
}

// The same in height: a table top 2 cm into a voxel ([0.70, 0.75) in z) is where it was seen, so a box
// 1 cm above it is free and 2 cm above it 2 cm clear; with whole voxels it would be blocked up to 0.75 (a
// body hovering 0.11 m above a can standing on the floor was refused for 0.06 m).
TEST(OccupancyMap, ATopCountsWhereItWasSeenNotAtItsVoxel) {
  gf::sim::World w;
  w.shelves.push_back(shelf({1.0, 0, 0.36}, {0.6, 1.0, 0.72}));  // top at z = 0.72
  OccupancyMap map(room_config());
  scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4);
  const Eigen::Vector3d h(0.2, 0.2, 0.08);
  OrientedBox b{{1.0, 0, 0.72 + 0.08 + 0.02}, Eigen::Matrix3d::Identity(), h};
  EXPECT_FALSE(map.box_blocked(b));
  EXPECT_NEAR(map.box_clearance(b, 0.3), 0.02, 0.008);
  b.c.z() = 0.72 + 0.08 + 0.01;
  EXPECT_FALSE(map.box_blocked(b));
  b.c.z() = 0.72 + 0.08 - 0.01;
  EXPECT_TRUE(map.box_blocked(b));
}

// A clearance is a distance: the body grown by a ball, not a box grown along its axes, whose corners
// reach sqrt(2) x the clearance out (0.14 m for 0.10 m: a post 0.12 m off the body's corner refused a
// grasp pose that the truth shows 0.12 m clear). Level and yawed 30 deg, a post seen by the survey
// 0.12 m from the corner along the diagonal is clear at 0.10 and blocked at 0.15; the clearance measured
// is the same distance, and a rolled body (upright, as in horizontal mode) is measured the same way.
TEST(OccupancyMap, AClearanceIsADistanceNotAGrownBox) {
  for (double yaw_deg : {0.0, 30.0}) {
    SCOPED_TRACE(yaw_deg);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d h(0.35, 0.35, 0.08), c(0.2, 0.0, 0.5);
    // The body's corner towards +x +y, and the diagonal out of it; the post's near corner on it.
    const Eigen::Vector3d corner = c + R * Eigen::Vector3d(h.x(), h.y(), 0);
    const Eigen::Vector3d diag = (R * Eigen::Vector3d(1, 1, 0)).normalized();
    const double gap = 0.12, half = 0.05;
    // A 0.1 m square post, axis-aligned, whose corner nearest the body lies on the diagonal.
    const Eigen::Vector3d near = corner + gap * diag;
    const Eigen::Vector3d sgn(diag.x() > 0 ? 1 : -1, diag.y() > 0 ? 1 : -1, 0);
    gf::sim::World w;
    w.shelves.push_back(shelf({near.x() + sgn.x() * half, near.y() + sgn.y() * half, 0.45}, {0.1, 0.1, 0.9}));
    OccupancyMap map(room_config());
    scan_world(w, map, -0.4, 2.4, -1.2, 1.2, 1.6, 0.4);
    const OrientedBox b{c, R, h};
    EXPECT_FALSE(map.box_blocked(b, 0.10)) << "clearance " << map.box_clearance(b, 0.3);
    EXPECT_TRUE(map.box_blocked(b, 0.15));
    EXPECT_NEAR(map.box_clearance(b, 0.3), gap, 0.015);
    // Upright (rolled 90 deg about the body's x, as in horizontal mode): 0.16 m deep towards the post's
    // side, so farther from it, and measured and checked alike.
    const Eigen::Matrix3d Rr = R * Eigen::AngleAxisd(90 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const OrientedBox up{c, Rr, h};
    const double d_up = map.box_clearance(up, 0.6);
    EXPECT_GT(d_up, gap);  // the upright box is narrower towards the post
    EXPECT_FALSE(map.box_blocked(up, d_up - 0.01));
    EXPECT_TRUE(map.box_blocked(up, d_up + 0.01));
  }
}

TEST(OccupancyMap, BadFrameIsAClearError) {
  OccupancyMap map(room_config());
  try {
    map.insert_depth(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)), {}, Eigen::Isometry3d::Identity());
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CV_32FC1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("4x4"), std::string::npos) << e.what();
  }
  OccupancyMapConfig c = room_config();
  c.resolution_m = 0;
  EXPECT_THROW(OccupancyMap{c}, std::invalid_argument);
}

}  // namespace
