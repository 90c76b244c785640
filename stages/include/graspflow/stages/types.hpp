// Plain data that stages consume and produce, and that graphs carry as port values.
//
// These are values, not runtime types: no graspflow runtime header is included, so stages and their
// tests compile without core/. plugins/types registers each one as a named port type (the name is in the
// comment) with a JSON encoder, in one shared library, so type identity is the same in every plugin.
//
// Frames: world frame x, y on the floor, z up, metres. Camera frame OpenCV: x right, y down, z forward.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace gf {

// `rgb_image`: CV_8UC3 in RGB order.
struct RgbImage {
  cv::Mat mat;
};
// `depth_image`: CV_32FC1, metres along the optical axis, NaN where depth is missing.
struct DepthImage {
  cv::Mat mat;
};
// `mask`: CV_8UC1, 255 = selected, 0 = not.
struct Mask {
  cv::Mat mat;
};

// `camera`: pinhole intrinsics of the (registered) RGB-D pair, and where the camera sits on the body.
struct Camera {
  int width = 640, height = 480;
  double fx = 525, fy = 525, cx = 319.5, cy = 239.5;
  double depth_scale = 5000;  // depth PNG units per metre
  Eigen::Isometry3d T_body_camera = Eigen::Isometry3d::Identity();
};

// `pose`: the camera in the world, T_world_camera (maps camera-frame points to world-frame points).
struct Pose {
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
};

// One connected region of a mask.
struct Blob {
  cv::Point2d center;              // centroid of the region's pixels (image coordinates, px)
  double area_px = 0;              // pixel count
  double perimeter_px = 0;         // length of the outer contour
  cv::Rect bbox;                   // bounding box of the region
  std::vector<cv::Point> contour;  // outer contour, OpenCV order
  bool touches_border = false;     // some pixel lies on the image border
  int label = 0;                   // id of the blob's first component, 1-based (merged blobs keep the first)
  int parts = 1;                   // connected components merged into this blob (blob_detect)
};
// `blobs`: largest first. `reason` says why the list is empty ("empty mask", "no blob >= 150 px").
struct Blobs {
  std::vector<Blob> items;
  std::string reason;
  cv::Size image_size;  // size of the mask the blobs came from (0 x 0 when unknown)
  int dropped = 0;      // regions large enough but beyond max_blobs (each smaller than every kept one)
  double dropped_largest_px = 0;  // the largest of those
};

// `blob_class`: the circularity decision for the selected blob.
struct BlobClass {
  enum Kind { Unknown, Lying, Standing };
  Kind kind = Unknown;
  double circularity = 0;  // 4*pi*A/P^2
  std::string reason;      // why Unknown
};

// `point`: one 3D point in the world frame, with validity.
struct WorldPoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  bool valid = false;
  int support = 0;     // points that went into it (centroid) or 1 (back-projection)
  std::string reason;  // why not valid
};
// `points`: 3D points in the world frame, one per blob for back-projection, or a cloud (with normals when
// they were estimated; normals.size() is 0 or points.size()).
struct Points {
  std::vector<Eigen::Vector3d> xyz;
  std::vector<Eigen::Vector3d> normals;
  std::vector<bool> valid;  // for per-blob points: false where depth was missing; empty = all valid
  std::string reason;
};

// `cylinder`: a fitted cylinder in the world frame.
struct Cylinder {
  bool valid = false;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   // unit direction
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // centre of the axis segment spanned by the inliers
  double radius_m = 0;
  double length_m = 0;  // inlier extent along the axis
  double yaw_deg = 0;   // atan2(axis.y, axis.x), folded into (-90, 90]
  int inliers = 0;
  int candidates = 0;         // points the fit saw
  double rms_m = 0;           // radial residual of the inliers
  double inlier_ratio = 0;    // inliers / candidates
  double arc_deg = 0;         // arc around the axis covered by the inliers' normals
  double radius_sigma_m = 0;  // standard error of radius_m from the fit (residuals x the arc's geometry)
  // > 0: the band is shorter than this, the longest a sphere of about its radius holds within the fit's
  // tolerance, and a sphere explains its points as well as the cylinder does (cylinder_ransac): a ball's
  // cap or a can's short colour band. A stage that sees the depth past the colour (depth_grow) tells them
  // apart: the can's wall goes on.
  double sphere_band_m = 0;
  std::string reason;  // why not valid
};

// `plane`: a support plane n.x + d = 0 in the world frame (n unit, pointing up/out of the support).
struct Plane {
  bool valid = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0;
  int inliers = 0;
  std::string reason;
};

// `plane_edge`: the support's edge nearest to the object, in the world frame.
struct PlaneEdge {
  bool valid = false;
  Eigen::Vector3d edge_point = Eigen::Vector3d::Zero();  // nearest point of the support's edge
  Eigen::Vector3d outward =
      Eigen::Vector3d::UnitX();  // horizontal unit vector from the object out past the edge
  double distance_m = 0;         // object centre to edge, horizontal
  bool feasible = false;         // distance_m <= d_max_m
  double support_height_m = 0;
  Eigen::Isometry3d approach = Eigen::Isometry3d::Identity();  // T_world_body for the side approach
  double approach_yaw_deg = 0;
  std::string reason;
  double d_max_m = 0;  // the reach `feasible` was decided against (0 = not recorded)
};

// One candidate (an element of a blob list) that was not chosen or not accepted, and why.
struct Rejection {
  int index = -1;         // position in the candidate list (blob order)
  cv::Point2d center_px;  // the candidate blob's centre
  double score = 0;       // the policy's score; 0 when the candidate could not compete
  std::string reason;
};
// `rejections`: the candidates that lost (select) or were refused (accept_cylinders), in candidate order.
struct Rejections {
  std::vector<Rejection> items;
  std::string policy;  // how the winner was chosen ("largest", ...), empty when nothing was chosen
};

// `verdict`: the verify stage's decision about a blob.
struct Verdict {
  bool ok = false;
  std::string reason;
};

// `grasp`: the plan.
struct Grasp {
  enum Mode { None, Top, Side };
  Mode mode = None;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();             // grasp point, world frame
  Eigen::Isometry3d approach = Eigen::Isometry3d::Identity();  // T_world_gripper at the approach
  double yaw_deg = 0;                                          // gripper yaw in the world
  std::string reason;                                          // why None
  std::string point_source;  // what the grasp point came from: "cylinder" (axis segment centre) or "centroid"
};

inline const char* to_string(Grasp::Mode m) {
  return m == Grasp::Top ? "top" : m == Grasp::Side ? "side" : "none";
}
inline const char* to_string(BlobClass::Kind k) {
  return k == BlobClass::Lying ? "lying" : k == BlobClass::Standing ? "standing" : "unknown";
}

}  // namespace gf
