// The side-grasp branch: SIDE_EDGE, SIDE_APPROACH, SIDE_CLIMB, SIDE_ROLL, SIDE_FACE, SIDE_DESCEND, SIDE_PLAN.
#include "mission_impl.hpp"

#include <algorithm>
#include <vector>

#include "graspflow/stages/grasp/pose_estimator.hpp"

namespace gf::mission {
using namespace detail;

namespace {

// The centre of a standing object's top cap in one view's cloud: the points whose normal is within 25 deg
// of vertical and that lie within 1.5 cm below the cap's height (the 95th percentile of their heights);
// nullopt when fewer than 30 points are left.
std::optional<Eigen::Vector3d> cap_centre(const Points* cloud) {
  if (!cloud) return std::nullopt;
  std::vector<std::size_t> up;
  for (std::size_t i = 0; i < cloud->xyz.size() && i < cloud->normals.size(); ++i)
    if ((cloud->valid.empty() || cloud->valid[i]) && std::abs(cloud->normals[i].z()) > std::cos(25 * kDeg))
      up.push_back(i);
  if (up.size() < 30) return std::nullopt;
  std::vector<double> z;
  for (auto i : up) z.push_back(cloud->xyz[i].z());
  auto q = z.begin() + std::ptrdiff_t(0.95 * double(z.size() - 1));
  std::nth_element(z.begin(), q, z.end());
  const double top = *q;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (auto i : up)
    if (cloud->xyz[i].z() > top - 0.015) sum += cloud->xyz[i], ++n;
  if (n < 30) return std::nullopt;
  return sum / n;
}

}  // namespace

Mission::Impl::Step Mission::Impl::side_edge() {
  View v = perceive(per.side(), &target);
  // (the graph takes the blob nearest the projection of the object's estimated position, not the one
  // nearest the image centre: after the outward shift a neighbour may be nearer the centre)
  const auto* e = output<PlaneEdge>(v.out, "plane_edge");
  const auto* g = output<gf::Grasp>(v.out, "grasp");
  const auto* cen = output<WorldPoint>(v.out, "centroid");
  if (cen && cen->valid) {
    // The blob chosen must still be the object being processed (inside its track's gate): a neighbour
    // hiding it, or the object gone from view, is refused.
    if (track_gate_margin(cen->p, v) < 0)
      return refuse(
          fmt("the object in view at %s is not track %d (%.2f m from its %s): another object beside it",
              vec3(cen->p).c_str(), cur_track, (cen->p - memory.track(cur_track).p).head<2>().norm(),
              vec3(memory.track(cur_track).p).c_str()));
    target = cen->p;
  }
  overlay(v, "side_edge",
          e && e->valid ? fmt("edge %.3f m, %s", e->distance_m, e->feasible ? "feasible" : "too far")
                        : "edge: " + (e ? e->reason : std::string("none")));
  if (!e || !e->valid)
    return retry(State::SideEdge, "no shelf edge: " + (e ? e->reason : std::string("none")));
  // From straight above, a standing object's silhouette can overhang a shelf edge it stands close to,
  // and the edge then bends round it. Look again once from a pose shifted outwards (past the object,
  // towards the edge just found), from where the edge is in view beside the object.
  if (!edge_refined && e->distance_m <= cfg.d_max_m + 0.05) {
    edge_refined = true;
    axis_from_above = cen && cen->valid ? std::optional<Eigen::Vector3d>(cen->p) : std::nullopt;
    Eigen::Vector3d out = e->outward;
    out.z() = 0;
    if (out.norm() > 1e-9) out.normalize();
    Eigen::Vector3d cam = target + out * cfg.edge_view_offset_m;
    cam.z() = target.z() + view_height;
    if (auto f = flight.fly_safe(flight.body_for_camera(cam, drone.setpoint().yaw, 0)); !f)
      return refuse("no safe pose to view the edge from outwards: " + f.reason);
    return {Outcome::Refine,
            fmt("edge %.3f m; look again from %.2f m outwards so the object does not hide the edge",
                e->distance_m, cfg.edge_view_offset_m)};
  }
  edge = *e;
  // The object-to-edge distance is relative within this one image: the edge and the object's axis both from
  // it, so the pose error of the view cancels. The axis is the centre of the top cap seen in this view (the
  // blob centre and the visible-surface centroid are pulled outwards by the wall seen from the side); when
  // the cap is not seen, the centroid from straight above (there it is the cap's).
  Eigen::Vector3d out = edge.outward;
  out.z() = 0;
  std::optional<Eigen::Vector3d> axis;
  if (edge_refined) axis = cap_centre(output<Points>(v.out, "cloud"));
  if (!axis) axis = axis_from_above;
  if (axis && out.norm() > 1e-9) {
    Eigen::Vector3d d = edge.edge_point - *axis;
    d.z() = 0;
    edge.distance_m = std::max(0.0, d.dot(out.normalized()));
    edge.feasible = edge.distance_m <= cfg.d_max_m;
  }
  cur.edge_distance_m = edge.distance_m;
  // Approach yaw error: against the true direction from the nearest edge to the object.
  if (cur.id != "?") {
    double truth = std::atan2(cur.approach_dir.y(), cur.approach_dir.x()) / kDeg;
    cur.yaw_err_deg = std::abs(std::remainder(e->approach_yaw_deg - truth, 360.0));
  }
  if (!edge.feasible) return refuse(fmt("edge distance %.3f m > d_max %.2f m", edge.distance_m, cfg.d_max_m));
  if (g && g->mode == gf::Grasp::Side) plan = *g;
  side_yaw = e->approach_yaw_deg * kDeg;
  return {Outcome::Next, fmt("edge %.3f m <= d_max %.2f m; approach pose %s, yaw %.1f deg", edge.distance_m,
                             cfg.d_max_m, vec3(e->approach.translation()).c_str(), e->approach_yaw_deg)};
}

// The side-approach body pose: camera at object height, `extra` + `side_raise` metres higher,
// `side_closer` metres nearer the object than the approach pose the edge gave and `side_lateral` metres
// to its left (yaw unchanged: still facing along the approach).
BodyPose Mission::Impl::side_pose(double roll, double extra) const {
  Eigen::Vector3d cam = edge.approach.translation();
  Eigen::Vector3d to = target - cam;
  to.z() = 0;
  if (to.norm() > 1e-6) {
    const Eigen::Vector3d u = to.normalized(), across(-u.y(), u.x(), 0);
    if (side_closer > 0 && to.norm() > side_closer) cam += side_closer * u;
    cam += side_lateral * across;
  }
  // Camera at the object's mid-height: halfway between the support and the top seen from above.
  cam.z() = 0.5 * (edge.support_height_m + target.z()) + extra + side_raise;
  BodyPose b = flight.body_for_camera(cam, side_yaw, roll);
  return b;
}

std::string upright_cylinder_cut(const Eigen::Isometry3d& T_world_camera, const gf::Camera& cam,
                                 const Eigen::Vector2d& axis_xy, double z_lo, double z_hi, double r,
                                 double margin) {
  const double mu = margin * cam.width, mv = margin * cam.height;
  for (double z : {z_lo, z_hi})
    for (int k = 0; k < 8; ++k) {
      const double t = k * kPi / 4;
      const char* rim = z == z_hi ? "top" : "bottom";
      const auto q = sim::project(cam, T_world_camera,
                                  {axis_xy.x() + r * std::cos(t), axis_xy.y() + r * std::sin(t), z});
      if (!q) return fmt("its %s rim lies behind the camera", rim);
      if (q->x < mu || q->x > cam.width - 1 - mu || q->y < mv || q->y > cam.height - 1 - mv)
        return fmt("its %s rim leaves the image at pixel (%.0f, %.0f)", rim, q->x, q->y);
    }
  return "";
}

// The object as the view from above left it: its axis through `target`, from the support up to the top seen
// from above, cfg.object_radius_m around it, with 5 % of the image to spare. From nearer than about 0.4 m,
// a view 0.1 m higher than the object's mid-height cuts a 0.2 m can at the image's bottom, and the forward
// view then refuses the blob the border cuts.
std::string Mission::Impl::forward_view_cut(const BodyPose& b) const {
  const std::string cut = upright_cylinder_cut(drone.camera_from(b), camera, target.head<2>(),
                                               edge.support_height_m, target.z(), cfg.object_radius_m, 0.05);
  return cut.empty() ? "" : "the forward view would cut the object: " + cut;
}

// The climb height above object height: cfg.side_climb_m; where the map holds the approach pose there blocked
// for the flat body, the rolled one or the body halfway through the roll (a taller shelf beside the approach
// pose reaches into the rolled body's 0.35 m up and down), the nearest height in 0.25 m steps up to 0.5 m
// above or below it that the map holds free for all three. Without the map, or where none is free,
// cfg.side_climb_m (the flight then refuses, saying why).
double Mission::Impl::climb_height() const {
  if (!cfg.flight.use_map) return cfg.side_climb_m;
  for (double d : {0.0, 0.25, -0.25, 0.5, -0.5}) {
    const double h = cfg.side_climb_m + d;
    if (flight.unsafe(side_pose(0, h)).empty() && flight.unsafe(side_pose(kPi / 4, h)).empty() &&
        flight.unsafe(side_pose(kPi / 2, h)).empty())
      return h;
  }
  return cfg.side_climb_m;
}

// The approach pose at object height, in tricopter mode; where the flat body does not fit there (between
// two shelves, beside a tall one) the approach pose at the climb height instead: the climb then hovers.
// With the map, the drone first looks from the scan altitude straight above the approach pose: the climb
// and the roll need the space around it, which the survey may not have covered (it lies up to the
// approach distance outside the scan area).
Mission::Impl::Step Mission::Impl::side_approach() {
  if (cfg.flight.use_map) {
    const Eigen::Vector3d a = side_pose(0, 0).p;
    if (flight.fly_safe(flight.body_for_camera({a.x(), a.y(), cruise_cam_z}, side_yaw, 0))) look();
  }
  climb_m = climb_height();
  const std::string low = flight.unsafe(side_pose(0, 0));
  if (low.empty()) {
    if (auto f = flight.fly_safe(side_pose(0, 0)); f)
      return {Outcome::Next, "at the approach pose, object height, tricopter mode"};
  }
  if (auto f = flight.fly_safe(side_pose(0, climb_m)); !f)
    return refuse("no safe side approach: " + (low.empty() ? f.reason : low + "; from above: " + f.reason));
  return {Outcome::Next, fmt("at the approach pose %.2f m above object height, tricopter mode (at object "
                             "height: %s)",
                             climb_m, low.empty() ? "no flight" : low.c_str())};
}
Mission::Impl::Step Mission::Impl::side_climb() {
  if (auto f = flight.fly_to(side_pose(0, climb_m)); !f) return refuse("no safe climb: " + f.reason);
  return {Outcome::Next, fmt("climbed %.2f m", climb_m)};
}
Mission::Impl::Step Mission::Impl::side_roll() {
  if (auto f = flight.fly_to(side_pose(kPi / 2, climb_m)); !f)
    return refuse("no safe roll into horizontal mode: " + f.reason);
  return {Outcome::Next, "rolled 90 deg: horizontal mode, camera looking forward"};
}
Mission::Impl::Step Mission::Impl::side_face() {
  if (auto f = flight.fly_to(side_pose(kPi / 2, climb_m)); !f)
    return refuse("no safe yaw to face the object: " + f.reason);
  return {Outcome::Next, fmt("facing the object, yaw %.1f deg", side_yaw / kDeg)};
}
// Down to object height at the approach distance; where that is blocked (a second shelf behind the drone,
// a table or a lying object beside it: the rolled body reaches 0.35 m up and down), the nearest free pose
// that still holds the object in the forward view: nearer the object in 0.1 m steps (up to
// cfg.side_closer_max_m), 0.1 m to either side, then 0.1 m higher (the object stays within the image's
// central region at these distances). Where all of those are blocked (a shelf or a table reaches under the
// approach pose or beside it, and the rolled body's 0.7 m span does not fit there), the descent goes on
// nearer, in 0.05 m steps, until the camera is cfg.side_view_min_m from the object (where it is at the grasp
// pose), and up to 0.2 m aside (at most a quarter of the distance): the forward camera first looks at the
// space ahead and below from the climb height, and at each distance the drone comes down as low as the map
// holds free and looks again (the downward scan cannot see under a shelf top or the floor in front of a
// shelf's face). Each pose is flown only where the map holds it free at the planner's clearance and the
// object lies whole in the forward image (forward_view_cut); after a refusal LEAVE climbs out from wherever
// the descent stopped.
Mission::Impl::Step Mission::Impl::side_descend() {
  std::string first;
  for (double raise : {0.0, 0.1})
    for (double closer = 0; closer <= cfg.side_closer_max_m + 1e-9; closer += 0.1)
      for (double lateral : {0.0, 0.1, -0.1}) {
        side_raise = raise, side_closer = closer, side_lateral = lateral;
        const bool moved = raise > 0 || closer > 0 || lateral != 0;
        if (cfg.flight.use_map && moved && !flight.unsafe(side_pose(kPi / 2, 0)).empty()) continue;
        if (const std::string cut = forward_view_cut(side_pose(kPi / 2, 0)); !cut.empty()) {
          if (first.empty()) first = cut;
          continue;
        }
        auto f = flight.fly_to(side_pose(kPi / 2, 0));
        if (f)
          return moved ? descended(closer, lateral, raise, first)
                       : Step{Outcome::Next, "descended to object height"};
        if (first.empty()) first = f.reason;
      }
  if (cfg.flight.use_map) return side_descend_nearer(first);
  side_raise = side_closer = side_lateral = 0;
  return refuse("no safe descent to the object: " + first);
}
Mission::Impl::Step Mission::Impl::descended(double closer, double lateral, double raise,
                                             const std::string& there) {
  return {Outcome::Next, fmt("descended to object height, %.1f m nearer, %.1f m aside and %.1f m higher than "
                             "the approach pose (there: %s)",
                             closer, lateral, raise, there.c_str())};
}
// SIDE_DESCEND where every pose near the approach pose is blocked: nearer than side_closer_max_m, down to
// the camera side_view_min_m from the object, looking forward on the way (see above). `first` says why the
// approach pose itself was not flown.
Mission::Impl::Step Mission::Impl::side_descend_nearer(const std::string& first) {
  Eigen::Vector3d to = target - edge.approach.translation();
  to.z() = 0;
  const double nearest = to.norm() - cfg.side_view_min_m;
  std::string nearest_why;  // why the nearest pose straight ahead is not flown
  double at_closer = 0;     // where the drone hovers (at the climb height or lower): this much nearer
  look();                   // the forward view from the climb height: the space ahead and below it
  for (double closer = 0; closer <= std::max(nearest, cfg.side_closer_max_m) + 1e-9; closer += 0.05) {
    for (double raise : {0.0, 0.1})
      for (double lateral : {0.0, 0.1, -0.1, 0.2, -0.2}) {
        // (the poses side_descend tried are not tried again)
        const bool tried = closer <= cfg.side_closer_max_m + 1e-9 && std::abs(lateral) < 0.15 &&
                           std::abs(std::remainder(closer, 0.1)) < 1e-6;
        // (aside by no more than a quarter of the distance: the object stays in the image's central region)
        if (tried || std::abs(lateral) > 0.25 * (to.norm() - closer)) continue;
        side_raise = raise, side_closer = closer, side_lateral = lateral;
        std::string u = forward_view_cut(side_pose(kPi / 2, 0));
        if (u.empty()) u = flight.unsafe(side_pose(kPi / 2, 0));
        if (raise == 0 && lateral == 0)
          nearest_why = fmt("%.2f m nearer: ", closer) + (u.empty() ? "no flight" : u);
        if (!u.empty()) continue;
        if (flight.fly_to(side_pose(kPi / 2, 0))) return descended(closer, lateral, raise, first);
      }
    // Not yet: at this distance, come down as low as the map holds free (0.25 m steps above object
    // height, else at the climb height) and look again from there.
    side_lateral = 0, side_closer = closer;
    for (double h = 0.25; h <= climb_m + 1e-9; h += 0.25) {
      side_raise = h;
      if (!flight.unsafe(side_pose(kPi / 2, 0)).empty() || !flight.fly_to(side_pose(kPi / 2, 0))) continue;
      at_closer = closer;
      look();
      break;
    }
  }
  // Back up to the climb height (where SIDE_FACE left the drone; else straight above where it is), from
  // where LEAVE climbs out.
  side_lateral = 0;
  side_closer = 0, side_raise = 0;
  if (at_closer > 0 && !flight.fly_to(side_pose(kPi / 2, climb_m))) {
    side_closer = at_closer;
    flight.fly_to(side_pose(kPi / 2, climb_m));
  }
  return refuse("no safe descent to the object: " + first +
                fmt("; down to a camera %.2f m from it, ", cfg.side_view_min_m) + nearest_why);
}

Mission::Impl::Step Mission::Impl::side_plan() {
  Fused f;
  // The last centroid seen, when it is the object's (inside its track's gate, nearer it than any other
  // track's): where a retry re-aims.
  Eigen::Vector3d aim = Eigen::Vector3d::Zero();
  bool have_aim = false;
  for (int i = 0; i < std::max(1, cfg.plan_frames); ++i) {
    if (i > 0) drone.hover(cfg.plan_frame_gap_s);
    View v = perceive(per.forward(), &target);
    const auto* cen = output<WorldPoint>(v.out, "centroid");
    const auto* cyl = output<Cylinder>(v.out, "cylinder");
    const auto* ver = output<Verdict>(v.out, "verdict");
    // The forward view cannot see the shelf top (grazing); the edge comes from the view from above.
    PoseEstimatorInputs in;
    in.cls.kind = BlobClass::Standing;
    in.plane_edge = edge;
    if (cen) in.centroid = *cen;
    if (cyl) in.cylinder = *cyl;
    if (ver) in.verdict = *ver;
    in.camera_position = v.T_est_camera.translation();
    gf::Grasp g = estimate_grasp(in, PoseEstimatorConfig{});
    if (i == 0) overlay(v, "side_plan", std::string("side plan: ") + to_string(g.mode) + " " + g.reason, &g);
    if (cen && cen->valid && track_gate_margin(cen->p, v) >= 0 && other_track_at(cen->p, v) < 0) {
      have_aim = true;
      aim = cen->p;
    }
    ++f.n;
    // The mission grasps only what the forward view fits as a cylinder: from above, a standing cylinder
    // and a ball are the same circle, and the estimator's cap or centroid fall-backs would plan on either.
    if (g.mode == gf::Grasp::Side && g.point_source != "cylinder") {
      g.mode = gf::Grasp::None;
      g.reason = "the forward view fits no cylinder (" +
                 (cyl ? (cyl->valid ? "radius " + fmt("%.3f m", cyl->radius_m) : cyl->reason)
                      : std::string("no fit")) +
                 "); the planner's " + g.point_source + " fall-back is not grasped";
    }
    // The cylinder fitted must be the object being processed (inside its track's gate): from the
    // approach side another object may stand in front of it or beside it.
    if (g.mode == gf::Grasp::Side) {
      if (const double m = track_gate_margin(g.point, v); m < 0) {
        g.mode = gf::Grasp::None;
        g.reason =
            fmt("the cylinder in view at %s is not track %d (%.2f m outside its gate): another object "
                "in front of it or beside it",
                vec3(g.point).c_str(), cur_track, -m);
      } else if (const int k = other_track_at(g.point, v); k >= 0) {
        g.mode = gf::Grasp::None;
        g.reason = other_track_reason(g.point, k, true);
      }
    }
    if (g.mode == gf::Grasp::Side)
      f.add(g);
    else if (f.refusal.empty())
      f.refusal = g.reason;
  }
  if (!f.accepted()) {
    if (have_aim) {
      // Re-aim at the centroid (when it is the object's: inside its track's gate): face it from the
      // approach distance.
      Eigen::Vector3d d = aim - drone.setpoint().p;
      side_yaw = std::atan2(d.y(), d.x());
      target = aim;
    }
    if (cur.retries >= cfg.max_retries)
      return refuse("no side grasp from the forward view: " + f.refusal +
                    fmt(" (after %d retries)", cur.retries));
    if (auto fl = flight.fly_to(side_pose(kPi / 2, 0)); !fl)
      return refuse("no side grasp from the forward view: " + f.refusal +
                    "; no safe pose to re-aim: " + fl.reason);
    ++cur.retries;  // only once the retry is flown: a refusal counts no retry (the table's argument)
    return {
        Outcome::Retry,
        "retry " + std::to_string(cur.retries) + "/" + std::to_string(cfg.max_retries) + ": " + f.refusal +
            (have_aim ? "; re-aimed at the centroid" : "; the aim kept (no centroid of the object in view)")};
  }
  plan = f.result();
  plan.yaw_deg = f.first.yaw_deg;  // the approach yaw, from the edge
  cur.decision = "side";
  cur.grasp_point = plan.point;
  cur.have_grasp = true;
  identify(plan.point);
  return {Outcome::Next, fmt("side grasp at %s (%s, %d/%d views)", vec3(plan.point).c_str(),
                             plan.point_source.c_str(), f.ok, f.n)};
}

}  // namespace gf::mission
