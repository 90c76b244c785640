// Registers the port types of stages/include/graspflow/stages/types.hpp under their public names, with
// the JSON encoders `graspflow run` uses for JSON Lines. Images are summarised (size, type, stamp), not
// dumped; everything geometric is written in full, in metres and degrees.
#include "graspflow/plugins/types.hpp"

#include <cmath>

#include "graspflow/core/type_registry.hpp"

namespace gf {

Json to_json(const Eigen::Vector3d& v) {
  return Json::array({v.x(), v.y(), v.z()});
}

Json to_json(const Eigen::Isometry3d& T) {
  Eigen::Quaterniond q(T.rotation());
  return {{"t", to_json(Eigen::Vector3d(T.translation()))},
          {"q_xyzw", Json::array({q.x(), q.y(), q.z(), q.w()})}};
}

static Json image_summary(const cv::Mat& m) {
  return {{"width", m.cols}, {"height", m.rows}, {"channels", m.channels()}, {"empty", m.empty()}};
}

static Json encode_blob(const Blob& b) {
  return {
      {"center_px", {b.center.x, b.center.y}}, {"area_px", b.area_px},
      {"perimeter_px", b.perimeter_px},        {"bbox_px", {b.bbox.x, b.bbox.y, b.bbox.width, b.bbox.height}},
      {"touches_border", b.touches_border},    {"parts", b.parts},
      {"contour_points", b.contour.size()}};
}

static Json with_reason(Json j, const std::string& reason) {
  if (!reason.empty()) j["reason"] = reason;
  return j;
}

GF_REGISTER_PORT_TYPE(RgbImage, "rgb_image", "CV_8UC3 colour image, RGB order",
                      [](const RgbImage& v) { return image_summary(v.mat); });
GF_REGISTER_PORT_TYPE(DepthImage, "depth_image", "CV_32FC1 depth in metres, NaN = missing",
                      [](const DepthImage& v) {
                        Json j = image_summary(v.mat);
                        if (!v.mat.empty() && v.mat.type() == CV_32FC1) {
                          int valid = 0;
                          for (int r = 0; r < v.mat.rows; ++r)
                            for (int c = 0; c < v.mat.cols; ++c)
                              valid += std::isfinite(v.mat.at<float>(r, c));
                          j["valid_px"] = valid;
                        }
                        return j;
                      });
GF_REGISTER_PORT_TYPE(Mask, "mask", "CV_8UC1 mask, 255 = selected", [](const Mask& v) {
  Json j = image_summary(v.mat);
  if (!v.mat.empty()) j["selected_px"] = cv::countNonZero(v.mat);
  return j;
});
GF_REGISTER_PORT_TYPE(Camera, "camera", "pinhole intrinsics, depth scale, body-to-camera transform",
                      [](const Camera& c) {
                        return Json{{"width", c.width},
                                    {"height", c.height},
                                    {"fx", c.fx},
                                    {"fy", c.fy},
                                    {"cx", c.cx},
                                    {"cy", c.cy},
                                    {"depth_scale", c.depth_scale},
                                    {"T_body_camera", to_json(c.T_body_camera)}};
                      });
GF_REGISTER_PORT_TYPE(Pose, "pose", "T_world_camera, the camera in the world frame",
                      [](const Pose& p) { return to_json(p.T_world_camera); });
GF_REGISTER_PORT_TYPE(Blobs, "blobs", "connected regions of a mask, largest first", [](const Blobs& b) {
  Json a = Json::array();
  for (const auto& x : b.items) a.push_back(encode_blob(x));
  Json j{
      {"count", b.items.size()}, {"image_size_px", {b.image_size.width, b.image_size.height}}, {"items", a}};
  if (b.dropped > 0) j["dropped"] = Json{{"count", b.dropped}, {"largest_area_px", b.dropped_largest_px}};
  return with_reason(j, b.reason);
});
// A map over `blobs` runs its body once per blob: each element is a `blobs` value holding that one blob
// (same image size), so blob stages in a map body take it with blob_index 0.
GF_REGISTER_PORT_SEQUENCE(Blobs, "blobs", Blobs, "blobs", [](const Blobs& b) {
  std::vector<Blobs> out;
  out.reserve(b.items.size());
  for (const auto& x : b.items) out.push_back(Blobs{{x}, "", b.image_size});
  return out;
});
GF_REGISTER_PORT_TYPE(
    BlobClass, "blob_class", "lying / standing decision from circularity", [](const BlobClass& c) {
      return with_reason(Json{{"class", to_string(c.kind)}, {"circularity", c.circularity}}, c.reason);
    });
GF_REGISTER_PORT_TYPE(WorldPoint, "point", "one 3D point in the world frame", [](const WorldPoint& p) {
  return with_reason(Json{{"valid", p.valid}, {"xyz_m", to_json(p.p)}, {"support", p.support}}, p.reason);
});
GF_REGISTER_PORT_TYPE(Points, "points", "3D points in the world frame (optionally with normals)",
                      [](const Points& p) {
                        Json j{{"count", p.xyz.size()}, {"has_normals", !p.normals.empty()}};
                        if (p.xyz.size() <= 64) {
                          Json a = Json::array();
                          for (std::size_t i = 0; i < p.xyz.size(); ++i) {
                            Json e{{"xyz_m", to_json(p.xyz[i])}};
                            if (!p.valid.empty()) e["valid"] = bool(p.valid[i]);
                            a.push_back(e);
                          }
                          j["items"] = a;
                        }
                        return with_reason(j, p.reason);
                      });
GF_REGISTER_PORT_TYPE(Cylinder, "cylinder", "fitted cylinder: axis, radius, length, centre, yaw",
                      [](const Cylinder& c) {
                        return with_reason(Json{{"valid", c.valid},
                                                {"axis", to_json(c.axis)},
                                                {"center_m", to_json(c.center)},
                                                {"radius_m", c.radius_m},
                                                {"length_m", c.length_m},
                                                {"yaw_deg", c.yaw_deg},
                                                {"inliers", c.inliers},
                                                {"candidates", c.candidates},
                                                {"rms_m", c.rms_m},
                                                {"inlier_ratio", c.inlier_ratio},
                                                {"arc_deg", c.arc_deg},
                                                {"radius_sigma_m", c.radius_sigma_m},
                                                {"sphere_band_m", c.sphere_band_m}},
                                           c.reason);
                      });
GF_REGISTER_PORT_TYPE(Plane, "plane", "support plane n.x + d = 0 in the world frame", [](const Plane& p) {
  return with_reason(
      Json{{"valid", p.valid}, {"normal", to_json(p.normal)}, {"d_m", p.d}, {"inliers", p.inliers}},
      p.reason);
});
GF_REGISTER_PORT_TYPE(PlaneEdge, "plane_edge", "support edge nearest the object, side-grasp feasibility",
                      [](const PlaneEdge& e) {
                        return with_reason(Json{{"valid", e.valid},
                                                {"edge_point_m", to_json(e.edge_point)},
                                                {"outward", to_json(e.outward)},
                                                {"distance_m", e.distance_m},
                                                {"feasible", e.feasible},
                                                {"support_height_m", e.support_height_m},
                                                {"approach", to_json(e.approach)},
                                                {"approach_yaw_deg", e.approach_yaw_deg},
                                                {"d_max_m", e.d_max_m}},
                                           e.reason);
                      });
GF_REGISTER_PORT_TYPE(Rejections, "rejections", "candidates that lost or were refused, each with its reason",
                      [](const Rejections& r) {
                        Json a = Json::array();
                        for (const auto& x : r.items)
                          a.push_back({{"index", x.index},
                                       {"center_px", {x.center_px.x, x.center_px.y}},
                                       {"score", x.score},
                                       {"reason", x.reason}});
                        Json j{{"count", r.items.size()}, {"items", a}};
                        if (!r.policy.empty()) j["policy"] = r.policy;
                        return j;
                      });
GF_REGISTER_PORT_TYPE(Verdict, "verdict", "verify's decision: may a grasp be planned on this blob",
                      [](const Verdict& v) {
                        return with_reason(Json{{"ok", v.ok}}, v.reason);
                      });
GF_REGISTER_PORT_TYPE(Grasp, "grasp", "grasp plan: mode, grasp point, approach pose, yaw",
                      [](const Grasp& g) {
                        return with_reason(Json{{"mode", to_string(g.mode)},
                                                {"point_m", to_json(g.point)},
                                                {"approach", to_json(g.approach)},
                                                {"yaw_deg", g.yaw_deg},
                                                {"point_source", g.point_source}},
                                           g.reason);
                      });

void ensure_port_types_registered() {}

}  // namespace gf
