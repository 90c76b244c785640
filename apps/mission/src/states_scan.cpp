// The states that find an object and decide its branch: TAKE_OFF, SCAN, DETECT, APPROACH, CLASSIFY; and the
// opening, retrying, refusing and closing of the object being processed.
#include "mission_impl.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace gf::mission {
using namespace detail;

// A world point seen in view `v`, with the pose error of that view and the bound of its offset from the
// object's axis.
Detection Mission::Impl::detection(const Eigen::Vector3d& p, const View& v, double bias_m) const {
  const double lever = (p - v.T_est_camera.translation()).head<2>().norm();
  return {p, pose_sigma_m(cfg.drone, lever), bias_m};
}

void Mission::Impl::open_object(int track) {
  memory.open(track);
  cur_track = track;
  cur = ObjectReport{};
  cur_open = true;
  target = memory.track(track).p;
  view_height = cfg.approach_height_m;
  edge = PlaneEdge{};
  side_closer = side_lateral = side_raise = 0;
  edge_refined = false;
  axis_from_above.reset();
  plan = gf::Grasp{};
  int k = match(target);  // scoring only
  cur.id = k >= 0 ? world.objects[std::size_t(k)].id : "?";
}

// A refused step: view again from a better pose (re-centred on the latest estimate, higher), at most
// max_retries times; then the object is not graspable. A retry whose flight is refused refuses the object
// and counts no retry (the state table's progress argument: a refusal is the end, not a retry).
Mission::Impl::Step Mission::Impl::retry(State again, const std::string& why) {
  if (cur.retries >= cfg.max_retries) return refuse(why + fmt(" (after %d retries)", cur.retries));
  double h = view_height + cfg.retry_climb_m;
  if (again != State::Classify) {
    if (auto f = fly_view(target, h, {drone.setpoint().yaw}); !f)
      return refuse(why + "; no safe pose to view again: " + f.reason);
  }
  ++cur.retries;
  view_height = h;
  return {Outcome::Retry, "retry " + std::to_string(cur.retries) + "/" + std::to_string(cfg.max_retries) +
                              ": " + why + fmt("; view again from %.2f m above", view_height)};
}

Mission::Impl::Step Mission::Impl::refuse(const std::string& why) {
  cur.reason = why;
  return {Outcome::Refused, why};
}

// The object is done with for good: its last estimate joins its track, which closes as grasped or refused.
void Mission::Impl::close_object() {
  if (!cur_open) return;
  cur_open = false;
  if (cur.id != "?" && processed[cur.id]++ > 0) {
    ++rep.revisits;
    log(fmt("             revisit: `%s` was processed before", cur.id.c_str()));
  }
  if (cur.have_grasp) memory.fuse(cur_track, {cur.grasp_point, pose_sigma_m(cfg.drone, 0), 0.01});
  memory.close(cur_track, cur.grasped ? TrackStatus::Grasped : TrackStatus::Refused,
               cur.grasped ? "grasped" : cur.reason);
  cur_track = -1;
  rep.objects.push_back(cur);
}

BodyPose Mission::Impl::window_pose(std::size_t i) const {
  const auto& w = scan.windows[i];
  return flight.body_for_camera({w.x(), w.y(), cruise_cam_z}, 0, 0);
}

Mission::Impl::Step Mission::Impl::take_off() {
  BodyPose up = drone.setpoint();
  up.p.z() = flight.body_for_camera({0, 0, cruise_cam_z}, 0, 0).p.z();
  flight.fly_to(up);
  std::string surveyed;
  if (cfg.flight.use_map) {
    const int n = survey();
    surveyed = fmt("; surveyed %d/%d windows into the map (%zu occupied voxels)", n,
                   int(survey_plan.windows.size()), flight.map().occupied_voxels());
  }
  return {Outcome::Next,
          fmt("at scan altitude %.2f m; %d windows over [%.2f, %.2f, %.2f, %.2f], footprint %.2f x %.2f m; "
              "flight budget %.0f s%s",
              cruise_cam_z, int(scan.windows.size()), world.drone.scan_area[0], world.drone.scan_area[1],
              world.drone.scan_area[2], world.drone.scan_area[3], scan.footprint_m.x(), scan.footprint_m.y(),
              budget_s, surveyed.c_str())};
}

void Mission::Impl::look() {
  const BodyPose est = drone.odometry();
  const int64_t ts = drone.time_ns() + (++tick);
  flight.observe(sim.render(drone.true_camera(), ts), drone.camera_from(est), camera);
}

int Mission::Impl::survey() {
  int flown = 0;
  look();
  for (const auto& w : survey_plan.windows) {
    if (!flight.fly_safe(flight.body_for_camera({w.x(), w.y(), cruise_cam_z}, 0, 0))) continue;
    look();
    ++flown;
  }
  return flown;
}

