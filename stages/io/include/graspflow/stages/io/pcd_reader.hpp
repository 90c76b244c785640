// Organized PCD clouds (PCL's convention): one file, or a folder of .pcd files read in name order.
//
// An organized cloud (height > 1) is a depth camera's image grid: point (row v, col u) is what pixel (u, v)
// sees. From it the reader makes a depth image (z, NaN where the point is not finite or z <= 0), a colour
// image when the cloud has an rgb/rgba field that is not constant, the points, and the pinhole intrinsics,
// fitted by least squares on u = fx*x/z + cx and v = fy*y/z + cy over every finite point (the cloud stores no
// intrinsics). A cloud that is not organized cannot be turned into images: PcdError naming the file.
//
//   gf::io::PcdFrame f = gf::io::read_pcd("table_scene_mug_stereo_textured.pcd");
//   f.camera.fx;  // ~964.36 for that file
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspflow/stages/types.hpp"

namespace gf::io {

struct PcdError : std::runtime_error {
  PcdError(std::string reason_, const std::string& message)
      : std::runtime_error(message), reason(std::move(reason_)) {}
  std::string reason;  // short key for drop counters: "unreadable pcd", "not organized", "no xyz"
};

struct IntrinsicsFit {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double rms_u_px = 0, rms_v_px = 0;  // residual of the fit
  int points = 0;                     // points it used
};

struct PcdFrame {
  std::string file;
  gf::Camera camera;  // fitted intrinsics, width/height of the grid, depth_scale 1000 (mm)
  IntrinsicsFit fit;
  cv::Mat depth;                     // CV_32FC1 metres
  cv::Mat rgb;                       // CV_8UC3 RGB; empty when the cloud has no usable colour
  std::vector<Eigen::Vector3d> xyz;  // finite points, camera frame (row-major order)
  int nan_points = 0;                // grid cells without a finite point
  Eigen::Isometry3d viewpoint = Eigen::Isometry3d::Identity();  // PCD VIEWPOINT (sensor pose), if stored
  bool has_viewpoint = false;                                   // VIEWPOINT differs from identity
};

// Reads one organized PCD file. Throws PcdError.
PcdFrame read_pcd(const std::string& file);
// A .pcd file -> itself; a folder -> its .pcd files in name order. Throws std::runtime_error naming the path.
std::vector<std::string> list_pcd(const std::string& path);
// Least-squares intrinsics from an organized cloud given as an x, y, z grid (CV_32FC3). nullopt with fewer
// than 16 usable points or a degenerate spread.
std::optional<IntrinsicsFit> fit_intrinsics(const cv::Mat& xyz_grid);
// A stamp from a file name like "1305031102.175304.pcd" or "frame_1305031102.175304.pcd", else nullopt.
std::optional<int64_t> stamp_from_filename(const std::string& file);

}  // namespace gf::io
