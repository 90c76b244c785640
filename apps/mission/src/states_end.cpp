// The end of an object and of the mission: GRASP, NOT_GRASPABLE, LEAVE, RETURN, LAND.
#include "mission_impl.hpp"

#include <algorithm>

namespace gf::mission {
using namespace detail;

Mission::Impl::Step Mission::Impl::grasp() {
  const bool side = cur.decision == "side";
  const double roll = side ? kPi / 2 : 0;
  const double yaw = side ? drone.setpoint().yaw : nearest_equivalent_yaw(plan.yaw_deg * kDeg);
  double stand_off = 0;
  FlightResult f = fly_to_grasp(yaw, roll, &stand_off);
  if (!f) return refuse("no safe grasp pose: " + f.reason);
  drone.hover(0.5);
  // Execution: the arm puts the gripper on the plan in the odometry frame, so it lands off by the
  // odometry error; judged against the ground truth. The arm reaches the plan from where the odometry
  // says the body is, within its sideways reach.
  BodyPose est = drone.odometry(), tru = drone.true_pose();
  Eigen::Vector3d arm =
      est.T_world_body().linear().transpose() * (plan.point - est.p) - cfg.drone.gripper_offset_m;
  const double sideways = arm.head<2>().norm();
  Eigen::Vector3d gripper = plan.point + (tru.p - est.p);
  Eigen::Vector3d e = gripper - cur.truth;
  double depth = e.dot(cur.approach_dir);
  double e2d = (e - depth * cur.approach_dir).norm();
  Eigen::Vector3d axis = tru.T_world_body().linear().col(0);
  int k = match(cur.truth);
  Eigen::Vector3d cyl_axis =
      k >= 0 ? sim::object_axis(world.objects[std::size_t(k)]) : Eigen::Vector3d::UnitX();
  double ang = line_angle_deg(axis, cyl_axis);
  cur.exec_err2d_cm = e2d * 100;
  cur.exec_depth_cm = depth * 100;
  cur.axis_err_deg = ang;
  const double margin = cfg.gripper_margin_cm / 100;
  std::vector<std::string> fail;
  if (cur.id == "?" || !is_target(world.objects[std::size_t(std::max(k, 0))]))
    fail.push_back("no red cylinder there");
  if (e2d > margin)
    fail.push_back(fmt("error across the approach %.1f cm > margin %.1f cm", e2d * 100, margin * 100));
  if (std::abs(depth) > cfg.drone.arm_compensation_m + margin)
    fail.push_back(fmt("approach-depth error %.1f cm > %.1f cm", depth * 100,
                       (cfg.drone.arm_compensation_m + margin) * 100));
  if (sideways > cfg.drone.arm_reach_m + 1e-3)  // (a trajectory ends within a millimetre of its goal)
    fail.push_back(fmt("the plan lies %.1f cm sideways of the arm, beyond its reach %.1f cm", sideways * 100,
                       cfg.drone.arm_reach_m * 100));
  if (ang > cfg.gripper_axis_tol_deg)
    fail.push_back(
        fmt("gripper axis %.1f deg off the cylinder axis > %.0f deg", ang, cfg.gripper_axis_tol_deg));
  cur.grasped = fail.empty();
  std::string why;
  for (const auto& f : fail) why += (why.empty() ? "" : "; ") + f;
  if (!cur.grasped) cur.reason = why;
  return {Outcome::Next,
          cur.grasped
              ? fmt("grasped `%s`: error %.1f cm across, %.1f cm deep, axis %.1f deg; body %.2f m off",
                    cur.id.c_str(), e2d * 100, depth * 100, ang, stand_off)
              : "grasp failed: " + why};
}

FlightResult Mission::Impl::fly_to_grasp(double yaw, double roll, double* stand_off_m) {
  const bool top = roll < 1e-3;
  const double reach = cfg.drone.planned_reach_m();
  // The centred pose alone first: the rings (and their clearances) only when it fails.
  std::vector<BodyPose> poses{flight.body_for_gripper(plan.point, yaw, roll)};
  FlightResult first;
  int flights = 0;
  std::size_t i = 0;
  for (; i < poses.size() && flights < 3; ++i) {
    const BodyPose at = poses[i];
    BodyPose above = at;
    above.p.z() += 0.25;
    std::string u = flight.unsafe(at);
    if (u.empty() && top) u = flight.unsafe(above);
    FlightResult f{false, "goal pose blocked: " + u};
    if (u.empty()) {
      f = top ? flight.fly({above, at}) : flight.fly_to(at);
      ++flights;
    }
    if (f) {
      *stand_off_m = (at.p - poses.front().p).norm();
      return f;
    }
    if (first.reason.empty()) first = f;
    if (i == 0) poses = flight.bodies_for_gripper(plan.point, yaw, roll, reach);  // front: the same pose
  }
  first.reason +=
      fmt("; %d of %d body poses within the arm's reach (%.2f m sideways) tried, none free and "
          "flyable",
          int(i), int(poses.size()), reach);
  return first;
}

Mission::Impl::Step Mission::Impl::not_graspable() {
  return {Outcome::Next, "marked `" + cur.id + "` not graspable"};
}

void Mission::Impl::climb_out() {
  BodyPose sp = drone.setpoint();
  if (sp.roll > 1e-3) {
    flight.fly_to(side_pose(kPi / 2, 0));        // back off to the approach pose
    flight.fly_to(side_pose(kPi / 2, climb_m));  // climb
    flight.fly_to(side_pose(0, climb_m));        // roll back into tricopter mode
  } else {
    BodyPose up = sp;
    up.p.z() = std::max(up.p.z(), target.z() + 0.4);
    flight.fly_to(up);
  }
}

Mission::Impl::Step Mission::Impl::leave() {
  close_object();
  climb_out();
  flight.fly_safe(window_pose(std::min(window, scan.windows.size() - 1)));
  return {Outcome::Next, "back at the scan window, tricopter mode"};
}

Mission::Impl::Step Mission::Impl::go_home() {
  if (climb_out_first) climb_out();  // the budget ran out with an object open
  BodyPose home = flight.body_for_camera({0, 0, cruise_cam_z}, 0, 0);
  home.p.x() = world.drone.start.x();
  home.p.y() = world.drone.start.y();
  if (auto f = flight.fly_safe(home); !f)
    return {Outcome::Next, "no safe flight home (" + f.reason + "): landing here"};
  return {Outcome::Next, "above the start"};
}

Mission::Impl::Step Mission::Impl::land() {
  BodyPose down = drone.setpoint();
  down.p.z() = Flight::start_pose(world, cfg.drone).p.z();
  flight.fly_to(down);
  return {Outcome::Next, "landed"};
}

}  // namespace gf::mission