std::optional<BodyPose> Mission::Impl::safe_view(const Eigen::Vector3d& p, double height,
                                                 const std::vector<double>& yaws, std::string* why,
                                                 double max_offset_m, double* chosen,
                                                 const std::vector<BodyPose>* skip) const {
  const double top = std::max(height, cruise_cam_z - p.z());
  std::vector<Eigen::Vector2d> offsets{Eigen::Vector2d::Zero()};
  for (double r = 0.05; r <= max_offset_m + 1e-9; r += 0.05)
    for (int k = 0; k < 8; ++k) offsets.emplace_back(r * std::cos(k * kPi / 4), r * std::sin(k * kPi / 4));
  bool first = true;
  for (double h = height;; h = std::min(top, h + 0.15)) {
    for (const auto& o : offsets)
      for (double yaw : yaws) {
        BodyPose b = flight.body_for_camera(p + Eigen::Vector3d(o.x(), o.y(), h), yaw, 0);
        if (skip && std::any_of(skip->begin(), skip->end(), [&](const BodyPose& s) {
              return (s.p - b.p).norm() < 1e-6 && std::abs(s.yaw - b.yaw) < 1e-6;
            }))
          continue;
        std::string u = flight.unsafe(b);
        if (u.empty()) {
          if (chosen) *chosen = h;
          return b;
        }
        if (first && why) *why = u;
        first = false;
      }
    if (h >= top) break;
  }
  return std::nullopt;
}

FlightResult Mission::Impl::fly_view(const Eigen::Vector3d& p, double& height,
                                     const std::vector<double>& yaws) {
  std::string why;
  double h = height;
  auto b = safe_view(p, height, yaws, &why, 0.10, &h);
  if (cfg.flight.use_map && (!b || h > height + 1e-6)) {
    // The space around the object may not have been seen low enough (a corner of the room, the shadow of
    // furniture): look from straight above it at the scan altitude first, then search again.
    const BodyPose above = flight.body_for_camera({p.x(), p.y(), cruise_cam_z}, drone.setpoint().yaw, 0);
    if (flight.fly_safe(above)) {
      look();
      h = height;
      b = safe_view(p, height, yaws, &why, 0.10, &h);
    }
  }
  if (!b) return {false, "no free view pose up to the scan altitude; asked-for pose: " + why};
  std::vector<BodyPose> refused;
  FlightResult first;
  for (int attempt = 0; attempt < 3 && b; ++attempt) {
    FlightResult f = flight.fly_safe(*b);
    if (f) {
      height = h;
      return f;
    }
    if (attempt == 0) first = f;
    refused.push_back(*b);
    std::string ignored;
    b = safe_view(p, height, yaws, &ignored, 0.10, &h, &refused);
  }
  return first;
}

Mission::Impl::Step Mission::Impl::scan_next() {
  if (window >= scan.windows.size()) return {Outcome::NoneLeft, "last window scanned"};
  const auto& w = scan.windows[window];
  if (auto f = flight.fly_safe(window_pose(window)); !f) {
    ++window;
    opened_in_window = 0;
    return {Outcome::Skipped, fmt("window %d/%d at (%.2f, %.2f) skipped: %s", int(window),
                                  int(scan.windows.size()), w.x(), w.y(), f.reason.c_str())};
  }
  return {Outcome::Next,
          fmt("window %d/%d at (%.2f, %.2f)", int(window) + 1, int(scan.windows.size()), w.x(), w.y())};
}

namespace {

// Whether two blobs of one image are parts of one object with something nearer the camera between them
// (a can seen past a shelf's edge): on the image line between their centres, every pixel that is in
// neither blob and has depth is nearer than both blobs by `margin_m`, and at least half of them have depth
// (a pixel without depth, as at the occluder's edge, says nothing). A pixel between them at their depth
// or beyond (the floor in a gap) says that nothing hides the gap: two objects.
bool hidden_between(const cv::Mat& depth, const Blob& a, const Blob& b, double za, double zb,
                    double margin_m) {
  const cv::Point pa(int(std::lround(a.center.x)), int(std::lround(a.center.y))),
      pb(int(std::lround(b.center.x)), int(std::lround(b.center.y)));
  const cv::Rect image(0, 0, depth.cols, depth.rows);
  if (!image.contains(pa) || !image.contains(pb) || a.contour.empty() || b.contour.empty()) return false;
  const double nearer = std::min(za, zb) - margin_m;
  int gap = 0, nearer_px = 0;
  cv::LineIterator it(depth, pa, pb, 8);
  for (int k = 0; k < it.count; ++k, ++it) {
    const cv::Point q = it.pos();
    const cv::Point2f qf(float(q.x), float(q.y));
    if (cv::pointPolygonTest(a.contour, qf, false) >= 0 || cv::pointPolygonTest(b.contour, qf, false) >= 0)
      continue;
    const float z = depth.at<float>(q);
    ++gap;
    if (!(std::isfinite(z) && z > 0)) continue;  // no depth (the edge of the occluder): says nothing
    if (z >= nearer) return false;
    ++nearer_px;
  }
  return nearer_px > 0 && 2 * nearer_px >= gap;
}

}  // namespace

