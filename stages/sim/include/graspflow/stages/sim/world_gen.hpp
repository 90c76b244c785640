// Random worlds (issue 8): rooms a grasping drone might meet, generated as a pure function of (seed, index),
// so trial k gets the same world whichever process, job or shard makes it.
//
//   gf::sim::World w = gf::sim::generate_world(/*seed=*/1, /*index=*/17);
//   std::vector<std::string> bad = gf::sim::world_problems(w);   // empty: valid
//   write_file(path, gf::sim::world_json(w).dump(2));            // load_world(path) gives w back
//
// What a world holds (the ranges are WorldGenRanges below; the defaults are the issue's):
//   - a room: a scan area of 2.8-4.2 m x 2.4-3.6 m around the drone's start at the origin (kept clear of
//     furniture and objects for 0.8 m), a scan altitude 0.8 m above the highest support (at least 1.8 m);
//   - 0-3 pieces of furniture, solid boxes of any yaw (30 % aligned with the room): tables (0.5-1.6 m,
//     0.4-0.8 m high), shelves (0.6-1.6 m long, 0.3-0.6 m deep, 0.7-1.3 m high), stands (0.3-0.5 m,
//     0.4-1.3 m high); some in pairs side by side with a gap of 0.3-1.0 m (narrower than the drone's
//     0.7 m body or not); at least 0.3 m between pieces that are not a pair;
//   - 0-4 red cylinders (8 cm x 20 cm) lying on the floor at any yaw, 30 % of them (when there is
//     furniture) 0.3-0.6 m from the nearest furniture (centre to its nearest side), the others farther;
//   - 0-3 red cylinders standing on furniture, half within d_max (0.15 m) of the top's nearest edge
//     (centre 0.05-0.14 m from it), half beyond it (0.16 m up to the top's half width); the band of
//     +-1 cm around d_max is left out, there the truth is the sensor's coin flip (the side protocol
//     measures that band);
//   - sometimes (30 %) a red cylinder standing on the floor (no edge: not graspable);
//   - 0-3 distractors: red boxes, red spheres, cylinders of other colours (blue, green, yellow, white,
//     grey, orange), on the floor or on furniture;
//   - light intensity 0.6-1.2, ambient 0.25-0.45, a direction up to 27 deg off vertical; floor colours
//     that are not red (greys, beige, wood, blue-grey, green-grey; hue >= 20 deg from red or saturation
//     < 0.4); Kinect depth noise; depth delay 0-30 ms, jitter 0-5 ms (uniform or gaussian).
// Object ids name what the object is for ("lying_0", "near_1", "edge_0", "middle_1", "floor_standing_0",
// "red_box_0", "red_sphere_0", "blue_cylinder_0"): for a reader of a failure, never for the mission.
// No two things intersect (10 cm between objects, 5 cm between an object and furniture it is not on),
// everything lies inside the scan area, every object rests on the floor or on a top face. Sizes are rounded
// to 1 mm, positions to 0.1 mm, angles to 0.01 deg, so that a written file is short.
// The random numbers come from SplitMix64 with explicit uniform mappings (no std distributions, whose
// output differs between standard libraries), so the worlds are the same on every platform.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "graspflow/stages/sim/world.hpp"

namespace gf::sim {

struct WorldGenRanges {
  double room_x_m[2] = {2.8, 4.2}, room_y_m[2] = {2.4, 3.6};
  double start_clear_m = 0.8;  // nothing within this of the start (x, y)
  int furniture[2] = {0, 3};
  double pair_probability = 0.35;  // a second piece beside the first, the same yaw
  double pair_gap_m[2] = {0.3, 1.0};
  double furniture_gap_m = 0.3;  // between pieces that are not a pair
  double size_m[2] = {0.3, 1.6}, height_m[2] = {0.4, 1.3};
  int lying[2] = {0, 4};
  double near_furniture_m[2] = {0.3, 0.6};
  int standing_on_support[2] = {0, 3};
  double d_max_m = 0.15, d_max_band_m = 0.01;
  double floor_standing_probability = 0.3;
  int distractors[2] = {0, 3};
  double light_intensity[2] = {0.6, 1.2};
  double depth_delay_ms[2] = {0, 30}, depth_jitter_ms[2] = {0, 5};
  double object_gap_m = 0.10, furniture_clear_m = 0.05;
};

// The world of trial `index` of the campaign `seed` (file = "generated: seed S, world I").
World generate_world(uint64_t seed, int index, const WorldGenRanges& ranges = {});

// Everything that makes a world unfit for a campaign, one line each (empty: valid): two things that
// intersect (oriented bounding boxes, in 3D), something outside the scan area or within the start's clear
// zone, an object that rests on nothing, a scan altitude not above the furniture.
std::vector<std::string> world_problems(const World& w, const WorldGenRanges& ranges = {});

// Horizontal distance from a point to the nearest side of any piece of furniture (0 inside one; a large
// number when there is none): the x axis of the campaign's "grasp rate against distance" plot.
double distance_to_furniture(const World& w, const Eigen::Vector3d& p);

// Distance between two boxes that are rotated about z only (centre, half extents, yaw), 0 when they touch or
// intersect: the clearance of a body box from a piece of furniture.
double yawed_box_distance(const Eigen::Vector3d& ca, const Eigen::Vector3d& ha, double yaw_a_deg,
                          const Eigen::Vector3d& cb, const Eigen::Vector3d& hb, double yaw_b_deg);

// The yawed box that bounds an object (its centre is the object's position): half extents, and its yaw in
// `yaw_deg`.
Eigen::Vector3d object_half_extents(const Object& o, double* yaw_deg);

}  // namespace gf::sim
