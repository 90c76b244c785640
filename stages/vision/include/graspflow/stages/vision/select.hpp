// select: pick one candidate of a blob list by a named policy, and say why each other candidate lost.
//
// Candidates are the blobs (blob_detect's order, largest first), optionally with one cylinder fit each (a
// map over the blobs gives them). When fits are given, a candidate whose fit failed or was refused cannot
// win under any policy ("fit refused: <its reason>"). Policies:
//   largest         the largest area_px;
//   nearest_center  the blob centre nearest the image centre (the camera's principal point when given, else
//                   the centre of blobs.image_size): the object a camera was pointed at; with a target
//                   (where the object is expected, in the frame of `points`) and one 3-D point per blob
//                   (their centroids), the blob whose point is nearest the target: a blob just behind
//                   the object or beside it in depth projects as near the centre as the object itself;
//                   a blob without a point cannot win then (unless no blob has one: the image rule);
//   best_fit        needs fits: the highest score = inlier_ratio x min(1, arc_deg / full_arc_deg) x
//                   exp(-(radius - expected_radius_m)^2 / (2 radius_tolerance_m^2)), i.e. the candidate
//                   that is most surely a cylinder of the expected size.
// Ties go to the earlier candidate. Each loser's reason names its score and the winner's
// ("area 410 px < 2310 px of candidate 2"). With no eligible candidate, index is -1 and `reason` says why.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspflow/stages/types.hpp"

namespace gf::vision {

enum class SelectPolicy { Largest, NearestCenter, BestFit };

// "largest", "nearest_center", "best_fit"; parse_select_policy throws std::invalid_argument naming the
// valid ones.
const char* to_string(SelectPolicy p);
SelectPolicy parse_select_policy(const std::string& name);

struct SelectConfig {
  SelectPolicy policy = SelectPolicy::Largest;
  double expected_radius_m = 0.04;   // best_fit
  double radius_tolerance_m = 0.01;  // best_fit: the radius score's sigma
  double full_arc_deg = 150;         // best_fit: arc coverage scoring 1 (about the visible half)
};

// One candidate's fit: `fit` null when the element failed, with `error` saying why.
struct CandidateFit {
  const Cylinder* fit = nullptr;
  std::string error;
};

struct Selection {
  int index = -1;      // the winner in the blob list, -1 = none
  double score = 0;    // its score
  std::string reason;  // why there is no winner
  Rejections rejected;
};

// `fits` is empty (no fits) or holds one entry per blob (else std::invalid_argument). `image_center` is
// used by nearest_center; pass the principal point, or nullptr to use blobs.image_size (an unknown size
// with nearest_center is std::invalid_argument).
// `points`, when given with `target`, holds one entry per blob (else std::invalid_argument): its 3-D
// point, or none with the reason it has none.
struct CandidatePoint {
  bool valid = false;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  std::string error;
};
Selection select_candidate(const Blobs& blobs, const std::vector<CandidateFit>& fits, const SelectConfig& cfg,
                           const cv::Point2d* image_center = nullptr,
                           const std::vector<CandidatePoint>* points = nullptr,
                           const Eigen::Vector3d* target = nullptr);

// The best_fit score of one fit (0 when it is not valid).
double fit_score(const Cylinder& c, const SelectConfig& cfg);

// accept_cylinders: keep every candidate whose fit is a valid cylinder, refuse the others with their
// reason. A candidate is refused when its fit failed or was refused (the fit's reason), when its verdict
// (optional, one per blob: e.g. verify's "blob touches the left border") is not ok and refuse_on_verdict is
// set (otherwise the verdict only prefixes the reason of a refused fit: a can cut by the border still shows
// its radius and axis), or when it is the same cylinder as another accepted one with more inliers (axes
// within same_axis_deg, axis lines within same_line_m of each other, radii within same_radius_m): one
// object split into two blobs by an occluder. With max_ellipse_rms_px > 0, a valid fit is refused too when
// its blob's whole outline is an ellipse within that (ellipse_rms_px): a ball or a fruit is a quadric, and
// a quadric's outline is a conic from any viewpoint, while a cylinder's has straight sides (except end on,
// where its lid hides its wall). A blob cut by an occluder, a depth step or the border, or merged with a
// neighbour, has an outline that no ellipse fits: the test then says nothing.
struct AcceptConfig {
  double same_axis_deg = 6;
  double same_line_m = 0.015;
  double same_radius_m = 0.006;
  bool refuse_on_verdict = true;
  double max_ellipse_rms_px = 0;
};
struct Acceptance {
  std::vector<int> accepted;  // candidate indices, in candidate order (n + i: blob i's second fit)
  Rejections rejected;
};
// `fits` holds one entry per blob, `verdicts` none or one per blob (else std::invalid_argument); a null
// verdict entry is a failed element (its error is the reason).
struct CandidateVerdict {
  const Verdict* verdict = nullptr;
  std::string error;
};
// `seconds`: none or one per blob, each blob's second fit (two cans in one region, cylinder_ransac's
// `second`). A valid one is accepted after the first fits, under its blob's verdict and the same duplicate
// rule, as candidate n + i; a refused or duplicate one is not a candidate of its own and is not reported.
Acceptance accept_cylinders(const Blobs& blobs, const std::vector<CandidateFit>& fits,
                            const std::vector<CandidateVerdict>& verdicts, const AcceptConfig& cfg = {},
                            const std::vector<CandidateFit>& seconds = {});

}  // namespace gf::vision
