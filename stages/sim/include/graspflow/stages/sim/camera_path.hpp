// Camera paths for simulated streams: timed poses, interpolated (linear position, slerp rotation).
//
// PATH.json is a list of {"t": seconds, "position": [x, y, z], "rpy_deg": [roll, pitch, yaw]} with t
// strictly increasing. `position` is the camera centre in the world; `rpy_deg` is the orientation of the
// body that carries it (x forward, y left, z up; R = Rz(yaw) Ry(pitch) Rx(roll)). The camera is mounted
// looking straight down out of the body (tricopter mode): at rpy 0 it looks along -z with the image's
// top edge towards +x. So T_world_camera = [R * R_body_camera, position] with R_body_camera from
// down_looking_mount(). Before the first and after the last pose the path holds still.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "graspflow/stages/sim/world.hpp"

namespace gf::sim {

// The camera mount of tricopter mode: optical axis = body -z, image right = body -y, image down = body -x.
Eigen::Isometry3d down_looking_mount();

// T_world_camera for a camera at `position` carried by a body with roll/pitch/yaw `rpy_deg` (as above).
Eigen::Isometry3d camera_pose(const Eigen::Vector3d& position, const Eigen::Vector3d& rpy_deg);

// T_world_camera of a camera at `eye` looking at `target`, image "up" as close to `up` as possible.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

struct PathPose {
  double t_s = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();
};

class CameraPath {
 public:
  // Parse PATH.json text; throws WorldError listing every problem as `file:/pointer: what`.
  static CameraPath parse(const std::string& text, const std::string& file);
  static CameraPath load(const std::string& path);
  // Hovering above the centre of the world's scan area at scan_altitude_m, looking straight down.
  static CameraPath hover(const World& world);

  explicit CameraPath(std::vector<PathPose> poses);
  Eigen::Isometry3d at(double t_s) const;  // T_world_camera
  const std::vector<PathPose>& poses() const { return poses_; }

 private:
  std::vector<PathPose> poses_;
  std::vector<Eigen::Quaterniond> q_;  // body orientation per pose
};

}  // namespace gf::sim
