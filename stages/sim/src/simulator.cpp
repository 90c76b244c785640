// Ray caster: every primitive is moved into the camera frame once per frame, so each ray starts at the
// origin and has direction d = (dx[u], dy[v], 1); the ray parameter of a hit is then its depth.
#include "graspflow/stages/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "graspflow/stages/sim/camera_path.hpp"

namespace gf::sim {

namespace {

constexpr double kEps = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();

uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// xoshiro256+ with Box-Muller normals: fast, seeded, identical on every platform.
class Rng {
 public:
  Rng(uint64_t seed, int64_t t_ns, uint64_t salt) {
    uint64_t x = seed ^ (uint64_t(t_ns) * 0xD1B54A32D192ED03ull) ^ (salt * 0xABC98388FB8FAC03ull);
    for (auto& v : s_) v = splitmix64(x);
  }
  uint64_t next() {
    const uint64_t r = s_[0] + s_[3], t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = (s_[3] << 45) | (s_[3] >> 19);
    return r;
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  // N(0, 1) from a 65536-entry table of normal quantiles: 16 random bits per sample, 4 per next().
  float table_normal() {
    if (bits_left_ == 0) {
      bits_ = next();
      bits_left_ = 4;
    }
    --bits_left_;
    const float z = normal_table()[bits_ & 0xFFFF];
    bits_ >>= 16;
    return z;
  }
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 1.0 - uniform(), u2 = uniform();
    double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  // Quantiles (i + 0.5) / 65536 of N(0, 1) (Acklam's inverse CDF, 1e-9 relative), rescaled to unit variance.
  static const std::vector<float>& normal_table() {
    static const std::vector<float> table = [] {
      const int n = 65536;
      std::vector<double> q(n);
      for (int i = 0; i < n; ++i) q[std::size_t(i)] = inverse_normal_cdf((i + 0.5) / n);
      double var = 0;
      for (double x : q) var += x * x;
      const double k = 1.0 / std::sqrt(var / n);
      std::vector<float> t(n);
      for (int i = 0; i < n; ++i) t[std::size_t(i)] = float(q[std::size_t(i)] * k);
      return t;
    }();
    return table;
  }
  static double inverse_normal_cdf(double p) {
    static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                               1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
    static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                               6.680131188771972e+01, -1.328068155288572e+01};
    static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                               -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
    static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                               3.754408661907416e+00};
    const double lo = 0.02425;
    if (p < lo) {
      double q = std::sqrt(-2 * std::log(p));
      return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
             ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    }
    if (p > 1 - lo) return -inverse_normal_cdf(1 - p);
    double q = p - 0.5, r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
           (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }

