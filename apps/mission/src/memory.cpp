#include "graspflow/mission/memory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gf::mission {

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::Seen:
      return "seen";
    case TrackStatus::Open:
      return "open";
    case TrackStatus::Grasped:
      return "grasped";
    case TrackStatus::Refused:
      return "refused";
  }
  return "?";
}

double pose_sigma_m(const DroneModel& m, double lever_m) {
  const double floor = ObjectMemory::kDepthFloorM;
  if (m.odometry == Odometry::Perfect) return floor;
  const double delay = m.v_max_mps * m.odom_delay_ms * 1e-3;
  const double yaw = lever_m * m.odom_yaw_sigma_deg * 3.14159265358979323846 / 180.0;
  return std::sqrt(floor * floor + m.odom_sigma_m * m.odom_sigma_m + delay * delay + yaw * yaw);
}

ObjectMemory::Fit ObjectMemory::fit(const Track& t, const Detection& d) const {
  auto one = [&](const Eigen::Vector3d& p, double var, double bias) {
    const double dist = (p - d.p).head<2>().norm();
    const double width = kGate * std::sqrt(var + d.sigma_m * d.sigma_m) + bias + d.bias_m;
    return Fit{width - dist, dist / width, dist};
  };
  Fit best = one(t.p, t.var, t.bias_m);
  for (const Detection& s : t.seen) {
    const Fit f = one(s.p, s.sigma_m * s.sigma_m, s.bias_m);
    best.margin = std::max(best.margin, f.margin);
    best.score = std::min(best.score, f.score);
    best.dist = std::min(best.dist, f.dist);
  }
  return best;
}

double ObjectMemory::gate_margin(const Track& t, const Detection& d) const {
  return fit(t, d).margin;
}

int ObjectMemory::associate(const Detection& d) const {
  int best = -1;
  double best_score = std::numeric_limits<double>::infinity();
  for (const Track& t : tracks_) {
    const Fit f = fit(t, d);
    if (f.margin < 0) continue;
    if (f.score < best_score) best_score = f.score, best = t.id;  // nearest, normalized by the gate's width
  }
  return best;
}

std::vector<int> ObjectMemory::associate_view(const std::vector<Detection>& ds) const {
  struct Pair {
    double dist;
    int det, track;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < ds.size(); ++i)
    for (const Track& t : tracks_) {
      const Fit f = fit(t, ds[i]);
      if (f.margin >= 0) pairs.push_back({f.dist, int(i), t.id});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.dist != b.dist ? a.dist < b.dist : a.det != b.det ? a.det < b.det : a.track < b.track;
  });
  std::vector<int> out(ds.size(), -1);
  std::vector<char> taken(tracks_.size(), 0);
  for (const Pair& p : pairs) {
    if (out[std::size_t(p.det)] >= 0 || taken[std::size_t(p.track)]) continue;
    out[std::size_t(p.det)] = p.track;
    taken[std::size_t(p.track)] = 1;
  }
  return out;
}

int ObjectMemory::observe(const Detection& d) {
  int k = associate(d);
  if (k >= 0) {
    fuse(k, d);
    return k;
  }
  return add(d);
}

int ObjectMemory::add(const Detection& d) {
  Track t;
  t.id = int(tracks_.size());
  t.p = d.p;
  t.var = d.sigma_m * d.sigma_m;
  t.bias_m = d.bias_m;
  t.views = 1;
  t.seen.push_back(d);
  tracks_.push_back(t);
  return t.id;
}

void ObjectMemory::fuse(int id, const Detection& d) {
  Track& t = tracks_.at(std::size_t(id));
  const double wt = 1.0 / t.var, wd = 1.0 / (d.sigma_m * d.sigma_m);
  const double z = d.p.z();
  t.p = (wt * t.p + wd * d.p) / (wt + wd);
  t.p.z() = z;
  t.bias_m = (wt * t.bias_m + wd * d.bias_m) / (wt + wd);
  t.var = 1.0 / (wt + wd);
  ++t.views;
  t.seen.push_back(d);
}

void ObjectMemory::open(int id) {
  Track& t = tracks_.at(std::size_t(id));
  if (t.closed())
    throw std::logic_error("object memory: track " + std::to_string(id) + " is closed (" + t.reason +
                           "); it is never opened again");
  t.status = TrackStatus::Open;
  ++t.attempts;
}

void ObjectMemory::close(int id, TrackStatus status, const std::string& reason) {
  Track& t = tracks_.at(std::size_t(id));
  if (t.closed()) throw std::logic_error("object memory: track " + std::to_string(id) + " closed twice");
  if (status != TrackStatus::Grasped && status != TrackStatus::Refused)
    throw std::logic_error("object memory: a track closes as grasped or refused");
  t.status = status;
  t.reason = reason;
  ++closed_;
}

}  // namespace gf::mission
