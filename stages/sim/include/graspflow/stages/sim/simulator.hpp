// The RGB-D simulator: exact ray casting of the world's analytic primitives (floor plane z = 0, shelf
// boxes, object cylinders with caps, boxes and spheres), Lambertian shading with ambient light, a pinhole
// camera, a Kinect-like depth noise model and separate RGB and depth clocks.
//
//   gf::sim::Simulator sim(gf::sim::load_world("examples/worlds/mission.json"), /*seed=*/1);
//   gf::sim::Frame f = sim.render(T_world_camera, t_ns);   // noise as the world says
//   gf::sim::Frame g = sim.render_exact(T_world_camera, t_ns);  // never any noise
//
// Exactness: depth is z of the hit in the camera frame (OpenCV: x right, y down, z forward), not the range.
// The ray through pixel (u, v) is d = ((u - cx)/fx, (v - cy)/fy, 1), so its parameter at a hit IS the depth;
// every intersection is solved in closed form in double precision, so render_exact() (or depth_noise
// "none") matches the analytic depth to float precision.
//
// Noise (render() with depth_noise "kinect", seeded and deterministic: the same seed, pose and t_ns give the
// same frame whatever was rendered before):
//   - axial: z + N(0, sigma(z)), sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen, Izadi, Lovell 2012);
//   - missing (NaN) where the angle between ray and surface normal exceeds grazing_limit_deg, at object
//     borders (a 4-neighbour belongs to another surface with a depth jump > KinectModel::edge_jump_m, or
//     sees nothing), and outside depth_range_m;
//   - optional Kinect disparity quantisation (1/8 px at f = 580 px, baseline 7.5 cm).
// RGB noise (rgb_noise > 0): N(0, rgb_noise) per channel. Clocks: rgb stamp = t_ns; depth stamp = t_ns +
// depth_delay_ms + jitter (uniform in +-depth_jitter_ms or gaussian with that sigma); render_exact() has no
// jitter. Both images are rendered from the one pose given.
//
// Speed: per-pixel ray directions are precomputed, each primitive is only tested inside the image
// rectangle its bounding box projects to, nothing is allocated per pixel, and the image buffers of frames
// the caller has released are reused (a frame's images are the caller's until every copy of their
// cv::Mat headers is gone; clone() what you want to keep AND modify). Not thread-safe: one Simulator per
// thread (scratch buffers are members).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "graspflow/stages/sim/world.hpp"
#include "graspflow/stages/types.hpp"

namespace gf::sim {

// object_ids values besides the object's index in world.objects.
constexpr int32_t kFloorId = -1;
constexpr int32_t kNothingId = -1000;  // the ray hits nothing
constexpr int32_t shelf_id(int k) {
  return -2 - k;
}

struct Frame {
  cv::Mat rgb;         // CV_8UC3, RGB order
  cv::Mat depth;       // CV_32FC1, metres along the optical axis, NaN = missing
  cv::Mat object_ids;  // CV_32SC1: object index, kFloorId, shelf_id(k) or kNothingId (always exact)
  int64_t rgb_ts_ns = 0, depth_ts_ns = 0;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
};

// The Kinect noise constants that are not world keys.
struct KinectModel {
  double sigma0_m = 0.0012, sigma_quad_per_m = 0.0019, sigma_z0_m = 0.4;
  double edge_jump_m = 0.02;
  double disparity_focal_px = 580, baseline_m = 0.075, disparity_step_px = 0.125;
  double sigma_m(double z) const { return sigma0_m + sigma_quad_per_m * (z - sigma_z0_m) * (z - sigma_z0_m); }
  double quantize(double z) const;
};

class Simulator {
 public:
  Simulator(World world, uint64_t seed);

  const World& world() const { return world_; }
  // Intrinsics from the world's camera, depth_scale 5000, T_body_camera = down_looking_mount().
  gf::Camera camera() const;
  const KinectModel& kinect() const { return kinect_; }

  Frame render(const Eigen::Isometry3d& T_world_camera, int64_t t_ns);
  Frame render_exact(const Eigen::Isometry3d& T_world_camera, int64_t t_ns);

 private:
  struct Prim;
  Frame draw(const Eigen::Isometry3d& T_world_camera, int64_t t_ns, bool noisy);
  void add_noise(Frame& f, int64_t t_ns);
  void acquire_buffers(Frame& f);

  static constexpr std::size_t kPoolSize = 4;

  World world_;
  uint64_t seed_;
  KinectModel kinect_;
  std::vector<double> dx_, dy_;               // ray direction per column / row
  std::vector<float> cos_;                    // |cos| of the incidence angle per pixel (scratch)
  std::vector<uint8_t> border_;               // scratch for the border test
  std::vector<std::array<cv::Mat, 3>> pool_;  // rgb, depth, ids buffers, reused once released
};

// Pixel coordinates of a world point, or nullopt when it lies behind the camera.
std::optional<cv::Point2d> project(const gf::Camera& camera, const Eigen::Isometry3d& T_world_camera,
                                   const Eigen::Vector3d& p_world);
// CV_8UC1 mask, 255 where object_ids == id.
cv::Mat object_mask(const cv::Mat& object_ids, int32_t id);

}  // namespace gf::sim