// Every blob centre in view joins the track that holds it or opens one; the nearest track not yet
// processed is opened. A blob cut by the image border or merged from several parts may lie anywhere on the
// object: its bound is the object's half extent, not its radius.
Mission::Impl::Step Mission::Impl::detect() {
  View v = perceive(per.detect());
  const auto* blobs = output<Blobs>(v.out, "blobs");
  const auto* pts = output<Points>(v.out, "points");
  std::vector<int> fresh;
  int seen = 0, known = 0, large = 0, parts_of_one = 0;
  double largest_m = 0;
  if (blobs && pts) {
    std::vector<Detection> ds;
    std::vector<std::size_t> blob_of;  // the blob of each detection
    const Eigen::Isometry3d T_camera_world = v.T_est_camera.inverse();
    for (std::size_t i = 0; i < pts->xyz.size(); ++i) {
      if (!pts->valid.empty() && !pts->valid[i]) continue;
      if (i < blobs->items.size() && blobs->items[i].parts == 1 && cfg.max_region_m > 0) {
        // One connected region of the object's colour wider than any object (a reddish table top): never a
        // candidate. The part in view is a lower bound of its size, whether or not the border cuts it. A
        // blob merged from parts may be two objects near each other: it stays a candidate.
        const cv::Rect& bb = blobs->items[i].bbox;
        const double across = std::max(bb.width, bb.height) * (T_camera_world * pts->xyz[i]).z() / camera.fx;
        if (across > cfg.max_region_m) {
          ++large, largest_m = std::max(largest_m, across);
          continue;
        }
      }
      const bool whole =
          i < blobs->items.size() && !blobs->items[i].touches_border && blobs->items[i].parts == 1;
      ds.push_back(detection(pts->xyz[i], v, whole ? cfg.object_radius_m : cfg.object_half_extent_m));
      blob_of.push_back(i);
    }
    seen = int(ds.size());
    // One to one within the image: a red can beside a refused red ball is not the ball seen again. But a
    // blob left without a track, held by the gate of a track that another blob of this image took, is a
    // part of that object when only something nearer separates the two (the can behind a shelf's edge).
    std::vector<int> ks = memory.associate_view(ds);
    for (std::size_t i = 0; i < ds.size(); ++i) {
      if (ks[i] >= 0 || blob_of[i] >= blobs->items.size()) continue;
      for (std::size_t j = 0; j < ds.size(); ++j) {
        if (ks[j] < 0 || j == i || blob_of[j] >= blobs->items.size()) continue;
        if (memory.gate_margin(memory.track(ks[j]), ds[i]) < 0) continue;
        const double zi = (T_camera_world * ds[i].p).z(), zj = (T_camera_world * ds[j].p).z();
        if (!hidden_between(v.frame.depth, blobs->items[blob_of[i]], blobs->items[blob_of[j]], zi, zj,
                            cfg.occluder_margin_m))
          continue;
        ks[i] = ks[j];
        ++parts_of_one;
        break;
      }
    }
    for (std::size_t i = 0; i < ds.size(); ++i) {
      int k = ks[i];
      if (k >= 0 && memory.track(k).closed()) {
        ++known;
        continue;
      }
      k = k >= 0 ? (memory.fuse(k, ds[i]), k) : memory.add(ds[i]);
      if (std::find(fresh.begin(), fresh.end(), k) == fresh.end()) fresh.push_back(k);
    }
  }
  const std::string hidden =
      parts_of_one ? fmt("; %d blob(s) the part of another's object seen past something nearer", parts_of_one)
                   : std::string();
  const std::string notes =
      hidden +
      (large
           ? fmt("; %d blob(s) wider than any object (%.2f m across > max_region_m %.2f): furniture or floor "
                 "of the object's colour, not candidates",
                 large, largest_m, cfg.max_region_m)
           : std::string());
  if (fresh.empty() || opened_in_window >= cfg.max_objects_per_window) {
    std::string why =
        !fresh.empty()
            ? fmt("%d object(s) opened at this window, the most one window opens", opened_in_window)
        : !blobs || blobs->items.empty()
            ? "no blob" + (blobs && !blobs->reason.empty() ? " (" + blobs->reason + ")" : std::string())
        : seen == 0 && large > 0
            ? "no candidate" + notes
            : fmt("%d blob(s), all of objects processed before (%d)", seen, known) + notes;
    ++window;
    opened_in_window = 0;
    return {Outcome::NoneLeft, why};
  }
  const Eigen::Vector3d here = drone.setpoint().p;
  auto dist = [&](int k) { return (memory.track(k).p - here).head<2>().norm(); };
  std::sort(fresh.begin(), fresh.end(), [&](int a, int b) { return dist(a) < dist(b); });
  ++opened_in_window;
  open_object(fresh.front());
  return {Outcome::Found,
          fmt("%d new object(s) in view; nearest: track %d at %s (%d view(s))", int(fresh.size()), cur_track,
              vec3(target).c_str(), memory.track(cur_track).views) +
              notes};
}

