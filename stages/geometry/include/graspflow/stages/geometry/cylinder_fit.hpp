// Cylinder fit to a cloud with normals: RANSAC on two-point-plus-normals hypotheses, then least squares.
//
// Normals must be oriented towards the camera (masked_cloud does so). Only the OUTER lateral surface
// facing the camera is a cylinder here: a point's normal must agree in sign with its outward radial
// direction. So the support under a lying cylinder (its floor normal points up, the radial direction near
// the contact line points down) and the inside of a mug are not lateral surface.
//
// Hypothesis from points p1, p2 with normals n1, n2: the axis direction is n1 x n2 (a cylinder's normals
// are all perpendicular to its axis); in the plane perpendicular to it the two normal lines meet at the axis
// point, behind both points, and the distances to it give the radius (both must agree within the distance
// threshold and lie in radius_range_m). A point is an inlier when its radial distance is within
// distance_threshold_m of the radius AND its normal is within normal_angle_deg of the outward radial
// direction. Hypotheses are scored (MSAC) on a fixed random sample of score_points points; RANSAC stops
// when `confidence` is reached.
//
// Refinement: Gauss-Newton on the radial residuals over axis point (2 DOF), direction (2 DOF) and radius.
// With axis_perpendicular_to = u (e.g. the floor normal for a lying cylinder) the direction keeps one DOF,
// the yaw about u: the solve is then the 1-D yaw search plus the 2-D circle fit in the plane perpendicular to
// the axis, done jointly. Between rounds the refinement set is re-selected with a gate that tightens to
// robust_sigma_k x the inliers' robust sigma (1.4826 MAD, never below min_distance_threshold_m), and without
// the points within end_trim_m of either end of the inlier extent along the axis: rims, lid edges and the
// blended normals there sit off the lateral surface and would pull the radius out. Four rounds; the first
// three only place the next gate, on a quarter of refine_points and to 1e-7 (m, rad); the last fits them
// all, to 1e-10.
//
// Outputs: axis (unit; mostly-vertical axes point up, others have yaw folded into (-90, 90]), radius, length
// = inlier extent along the axis (that of the run holding most inliers, runs parted by gaps: always over
// 4.5 x distance_threshold_m, never under 3 x; a stray inlier beyond a gap, such as a box edge crossing the
// surface above a lid, neither lengthens the can nor parts its lid from it), centre of that axis segment (the
// grasp point), inliers (at distance_threshold_m), inlier_ratio (lateral inliers plus lid points: inside the
// radius at either end, normals along the axis; over all points), arc_deg, rms. Shape tests come before the
// radius window, so a box or a ball is refused for what it is:
//   - flat faces: the inlier normals cover less than min_arc_deg around the axis (10-degree bins holding
//     >= 2% of the inliers: a box gives one per face, the visible half of a cylinder about 14), or the
//     normals turn around the axis less than min_normal_turn x as fast as the points do (the median over
//     10-degree bins of the slope of mean(normal angle - position angle): a cylinder's normals are radial,
//     rate 1; across a flat face the normal stays, rate 0; points spanning under 40 degrees: 0), or
//     (max_faces_ratio > 0) two faces meeting at an edge explain them with at most max_faces_ratio x the
//     cylinder's squared error, their normals 45 degrees apart or more: the best two-level step of the
//     normal angle over the position angle around the axis, against normal angle = position angle + a
//     constant (outer-wall inliers). A box's edge seen at a metre and more, rounded by the depth normals'
//     step, turns as a cylinder's would in the median, but in two plateaus about 90 degrees apart; the two
//     halves of a can's arc lie half the arc apart, and the step explains its normals worse (ratio > 1).
//     On seeds 8801-8840 of MixedRedTabletops: 52 false cylinders -> 20, no can lost;
//   - sphere: a sphere of 0.7-1.4 x the cylinder's radius (same two-point-plus-normals RANSAC, 64
//     hypotheses) explains at least sphere_ratio x as many of the scored points as the cylinder does (on a
//     cylinder a sphere holds only a band around one circle; on a ball the cylinder holds only that band)
//     and the inlier normals tilt along the axis at least half as fast as on a sphere of the cylinder's
//     radius (r x the slope of n.a over the axial position: 1 on a ball, 0 on a cylinder; a short band of
//     a can, e.g. the red half of a label, is as well explained by a sphere but its normals do not tilt),
//     or a fifth as fast where the sphere explains 1.2 x sphere_ratio x as many (a ball part-hidden by a
//     can tilts 0.2-0.5; a can's label band at most 0.25, explained at most 1.05 x by a sphere). A fit
//     that holds with its band shorter than a sphere can be told from (2 sqrt(2 x 1.4 r x
//     distance_threshold_m): the longest band a sphere of 1.4 r holds), a sphere explaining it as well and
//     its normals tilting >= 0.2, is marked: sphere_band_m = that length, for depth_grow to check;
//   - curved along the axis (fruit: a spheroid, squashed like an apple or drawn out like a pepper, whose band
//     fits a cylinder while no sphere explains it): a surface of revolution about the fit's axis with the
//     profile rho(t)^2 = q0 + q1 t + q2 t^2, least squares from the cylinder's inliers and then on the points
//     it explains (radius within distance_threshold_m, normal within normal_angle_deg of the profile's),
//     three rounds over the whole region, explains at least profile_ratio x as many points as the cylinder
//     with its lids. On a can it finds nothing the straight wall misses and its lids are flat: at most 1.05 x
//     on the real soup cans of tests/data, 99 % of 895 simulated fits under 1.05 x (all under 1.15 but
//     refused ones); 90 simulated fruit scenes 39 -> 3 reported. 0 turns the test off;
//   - bowl: the radius changes along the axis by more than max_taper_m: the range, between the outer
//     slices used, of a quadratic r(t) through the median radial residual of 10 slices along the axis
//     (outer-wall inliers only, ends trimmed as for the refinement). A can's or a jar's wall is straight:
//     at most 1.8 mm over 500 fits of simulated cylinders with sensor noise (rims, lids, supports,
//     clutter) and 1.4 mm on the real ones in tests/data; the real YCB bowl's wall 4.5 mm. A cup's
//     straight sloping wall is not caught: a cylinder tilted by about its slope fits its visible half.
//     0 turns the test off;
//   - part of a larger object (run_on_ratio > 0): past both ends of the wall (2 x distance_threshold_m to
//     40 mm beyond them) the region holds at least 5 points within 30 mm of the wall's radius, and at least
//     run_on_ratio x the wall's inliers per 40 mm of axis: a drill's handle between its battery and its
//     housing. A can ends in its lids or where something hides it, and what it stands on or touches end-on
//     is at one end only: no simulated can of MixedRedTabletops (1,664 fits) has points past both ends;
//   - inlier share below min_inlier_ratio; radius outside radius_range_m.
// Each refusal is valid = false with the reason. Deterministic for a given seed.
//
// Faces taken out (max_faces > 0): a can against a box of its colour makes one region, and the fit takes
// the box's faces and is refused (flat faces, a low share, or a radius outside the window: a fit through
// the can and the box together, 137 mm in CansTouchingRedBoxes). After such a refusal, up to max_faces planes
// are taken out of the cloud (fit_plane from one-point-and-normal hypotheses, inlier normals within
// face_normal_angle_deg). A plane counts as a face only when its normals do not turn across it: the
// tangent strip of a cylinder turns by about 2 sin(angle), a face by noise; below sin(angle) it is a face.
// The points within the distance threshold whose normals lie within twice that angle go with it, and what
// remains is fitted once, with every test above; when the first fit was refused for its share alone (it
// passed the shape tests: the can, outnumbered by the box) and the refit is refused, the first fit's model
// is refined and tested again on what remains, and taken if it holds. That second fit is refused too when it
// lies behind every face taken out and within half a radius of tangent to two of them (axis not across them:
// a box's rounded edge or corner, which a cylinder fits from inside the box), or when it is shorter than its
// radius. The first refusal's reason stays first, the second's follows ("; with 2 flat faces taken out:
// ..."). On simulated cans touching red boxes (test_graphs_cylinders): 132/168 found instead of 65.
#pragma once