  uint64_t s_[4];
  uint64_t bits_ = 0;
  int bits_left_ = 0;
  double spare_ = 0;
  bool has_spare_ = false;
};

Eigen::Matrix3d yaw_matrix(double yaw_deg) {
  return Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace

double KinectModel::quantize(double z) const {
  double fb = disparity_focal_px * baseline_m;
  double d = std::round(fb / z / disparity_step_px) * disparity_step_px;
  return d > 0 ? fb / d : z;
}

// One primitive in the camera frame, with what its intersection needs precomputed.
struct Simulator::Prim {
  enum Kind { Cylinder, Box, Sphere, Ellipsoid } kind = Box;
  int32_t id = 0;
  Eigen::Vector3d color;               // 0-255, times intensity
  int u0 = 0, u1 = 0, v0 = 0, v1 = 0;  // image rectangle [u0, u1) x [v0, v1) the primitive may cover
  Eigen::Vector3d c;                   // centre
  Eigen::Vector3d o;  // ray origin relative to the centre (-c), in the camera frame (box: box frame)
  Eigen::Vector3d a;  // cylinder, ellipsoid axis
  Eigen::Matrix3d box_from_cam;  // box only
  Eigen::Vector3d half;          // box half extents
  double r = 0, h = 0;           // radius, half length
  double oa = 0, C = 0;          // cylinder: o.a, o.o - oa^2 - r^2; sphere: o.o - r^2
  double s = 1;                  // ellipsoid: r / h, which scales the axial coordinate onto a sphere
};

Simulator::Simulator(World world, uint64_t seed) : world_(std::move(world)), seed_(seed) {
  if (world_.light.direction.norm() > 0) world_.light.direction.normalize();
  const auto& c = world_.camera;
  dx_.resize(std::size_t(c.width));
  dy_.resize(std::size_t(c.height));
  for (int u = 0; u < c.width; ++u) dx_[std::size_t(u)] = (u - c.cx) / c.fx;
  for (int v = 0; v < c.height; ++v) dy_[std::size_t(v)] = (v - c.cy) / c.fy;
  cos_.assign(std::size_t(c.width) * std::size_t(c.height), 1.0f);
  border_.assign(cos_.size(), 0);
}

gf::Camera Simulator::camera() const {
  gf::Camera cam;
  const auto& c = world_.camera;
  cam.width = c.width;
  cam.height = c.height;
  cam.fx = c.fx;
  cam.fy = c.fy;
  cam.cx = c.cx;
  cam.cy = c.cy;
  cam.depth_scale = 5000;
  cam.T_body_camera = down_looking_mount();
  return cam;
}

// Fresh 640x480 buffers cost more page faults than the whole ray cast, so frames come from a small pool:
// a slot is reused once nobody but the pool holds its images (every cv::Mat header released).
void Simulator::acquire_buffers(Frame& f) {
  const int W = world_.camera.width, H = world_.camera.height;
  auto free_slot = [](const std::array<cv::Mat, 3>& s) {
    for (const auto& m : s)
      if (!m.u || m.u->refcount != 1) return false;
    return true;
  };
  std::array<cv::Mat, 3>* slot = nullptr;
  for (auto& s : pool_)
    if (free_slot(s)) {
      slot = &s;
      break;
    }
  if (!slot && pool_.size() < kPoolSize) {
    pool_.push_back({cv::Mat(H, W, CV_8UC3), cv::Mat(H, W, CV_32FC1), cv::Mat(H, W, CV_32SC1)});
    slot = &pool_.back();
  }
  if (slot) {
    f.rgb = (*slot)[0];
    f.depth = (*slot)[1];
    f.object_ids = (*slot)[2];
  } else {
    f.rgb.create(H, W, CV_8UC3);
    f.depth.create(H, W, CV_32FC1);
    f.object_ids.create(H, W, CV_32SC1);
  }
}

Frame Simulator::render(const Eigen::Isometry3d& T, int64_t t_ns) {
  const auto& cam = world_.camera;
  Frame f = draw(T, t_ns, cam.depth_noise == DepthNoise::Kinect);
  add_noise(f, t_ns);
  double jitter_ms = 0;
  if (cam.depth_jitter_ms > 0) {
    Rng rng(seed_, t_ns, 3);
    jitter_ms = cam.depth_jitter == JitterKind::Gaussian ? cam.depth_jitter_ms * rng.normal()
                                                         : cam.depth_jitter_ms * (2 * rng.uniform() - 1);
  }
  f.depth_ts_ns = t_ns + std::llround((cam.depth_delay_ms + jitter_ms) * 1e6);
  return f;
}

Frame Simulator::render_exact(const Eigen::Isometry3d& T, int64_t t_ns) {
  Frame f = draw(T, t_ns, false);
  f.depth_ts_ns = t_ns + std::llround(world_.camera.depth_delay_ms * 1e6);
  return f;
}

Frame Simulator::draw(const Eigen::Isometry3d& T, int64_t t_ns, bool need_cos) {
  const int W = world_.camera.width, H = world_.camera.height;
  Frame f;
  acquire_buffers(f);
  f.rgb_ts_ns = t_ns;
  f.T_world_camera = T;

  const Eigen::Matrix3d Rcw = T.linear().transpose();
  const Eigen::Vector3d tw = T.translation();
  const Eigen::Vector3d L = Rcw * world_.light.direction;  // the way light travels, camera frame
  const double amb = world_.light.ambient, gain = world_.light.intensity;
  auto shade = [&](const Eigen::Vector3d& base, double lambert, uint8_t* px) {
    double k = gain * (amb + (1.0 - amb) * std::max(0.0, lambert));
    for (int i = 0; i < 3; ++i) px[i] = uint8_t(std::clamp(std::lround(base[i] * k), 0l, 255l));
  };

  // Floor z = 0: the world z of camera-frame direction d is r3.d, so the hit is at t = -tz / (r3.d).
  {
    const Eigen::Vector3d r3 = T.linear().row(2).transpose();
    const double tz = tw.z();
    const Eigen::Vector3d fc(world_.floor.color[0], world_.floor.color[1], world_.floor.color[2]);
    const Eigen::Vector3d n_up(0, 0, tz >= 0 ? 1.0 : -1.0);  // the side the camera sees
    uint8_t floor_px[3];
    shade(fc, -n_up.dot(world_.light.direction), floor_px);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int v = 0; v < H; ++v) {
      float* dp = f.depth.ptr<float>(v);
      int32_t* ip = f.object_ids.ptr<int32_t>(v);
      uint8_t* cp = f.rgb.ptr<uint8_t>(v);
      float* cosp = cos_.data() + std::size_t(v) * std::size_t(W);
      const double dyv = dy_[std::size_t(v)], base = r3.y() * dyv + r3.z(), dyy1 = dyv * dyv + 1.0;
      for (int u = 0; u < W; ++u) {
        const double dxu = dx_[std::size_t(u)];
        const double denom = r3.x() * dxu + base;
        const double t = -tz / denom;
        if (t > kEps && std::isfinite(t)) {
          dp[u] = float(t);
          ip[u] = kFloorId;
          cp[3 * u] = floor_px[0];
          cp[3 * u + 1] = floor_px[1];
          cp[3 * u + 2] = floor_px[2];
          if (need_cos) cosp[u] = float(std::abs(denom) / std::sqrt(dxu * dxu + dyy1));
        } else {
          dp[u] = nan;
          ip[u] = kNothingId;
          cp[3 * u] = cp[3 * u + 1] = cp[3 * u + 2] = 0;
        }
      }
    }
  }

  // Primitives into the camera frame, each with the image rectangle its bounding box projects to.
  std::vector<Prim> prims;
  prims.reserve(world_.shelves.size() + world_.objects.size());
  auto place = [&](Prim& p, const Eigen::Vector3d& center_w, const Eigen::Matrix3d& axes_w,
                   const Eigen::Vector3d& half) {
    p.c = Rcw * (center_w - tw);
    const Eigen::Matrix3d axes = Rcw * axes_w;
    double umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
    bool behind = false;
    for (int k = 0; k < 8; ++k) {
      Eigen::Vector3d q = p.c;
      for (int i = 0; i < 3; ++i) q += ((k >> i) & 1 ? 1.0 : -1.0) * half[i] * axes.col(i);
      if (q.z() < 1e-6) {
        behind = true;
        break;
      }
      double u = world_.camera.fx * q.x() / q.z() + world_.camera.cx;
      double v = world_.camera.fy * q.y() / q.z() + world_.camera.cy;
      umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    }
    if (behind) {
      p.u0 = p.v0 = 0, p.u1 = W, p.v1 = H;
    } else {
      p.u0 = int(std::clamp(std::floor(umin) - 1, 0.0, double(W)));
      p.u1 = int(std::clamp(std::ceil(umax) + 2, 0.0, double(W)));
      p.v0 = int(std::clamp(std::floor(vmin) - 1, 0.0, double(H)));
      p.v1 = int(std::clamp(std::ceil(vmax) + 2, 0.0, double(H)));
    }
    if (p.u0 < p.u1 && p.v0 < p.v1) prims.push_back(p);
  };
  auto add_box = [&](int32_t id, const Color& col, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                     double yaw_deg) {
    Prim p;
    p.kind = Prim::Box;
    p.id = id;
    p.color = Eigen::Vector3d(col[0], col[1], col[2]);
    const Eigen::Matrix3d Rw = yaw_matrix(yaw_deg);
    p.half = 0.5 * size;
    p.box_from_cam = (Rcw * Rw).transpose();
    p.o = -(p.box_from_cam * (Rcw * (center - tw)));
    place(p, center, Rw, p.half);
  };
  for (std::size_t k = 0; k < world_.shelves.size(); ++k) {
    const Shelf& s = world_.shelves[k];
    add_box(shelf_id(int(k)), s.color, s.center, s.size, s.yaw_deg);
  }
  for (std::size_t i = 0; i < world_.objects.size(); ++i) {
    const Object& o = world_.objects[i];
    if (o.shape == Shape::Box) {
      add_box(int32_t(i), o.color, o.position, o.size, o.yaw_deg);
      continue;
    }
    Prim p;
    p.id = int32_t(i);
    p.color = Eigen::Vector3d(o.color[0], o.color[1], o.color[2]);
    p.r = o.radius;
    const Eigen::Vector3d cc = Rcw * (o.position - tw);
    p.o = -cc;
    if (o.shape == Shape::Sphere) {
      p.kind = Prim::Sphere;
      p.C = p.o.squaredNorm() - p.r * p.r;
      place(p, o.position, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(p.r));
    } else {
      p.kind = o.shape == Shape::Ellipsoid ? Prim::Ellipsoid : Prim::Cylinder;
      const Eigen::Vector3d aw = object_axis(o);
      p.a = Rcw * aw;
      p.h = 0.5 * o.length;
      p.oa = p.o.dot(p.a);
      p.C = p.o.squaredNorm() - p.oa * p.oa - p.r * p.r;
      p.s = p.h > 0 ? p.r / p.h : 1;
      Eigen::Matrix3d axes;
      axes.col(0) = aw;
      axes.col(1) = aw.unitOrthogonal();
      axes.col(2) = aw.cross(axes.col(1));
      place(p, o.position, axes, Eigen::Vector3d(p.h, p.r, p.r));
    }
  }

  // Closed-form intersections; each returns the nearest t > 0 and the outward normal (camera frame).
  auto hit_cylinder = [](const Prim& p, const Eigen::Vector3d& d, double& t, Eigen::Vector3d& n) {
    const double da = d.dot(p.a), od = p.o.dot(d), A = d.squaredNorm() - da * da, B = od - p.oa * da;
    double best = kInf;
    int which = 0;  // 0 side, +1 / -1 cap
    if (A > 1e-14) {
      const double disc = B * B - A * p.C;
      if (disc >= 0) {
        const double sq = std::sqrt(disc);
        const double t1 = (-B - sq) / A;
        if (t1 > kEps && std::abs(p.oa + t1 * da) <= p.h) {
          best = t1;
        } else {
          const double t2 = (-B + sq) / A;
          if (t2 > kEps && std::abs(p.oa + t2 * da) <= p.h) best = t2;
        }
      }
    }
    if (std::abs(da) > 1e-14) {
      for (int s = -1; s <= 1; s += 2) {
        const double tc = (s * p.h - p.oa) / da;
        if (tc > kEps && tc < best && (p.o + tc * d).squaredNorm() - p.h * p.h <= p.r * p.r) {
          best = tc;
          which = s;
        }
      }
    }
    if (best == kInf) return false;
    t = best;
    if (which == 0) {
      const Eigen::Vector3d w = p.o + t * d;
      n = (w - w.dot(p.a) * p.a) / p.r;
    } else {
      n = double(which) * p.a;
    }
    return true;
  };
  auto hit_box = [](const Prim& p, const Eigen::Vector3d& d, double& t, Eigen::Vector3d& n) {
    const Eigen::Vector3d db = p.box_from_cam * d;
    double tmin = -kInf, tmax = kInf;
    int axis = -1;
    double sign = 1;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(db[i]) < 1e-15) {
        if (std::abs(p.o[i]) > p.half[i]) return false;
        continue;
      }
      const double inv = 1.0 / db[i];
      double t0 = (-p.half[i] - p.o[i]) * inv, t1 = (p.half[i] - p.o[i]) * inv;
      if (t0 > t1) std::swap(t0, t1);
      if (t0 > tmin) {
        tmin = t0;
        axis = i;
        sign = db[i] > 0 ? -1.0 : 1.0;
      }
      tmax = std::min(tmax, t1);
      if (tmin > tmax) return false;
    }
    if (axis < 0 || tmin <= kEps) return false;  // behind, or the camera is inside the box
    t = tmin;
    n = sign * p.box_from_cam.row(axis).transpose();
    return true;
  };
  auto hit_sphere = [](const Prim& p, const Eigen::Vector3d& d, double& t, Eigen::Vector3d& n) {
    const double A = d.squaredNorm(), B = p.o.dot(d), disc = B * B - A * p.C;
    if (disc < 0) return false;
    const double t1 = (-B - std::sqrt(disc)) / A;
    if (t1 <= kEps) return false;
    t = t1;
    n = (p.o + t * d) / p.r;
    return true;
  };

