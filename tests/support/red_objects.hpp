// Red objects of random size for the stage tests that render tabletop scenes: a can, a box, a ball or a
// fruit in red (RGB 170-220, 15-35, 15-35), yawed at random, resting on the floor (z = 0) at the origin.
#pragma once

#include <random>
#include <string>

#include "graspflow/stages/sim/world.hpp"

namespace gf::test {

// Height of the centre of `o` resting on the floor.
inline double rest_height(const gf::sim::Object& o) {
  switch (o.shape) {
    case gf::sim::Shape::Box:
      return o.size.z() / 2;
    case gf::sim::Shape::Cylinder:
    case gf::sim::Shape::Ellipsoid:
      return o.standing ? o.length / 2 : o.radius;
    default:
      return o.radius;
  }
}

// Radius 20-45 mm; a cylinder's length `length_lo` to `length_hi`, a fruit's (ellipsoid) 1.4-3.6 radii;
// standing one time in two; box sides 4-14 cm. Draws, in order: colour (3), yaw, radius, length, standing,
// box sides (3).
inline gf::sim::Object random_red_object(const std::string& id, gf::sim::Shape shape, std::mt19937& rng,
                                         double length_lo = 0.08, double length_hi = 0.16) {
  std::uniform_real_distribution<double> U(0, 1);
  gf::sim::Object o;
  o.id = id;
  o.shape = shape;
  o.color = {int(170 + 50 * U(rng)), int(15 + 20 * U(rng)), int(15 + 20 * U(rng))};
  o.yaw_deg = 360 * U(rng);
  o.radius = 0.02 + 0.025 * U(rng);
  const double l = U(rng);
  o.length = shape == gf::sim::Shape::Ellipsoid ? o.radius * (1.4 + 2.2 * l)
                                                : length_lo + (length_hi - length_lo) * l;
  o.standing = U(rng) < 0.5;
  o.size = {0.04 + 0.1 * U(rng), 0.04 + 0.1 * U(rng), 0.04 + 0.1 * U(rng)};
  o.position.z() = rest_height(o);
  return o;
}

}  // namespace gf::test