std::string Mission::Impl::other_track_reason(const Eigen::Vector3d& p, int k, bool in_front) const {
  const Track& t = memory.track(k);
  auto where = [&](const std::string& of) {
    return in_front ? "in front of " + of + " or beside it" : "beside " + of;
  };
  return t.closed() ? fmt("the cylinder in view at %s is track %d, %s before: an object processed before ",
                          vec3(p).c_str(), k, to_string(t.status)) +
                          where("track " + std::to_string(cur_track))
                    : fmt("the cylinder in view at %s is track %d (seen at %s, not processed yet), not track "
                          "%d: another object ",
                          vec3(p).c_str(), k, vec3(t.p).c_str(), cur_track) +
                          where("it");
}

Mission::Impl::Step Mission::Impl::approach() {
  const double yaw = drone.setpoint().yaw;
  if (auto f = fly_view(target, view_height, {yaw, yaw + kPi / 4, yaw - kPi / 4}); !f)
    return refuse("no safe pose above the object: " + f.reason);
  return {Outcome::Next, fmt("camera %.2f m above the blob at %s", view_height, vec3(target).c_str())};
}

Mission::Impl::Step Mission::Impl::classify() {
  // The back-projected blob centre in this view (the blob nearest the image centre).
  View d = perceive(per.detect());
  if (const auto* pts = output<Points>(d.out, "points"); pts) {
    const auto* blobs = output<Blobs>(d.out, "blobs");
    double best = 1e18;
    for (std::size_t i = 0; blobs && i < pts->xyz.size() && i < blobs->items.size(); ++i) {
      if (!pts->valid.empty() && !pts->valid[i]) continue;
      cv::Point2d c = blobs->items[i].center - cv::Point2d(camera.cx, camera.cy);
      if (c.dot(c) < best) best = c.dot(c), cur.blob_center = pts->xyz[i], cur.have_blob = true;
    }
  }
  View v = perceive(per.top());
  const auto* cls = output<BlobClass>(v.out, "class");
  const auto* ver = output<Verdict>(v.out, "verdict");
  const auto* cen = output<WorldPoint>(v.out, "centroid");
  const auto* g = output<gf::Grasp>(v.out, "grasp");
  if (cen && cen->valid) {
    // Seen from close: if this is an object processed before (its scan detection was off), leave it.
    if (const int k = processed_track_at(cen->p, v); k >= 0)
      return refuse(fmt("the object in view at %s is track %d, %s before (%s)", vec3(cen->p).c_str(), k,
                        to_string(memory.track(k).status), memory.track(k).reason.c_str()));
    memory.fuse(cur_track, detection(cen->p, v, cfg.object_radius_m));
    target = cen->p;
    identify(cen->p);
    if (!cur.have_initial) cur.initial_centroid = cen->p, cur.have_initial = true;
  } else if (cur.have_blob) {
    identify(cur.blob_center);
  }
  std::string cname = cls ? to_string(cls->kind) : "unknown";
  overlay(v, "classify", "classify: " + cname + (ver && !ver->ok ? " | verify: " + ver->reason : ""));
  if (ver && !ver->ok) return retry(State::Classify, "verify refused: " + ver->reason);
  if (!cls || cls->kind == BlobClass::Unknown)
    return retry(State::Classify, "class unknown" + (cls ? ": " + cls->reason : std::string()));
  if (cls->kind == BlobClass::Lying) {
    if (!g || g->mode != gf::Grasp::Top)
      return retry(State::Classify, "no top grasp: " + (g ? g->reason : std::string("no plan")));
    plan = *g;
    target = g->point;
    return {Outcome::Lying,
            fmt("lying (circularity %.2f); cylinder yaw %.1f deg", cls->circularity, g->yaw_deg)};
  }
  return {Outcome::Standing, fmt("standing (circularity %.2f)", cls->circularity)};
}

}  // namespace gf::mission