  // An ellipsoid of circular cross-section: scaling the axial coordinate by s = r / h makes it the sphere of
  // radius r; the normal is the gradient of |w_perp|^2 / r^2 + (w.a)^2 / h^2.
  auto hit_ellipsoid = [](const Prim& p, const Eigen::Vector3d& d, double& t, Eigen::Vector3d& n) {
    const Eigen::Vector3d O = p.o + (p.s - 1) * p.oa * p.a, D = d + (p.s - 1) * d.dot(p.a) * p.a;
    const double A = D.squaredNorm(), B = O.dot(D), disc = B * B - A * (O.squaredNorm() - p.r * p.r);
    if (disc < 0 || A < 1e-14) return false;
    const double t1 = (-B - std::sqrt(disc)) / A;
    if (t1 <= kEps) return false;
    t = t1;
    const Eigen::Vector3d w = p.o + t * d;
    const double wa = w.dot(p.a);
    n = ((w - wa * p.a) / (p.r * p.r) + wa / (p.h * p.h) * p.a).normalized();
    return true;
  };

  auto raster = [&](const Prim& p, auto&& hit) {
    for (int v = p.v0; v < p.v1; ++v) {
      float* dp = f.depth.ptr<float>(v);
      int32_t* ip = f.object_ids.ptr<int32_t>(v);
      uint8_t* cp = f.rgb.ptr<uint8_t>(v);
      float* cosp = cos_.data() + std::size_t(v) * std::size_t(W);
      const double dyv = dy_[std::size_t(v)];
      for (int u = p.u0; u < p.u1; ++u) {
        const Eigen::Vector3d d(dx_[std::size_t(u)], dyv, 1.0);
        double t;
        Eigen::Vector3d n;
        if (!hit(p, d, t, n) || t >= double(dp[u])) continue;  // NaN depth (nothing) compares false: drawn
        const double nd = n.dot(d);
        if (nd > 0) n = -n;  // the side facing the camera
        dp[u] = float(t);
        ip[u] = p.id;
        shade(p.color, -n.dot(L), cp + 3 * u);
        if (need_cos) cosp[u] = float(std::abs(nd) / d.norm());
      }
    }
  };
  for (const Prim& p : prims) {
    if (p.kind == Prim::Cylinder) raster(p, hit_cylinder);
    if (p.kind == Prim::Box) raster(p, hit_box);
    if (p.kind == Prim::Sphere) raster(p, hit_sphere);
    if (p.kind == Prim::Ellipsoid) raster(p, hit_ellipsoid);
  }
  return f;
}

