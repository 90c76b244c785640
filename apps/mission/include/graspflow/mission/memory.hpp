// The mission's object memory: one track per physical object, in the world (odometry) frame.
//
// A detection is a world point with the error of the view it came from: `sigma_m`, the 1-sigma error per
// horizontal axis of the camera pose (odometry noise, the odometry delay at the flight speed, the yaw noise
// over the lever from the camera to the point; pose_sigma_m below), and `bias_m`, the bound of the
// systematic offset of that kind of point from the object's axis (a blob centre back-projected on the
// object's top surface, the centroid of the visible surface, a fitted axis: each lies within the object's
// radius of the axis, at another height). A detection joins the nearest track whose gate holds it:
//   |d - t|_xy <= chi2_2(99.7 %)^1/2 * sqrt(var_t + sigma_d^2) + bias_t + bias_d
// and is fused into it by the inverse-variance mean (the bias of a fused track is the same weighted mean of
// its detections' biases, so a track of fitted axes gates tighter than one of blob centres). A track also
// holds a detection that the gate of one of its own detections holds (with that detection's sigma and bias):
// what was seen where the track was once seen is the track, even after closer views moved its fused
// position (a region cut by the image border, whose centre moves with the view). A detection that no track
// holds opens a new one; the detections of one image are associated one to one (DETECT then lets a blob
// left without a track join another blob's track when only something nearer lies between the two in the
// image: one object seen in two parts past an occluder). A track is closed once, as
// grasped or refused (with the reason), and a closed track is never opened again: a detection it holds is
// known.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "graspflow/mission/drone.hpp"

namespace gf::mission {

struct Detection {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // world (odometry) frame
  double sigma_m = 0.01;                        // pose error of the view, 1 sigma per horizontal axis
  double bias_m = 0;                            // bound of the systematic offset from the object's axis
};

enum class TrackStatus { Seen, Open, Grasped, Refused };
const char* to_string(TrackStatus s);

struct Track {
  int id = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // fused position (z: of the latest detection)
  double var = 0;                               // fused variance per horizontal axis (m^2)
  double bias_m = 0;                            // weighted mean of the detections' bias bounds
  int views = 0;
  int attempts = 0;  // times it was opened for processing
  TrackStatus status = TrackStatus::Seen;
  std::string reason;           // grasped / refused: why
  std::vector<Detection> seen;  // every detection added or fused, in order
  bool closed() const { return status == TrackStatus::Grasped || status == TrackStatus::Refused; }
};

// 1-sigma horizontal error per axis of a world point seen by the camera with this odometry: the white
// odometry noise, the odometry delay at the flight speed (v_max), the yaw noise over the horizontal lever
// from the camera to the point, and a floor for the depth noise. Perfect odometry: the floor only.
double pose_sigma_m(const DroneModel& m, double lever_m);

class ObjectMemory {
 public:
  static constexpr double kGate = 3.44;  // sqrt(chi2 with 2 dof at 99.7 %)
  static constexpr double kDepthFloorM = 0.005;

  // The track that holds `d` (nearest by normalized distance), or -1.
  int associate(const Detection& d) const;
  // Whether `d` is held by a track and by how much (the gate's margin, m; < 0: outside): the larger of the
  // fused position's margin and those of the track's own detections.
  double gate_margin(const Track& t, const Detection& d) const;
  // The detections of one image, associated one to one: two blobs seen at once are two objects, so a track
  // takes at most one of them, the pairs inside a gate by increasing distance to where the track was seen
  // (in one image every detection has the same pose error; their bounds widen the gates, but a blob merged
  // from parts or cut by the border is not nearer for its wider bound); -1 where no free track holds one.
  std::vector<int> associate_view(const std::vector<Detection>& ds) const;
  // Fuse `d` into the track that holds it, or open a new track; returns the track id.
  int observe(const Detection& d);
  // Open a new track for `d` (associate_view found none for it); returns the track id.
  int add(const Detection& d);
  // Fuse `d` into track `id` (the caller gated it).
  void fuse(int id, const Detection& d);
  void open(int id);
  // Close a track for good (grasped or refused, with the reason). Closing twice is a logic error.
  void close(int id, TrackStatus status, const std::string& reason);

  const Track& track(int id) const { return tracks_.at(std::size_t(id)); }
  const std::vector<Track>& tracks() const { return tracks_; }
  int closed_count() const { return closed_; }

 private:
  // The margin as gate_margin, and the distance normalized by the gate's width (the smaller, over the fused
  // position and the track's detections): what association ranks by.
  // margin: the largest gate margin; score: the smallest distance normalized by its gate's width; dist: the
  // smallest distance (m), over the fused position and the track's own detections.
  struct Fit {
    double margin, score, dist;
  };
  Fit fit(const Track& t, const Detection& d) const;

  std::vector<Track> tracks_;
  int closed_ = 0;
};

}  // namespace gf::mission
