// The top-grasp branch: TOP_ALIGN, TOP_PLAN.
#include "mission_impl.hpp"

namespace gf::mission {
using namespace detail;

double Mission::Impl::nearest_equivalent_yaw(double yaw) const {
  const double now = drone.setpoint().yaw;
  return now + std::remainder(yaw - now, kPi);  // a gripper is symmetric: yaw and yaw + 180 are the same
}

Mission::Impl::Step Mission::Impl::top_align() {
  double yaw = nearest_equivalent_yaw(plan.yaw_deg * kDeg);
  if (auto f = fly_view(target, view_height, {yaw, yaw + kPi}); !f)
    return refuse("no safe pose to align the gripper: " + f.reason);
  yaw = drone.setpoint().yaw;
  return {Outcome::Next, fmt("gripper axis on the cylinder axis: yaw %.1f deg, camera above %s", yaw / kDeg,
                             vec3(target).c_str())};
}

Mission::Impl::Step Mission::Impl::top_plan() {
  Fused f;
  for (int i = 0; i < std::max(1, cfg.plan_frames); ++i) {
    if (i > 0) drone.hover(cfg.plan_frame_gap_s);
    View v = perceive(per.top());
    const auto* g = output<gf::Grasp>(v.out, "grasp");
    const auto* ver = output<Verdict>(v.out, "verdict");
    const auto* cyl = output<Cylinder>(v.out, "cylinder");
    if (i == 0)
      overlay(v, "top_plan",
              g ? std::string("top plan: ") + to_string(g->mode) + " " + g->reason : "top plan");
    ++f.n;
    if (ver && !ver->ok) {
      if (f.refusal.empty()) f.refusal = "verify refused: " + ver->reason;
    } else if (!g || g->mode != gf::Grasp::Top) {
      if (f.refusal.empty()) f.refusal = "no top grasp: " + (g ? g->reason : std::string("no plan"));
    } else if (const int k = other_track_at(g->point, v); k >= 0) {
      if (f.refusal.empty()) f.refusal = other_track_reason(g->point, k, false);
    } else {
      f.add(*g);
      if (cyl && cyl->valid) {
        f.cyl_yaw2x += std::cos(2 * cyl->yaw_deg * kDeg), f.cyl_yaw2y += std::sin(2 * cyl->yaw_deg * kDeg);
        ++f.cyl;
      }
    }
  }
  if (!f.accepted()) return retry(State::TopAlign, f.refusal);
  plan = f.result();
  cur.decision = "top";
  cur.grasp_point = plan.point;
  cur.have_grasp = true;
  identify(plan.point);
  if (f.cyl > 0) {
    int k = match(plan.point);
    if (k >= 0) cur.yaw_err_deg = yaw_diff_deg(f.cyl_yaw_deg(), world.objects[std::size_t(k)].yaw_deg);
  }
  return {Outcome::Next, fmt("top grasp at %s, yaw %.1f deg (%s, %d/%d views)", vec3(plan.point).c_str(),
                             plan.yaw_deg, plan.point_source.c_str(), f.ok, f.n)};
}

}  // namespace gf::mission