void Simulator::add_noise(Frame& f, int64_t t_ns) {
  const auto& cam = world_.camera;
  const int W = cam.width, H = cam.height;
  if (cam.depth_noise == DepthNoise::Kinect) {
    // Borders first, on the exact depth: both pixels of a 4-neighbour pair on different surfaces with a
    // depth jump (or one seeing nothing) lose their depth.
    std::fill(border_.begin(), border_.end(), uint8_t(0));
    const double jump = kinect_.edge_jump_m;
    auto pair = [&](int i, int j, float zi, float zj) {
      if (std::isnan(zi) != std::isnan(zj) || std::abs(double(zi) - double(zj)) > jump)
        border_[std::size_t(i)] = border_[std::size_t(j)] = 1;
    };
    for (int v = 0; v < H; ++v) {
      const float* z = f.depth.ptr<float>(v);
      const float* zd = v + 1 < H ? f.depth.ptr<float>(v + 1) : nullptr;
      const int32_t* id = f.object_ids.ptr<int32_t>(v);
      const int32_t* idd = v + 1 < H ? f.object_ids.ptr<int32_t>(v + 1) : nullptr;
      for (int u = 0; u < W; ++u) {
        const int i = v * W + u;
        if (u + 1 < W && id[u] != id[u + 1]) pair(i, i + 1, z[u], z[u + 1]);
        if (zd && id[u] != idd[u]) pair(i, i + W, z[u], zd[u]);
      }
    }
    Rng rng(seed_, t_ns, 1);
    const float cos_limit = float(std::cos(cam.grazing_limit_deg * M_PI / 180.0));
    const double zmin = cam.depth_range_m[0], zmax = cam.depth_range_m[1];
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int v = 0; v < H; ++v) {
      float* z = f.depth.ptr<float>(v);
      for (int u = 0; u < W; ++u) {
        if (std::isnan(z[u])) continue;
        const std::size_t i = std::size_t(v) * std::size_t(W) + std::size_t(u);
        const double zt = z[u];
        if (border_[i] || cos_[i] < cos_limit || zt < zmin || zt > zmax) {
          z[u] = nan;
          continue;
        }
        double zn = zt + kinect_.sigma_m(zt) * double(rng.table_normal());
        if (cam.depth_quantization) zn = kinect_.quantize(zn);
        z[u] = zn > 0 ? float(zn) : nan;
      }
    }
  }
  if (cam.rgb_noise > 0) {
    Rng rng(seed_, t_ns, 2);
    for (int v = 0; v < H; ++v) {
      uint8_t* c = f.rgb.ptr<uint8_t>(v);
      for (int k = 0; k < 3 * W; ++k)
        c[k] = uint8_t(std::clamp(std::lround(c[k] + cam.rgb_noise * double(rng.table_normal())), 0l, 255l));
    }
  }
}

std::optional<cv::Point2d> project(const gf::Camera& camera, const Eigen::Isometry3d& T_world_camera,
                                   const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d q = T_world_camera.inverse() * p_world;
  if (q.z() <= 1e-9) return std::nullopt;
  return cv::Point2d(camera.fx * q.x() / q.z() + camera.cx, camera.fy * q.y() / q.z() + camera.cy);
}

cv::Mat object_mask(const cv::Mat& object_ids, int32_t id) {
  cv::Mat m(object_ids.size(), CV_8UC1);
  for (int v = 0; v < object_ids.rows; ++v) {
    const int32_t* s = object_ids.ptr<int32_t>(v);
    uint8_t* d = m.ptr<uint8_t>(v);
    for (int u = 0; u < object_ids.cols; ++u) d[u] = s[u] == id ? 255 : 0;
  }
  return m;
}

}  // namespace gf::sim