#include <cstdint>
#include <utility>

#include <Eigen/Core>

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct CylinderConfig {
  int max_iterations = 500;
  double distance_threshold_m = 0.008;
  double normal_angle_deg = 25;
  std::pair<double, double> radius_range_m{0.02, 0.10};
  double min_inlier_ratio = 0.5;  // inliers / points below this: not a cylinder
  double min_arc_deg = 60;        // inlier normals must cover this arc around the axis (a box's faces do not)
  int min_points = 30;
  Eigen::Vector3d axis_perpendicular_to = Eigen::Vector3d::Zero();  // zero = no constraint
  std::uint64_t seed = 1;
  int score_points = 400;    // hypotheses are scored on this many sampled points
  int refine_points = 2000;  // least squares on at most this many inliers (evenly sampled)
  double confidence = 0.999;
  double robust_sigma_k = 3;                // refinement gate: k x robust sigma of the radial residuals
  double min_distance_threshold_m = 0.002;  // ... never tighter than this
  double end_trim_m = 0.01;                 // refinement skips points this close to either end (rims, lids)
  double sphere_ratio = 1.0;     // a sphere explaining >= this x the cylinder's share of points: a sphere
  double min_normal_turn = 0.5;  // normals turning slower than this x their positions: flat faces
  double max_faces_ratio = 0;    // > 0: two faces explaining the normals with <= this x the error: a box
  double max_taper_m = 0.003;    // the radius changing more than this along the axis: a bowl
  double profile_ratio = 1.15;   // a curved profile explaining >= this x the cylinder's points: fruit
  double max_wall_tilt = 0;      // > 0: normals tilting along the axis, away from its ends: fruit, a bowl
  double run_on_ratio = 0;       // > 0: the region running on past both ends of the wall: part of an object
  int max_faces = 0;             // > 0: after a flat-face, share or radius refusal, take out this many faces
  double face_normal_angle_deg = 15;  // ... planes whose inliers' normals lie within this of the plane's
};

// Throws std::invalid_argument when the cloud has no normals (normals.size() != xyz.size()).
Cylinder fit_cylinder(const Points& cloud, const CylinderConfig& cfg = {});

// The second cylinder of a region whose first fit holds: two cans side by side make one region of their
// colour, and the first fit takes one of them. The points that fit leaves (outside its solid, inflated by
// 1.5 x distance_threshold_m around and 2 x at the lids) are fitted as fit_cylinder does, when they number
// at least min_points and min_share of the region (a duplicate of the first is accept_cylinders' to drop).
// Refused with a reason otherwise ("no second cylinder: ..."). Throws as fit_cylinder does.
Cylinder fit_second_cylinder(const Points& cloud, const Cylinder& first, const CylinderConfig& cfg = {},
                             double min_share = 0.2);

// Up to two cylinders in one region: fit_cylinder, then fit_second_cylinder when the first holds. When the
// first is refused for its inlier share alone (two cans side by side may each hold less than
// min_inlier_ratio), what it leaves is fitted too; if that holds, and what it leaves in turn holds (the
// first, fitted again on its own points: a box's corner beside a can is then flat faces), and the two
// together explain min_inlier_ratio of the region, both are returned. When that does not hold either (and
// max_faces > 0), the faces are sought again among the points the refused first fit does not explain, and
// what they leave is fitted: the search for faces ends at the first plane whose normals turn, and that may
// be the cylinder's own tangent strip while a box's second and third faces are each smaller than it (a mug
// behind a red brick). This comes last because a standing can's lid is a face too; when it is refused as
// well, the first's reason goes on with what it left ("; faces sought off that fit: ..."). When the first
// is refused for flat faces and the fit of what its faces left for its share alone, the same pair is
// sought in what the faces left (two cans of one height standing together: the search took both lids out
// as one face), each of the two tested as that fit is (not a box's rounded edge, not shorter than its
// radius). The second is valid = false with the reason when there is none.
std::pair<Cylinder, Cylinder> fit_cylinders_in_region(const Points& cloud, const CylinderConfig& cfg = {},
                                                      double min_second_share = 0.2);

// yaw of an axis, atan2(y, x) in degrees folded into (-90, 90] (an axis has no sign).
double axis_yaw_deg(const Eigen::Vector3d& axis);

}  // namespace gf::geometry
