#include "graspflow/stages/geometry/support_cut.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "graspflow/stages/geometry/normals.hpp"
#include "graspflow/stages/geometry/pinhole.hpp"
#include "graspflow/stages/geometry/plane_fit.hpp"

namespace gf::geometry {

namespace {

constexpr double kPi = 3.14159265358979323846;

// A blob pixel with depth: its image coordinates and its camera-frame point.
struct Pixel {
  int u, v;  // image coordinates
  Eigen::Vector3d p;
};

// The inliers' span along their principal direction in the plane, between the 2nd and 98th percentiles.
double span_in_plane(const std::vector<Pixel>& px, const std::vector<std::size_t>& inl, const Plane& pl) {
  const Eigen::Vector3d e1 = pl.normal.unitOrthogonal(), e2 = pl.normal.cross(e1);
  std::vector<Eigen::Vector2d> q;
  q.reserve(inl.size());
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t k : inl) {
    q.emplace_back(px[k].p.dot(e1), px[k].p.dot(e2));
    mean += q.back();
  }
  mean /= double(q.size());
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const auto& x : q) C.noalias() += (x - mean) * (x - mean).transpose();
  const Eigen::Vector2d dir = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(C).eigenvectors().col(1);
  std::vector<double> t;
  t.reserve(q.size());
  for (const auto& x : q) t.push_back(x.dot(dir));
  const auto at = [&](double f) {
    auto it = t.begin() + std::ptrdiff_t(f * double(t.size() - 1));
    std::nth_element(t.begin(), it, t.end());
    return *it;
  };
  const double lo = at(0.02), hi = at(0.98);
  return hi - lo;
}

}  // namespace

SupportCut support_cut(const cv::Mat& mask, const Blobs& blobs, const cv::Mat& depth, const Camera& cam,
                       const SupportCutConfig& cfg) {
  require_mask_and_depth(mask, depth, "support_cut");
  SupportCut out;
  out.mask = mask;  // shared until a blob passes the gate, then copied once
  bool copied = false;
  const double cos_n = std::cos(cfg.normal_angle_deg * kPi / 180);
  // How near a support's plane its pixels lie at depth z (the Kinect's disparity step grows with z^2).
  const auto threshold = [&](double z) {
    return std::max(cfg.distance_threshold_m, cfg.distance_per_m2 * z * z);
  };
  NormalConfig ncfg;
  ncfg.normal_step_m = cfg.normal_step_m;
  for (std::size_t b = 0; b < blobs.items.size(); ++b) {
    const Blob& blob = blobs.items[b];
    // The gate, from the box and the median depth of about 100 mask pixels in it: most blobs stop here.
    const cv::Rect box = blob.bbox & cv::Rect(0, 0, mask.cols, mask.rows);
    if (box.area() == 0) continue;
    const int step = std::max(1, int(std::sqrt(double(box.area()) / 100)));
    std::vector<float> zs;
    for (int y = box.y; y < box.y + box.height; y += step) {
      const uchar* m = mask.ptr<uchar>(y);
      const float* z = depth.ptr<float>(y);
      for (int x = box.x; x < box.x + box.width; x += step)
        if (m[x] && std::isfinite(z[x]) && z[x] > 0) zs.push_back(z[x]);
    }
    if (zs.empty()) continue;
    std::nth_element(zs.begin(), zs.begin() + std::ptrdiff_t(zs.size() / 2), zs.end());
    const double z_med = zs[zs.size() / 2];
    if (std::max(box.width, box.height) * z_med / cam.fx <= cfg.max_object_m) continue;

    cv::Rect roi;
    const cv::Mat inside = blob_mask_roi(blob, mask.size(), roi);
    if (roi.area() == 0) continue;
    if (!copied) out.mask = mask.clone(), copied = true;
    // The blob's pixels with depth.
    std::vector<Pixel> all;
    for (int y = 0; y < roi.height; ++y) {
      const uchar* in = inside.ptr<uchar>(y);
      const uchar* m = mask.ptr<uchar>(roi.y + y);
      const float* z = depth.ptr<float>(roi.y + y);
      for (int x = 0; x < roi.width; ++x) {
        const int u = roi.x + x;
        if (!in[x] || !m[u] || !std::isfinite(z[u]) || z[u] <= 0) continue;
        all.push_back({u, roi.y + y, pixel_to_camera(u, roi.y + y, z[u], cam)});
      }
    }
    if (all.size() < 3) continue;

    // cleared: a support's; tried: on a plane fitted before, in a piece no larger than an object; band:
    // within the distance threshold of a support's plane.
    std::vector<char> cleared(all.size(), 0), tried(all.size(), 0), band(all.size(), 0);
    int cut_here = 0;
    cv::Mat index;  // roi pixel -> its entry in `all`; built the first time a piece needs it
    // Whether a piece meets a support cleared before in 3-D (within 2 cm of one of its pixels, 3 px
    // around): a side of the table meets its top along the edge, an object's top lies its height above.
    const auto meets_support = [&](const std::vector<std::size_t>& piece) {
      if (index.empty()) {
        index = cv::Mat(roi.size(), CV_32SC1, cv::Scalar(-1));
        for (std::size_t k = 0; k < all.size(); ++k)
          index.at<int>(all[k].v - roi.y, all[k].u - roi.x) = int(k);
      }
      for (std::size_t k : piece)
        for (int dv = -3; dv <= 3; ++dv)
          for (int du = -3; du <= 3; ++du) {
            const int x = all[k].u - roi.x + du, y = all[k].v - roi.y + dv;
            if (x < 0 || y < 0 || x >= roi.width || y >= roi.height) continue;
            const int q = index.at<int>(y, x);
            if (q >= 0 && cleared[std::size_t(q)] && (all[std::size_t(q)].p - all[k].p).norm() < 0.02)
              return true;
          }
      return false;
    };
    for (int round = 0; round < cfg.max_planes; ++round) {
      // The fit's sample: every stride-th pixel in u and v among those not cleared or tried yet.
      Points sample;
      for (std::size_t k = 0; k < all.size(); ++k)
        if (!cleared[k] && !tried[k] && all[k].u % cfg.stride_px == 0 && all[k].v % cfg.stride_px == 0) {
          sample.xyz.push_back(all[k].p);
        }
      PlaneConfig pc;
      pc.distance_threshold_m = threshold(z_med);
      pc.min_inliers = std::max(3, cfg.min_keep_px / (cfg.stride_px * cfg.stride_px));
      const Plane pl = fit_plane(sample, pc);
      if (!pl.valid) break;
      // The plane's pixels (near it, normal along it), and among them the connected pieces larger than any
      // object: coplanar faces of several objects (the tops of boxes of one height, a can's lid beside
      // them) are pieces of their own, each no larger than its object.
      cv::Mat near = cv::Mat::zeros(roi.size(), CV_8UC1);
      std::vector<std::size_t> on, band_of_plane;
      for (std::size_t k = 0; k < all.size(); ++k) {
        if (cleared[k] || tried[k]) continue;
        if (std::abs(plane_distance(pl, all[k].p)) > threshold(all[k].p.z())) continue;
        band_of_plane.push_back(k);
        // Both normals face the camera: a lying can's lower wall, seen from above the table, faces down.
        Eigen::Vector3f n;
        if (depth_normal(depth, cam, all[k].u, all[k].v, ncfg, n) && pl.normal.cast<float>().dot(n) < cos_n)
          continue;
        near.ptr<uchar>(all[k].v - roi.y)[all[k].u - roi.x] = 255;
        on.push_back(k);
      }
      if (on.empty()) break;
      // Pieces on the plane's pixels closed by a 5 x 5 dilation: a real sensor's noise leaves a support's
      // pixels speckled.
      cv::Mat labels, joined;
      cv::dilate(near, joined, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
      const int n_pieces = cv::connectedComponents(joined, labels, 8, CV_32S);
      std::vector<std::vector<std::size_t>> pieces(static_cast<std::size_t>(n_pieces));
      for (std::size_t k : on)
        pieces[std::size_t(labels.at<int>(all[k].v - roi.y, all[k].u - roi.x))].push_back(k);
      // Its wide core: the plane's pixels drawn on a grid in the plane (1 cm cells, or twice a pixel's
      // footprint on it where that is larger; closed by one cell), less what an opening with a disc of
      // min_support_width_m takes. On the plane, not in the image: a table's side seen at a grazing angle is
      // narrow in the image only. A piece is a support when one connected part of its core spans more than
      // max_object_m. The top strip of a can lying at the height of a box's top is narrower than the disc, so
      // a row of box tops joined by cans has no such part (each top spans no more than its box), where a
      // table is wide all along.
      std::vector<double> piece_span(std::size_t(n_pieces), 0);
      if (cfg.min_support_width_m <= 0) {
        for (int i = 1; i < n_pieces; ++i)
          if (int(pieces[std::size_t(i)].size()) >= cfg.min_keep_px)
            piece_span[std::size_t(i)] = span_in_plane(all, pieces[std::size_t(i)], pl);
      } else {
        // The cell: 1 cm, or twice the median footprint of a pixel on the plane where that is larger (a
        // side of a table seen at a grazing angle: its pixels lie far apart on it).
        std::vector<double> foot;
        foot.reserve(on.size());
        for (std::size_t k : on)
          foot.push_back(all[k].p.norm() / cam.fx /
                         std::max(0.1, std::abs(pl.normal.dot(all[k].p.normalized()))));
        std::nth_element(foot.begin(), foot.begin() + std::ptrdiff_t(foot.size() / 2), foot.end());
        const Eigen::Vector3d e1 = pl.normal.unitOrthogonal(), e2 = pl.normal.cross(e1);
        double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
        for (std::size_t k : on) {
          const double x = all[k].p.dot(e1), y = all[k].p.dot(e2);
          x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
        // (at most about 4 million cells: a floor seen out to 10 m)
        const double cell =
            std::max({0.01, 2 * foot[foot.size() / 2], std::sqrt((x1 - x0) * (y1 - y0) / 4e6)});
        const int pad = 2;
        const int gw = int((x1 - x0) / cell) + 1 + 2 * pad, gh = int((y1 - y0) / cell) + 1 + 2 * pad;
        cv::Mat grid = cv::Mat::zeros(gh, gw, CV_8UC1);
        std::vector<cv::Point> cell_of(all.size());
        for (std::size_t k : on) {
          const cv::Point c(int((all[k].p.dot(e1) - x0) / cell) + pad,
                            int((all[k].p.dot(e2) - y0) / cell) + pad);
          cell_of[k] = c;
          grid.ptr<uchar>(c.y)[c.x] = 255;
        }
        cv::Mat core;
        cv::morphologyEx(grid, core, cv::MORPH_CLOSE,
                         cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
        const int kw = int(std::lround(cfg.min_support_width_m / cell));
        if (kw >= 2)
          cv::morphologyEx(core, core, cv::MORPH_OPEN,
                           cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(kw | 1, kw | 1)));
        cv::Mat core_labels;
        cv::connectedComponents(core, core_labels, 8, CV_32S);
        // The parts: a connected part of the core within one piece (the grid may bridge a gap between two
        // pieces that the image keeps open: they stay apart).
        std::map<std::pair<int, int>, std::vector<std::size_t>> parts;  // (piece, core part) -> pixels
        for (std::size_t k : on)
          if (const int c = core_labels.at<int>(cell_of[k]); c > 0)
            parts[{labels.at<int>(all[k].v - roi.y, all[k].u - roi.x), c}].push_back(k);
        for (const auto& [key, part] : parts)
          if (int(part.size()) >= cfg.min_keep_px)
            piece_span[std::size_t(key.first)] =
                std::max(piece_span[std::size_t(key.first)], span_in_plane(all, part, pl));
      }
      bool any = false;
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        const auto& piece = pieces[i];
        if (piece.empty()) continue;
        double span = piece_span[i];
        // Narrow all along but longer than any object, and meeting a support cleared before: that support's
        // side, seen at a grazing angle or cut by the image border.
        if (span <= cfg.max_object_m && cut_here > 0 && int(piece.size()) >= cfg.min_keep_px)
          if (const double whole = span_in_plane(all, piece, pl);
              whole > cfg.max_object_m && meets_support(piece))
            span = whole;
        if (span <= cfg.max_object_m) {
          for (std::size_t k : piece) tried[k] = 1;  // not a support: kept, and not fitted again
          continue;
        }
        any = true;
        SupportPlane sp{int(b), pl, span, 0};
        for (std::size_t k : piece) {
          cleared[k] = 1;
          out.mask.ptr<uchar>(all[k].v)[all[k].u] = 0;
        }
        sp.cleared_px = int(piece.size());
        cut_here += sp.cleared_px;
        out.planes.push_back(sp);
      }
      if (any)
        for (std::size_t k : band_of_plane) band[k] = 1;
    }
    if (cut_here == 0) continue;
    // A pixel of the blob without depth goes with the nearest pixel with depth: cleared when that is a
    // support's (a face the sensor sees at a grazing angle has no depth).
    cv::Mat gone = cv::Mat::zeros(roi.size(), CV_8UC1), kept = cv::Mat::zeros(roi.size(), CV_8UC1);
    for (std::size_t k = 0; k < all.size(); ++k)
      (cleared[k] ? gone : kept).ptr<uchar>(all[k].v - roi.y)[all[k].u - roi.x] = 255;
    cv::Mat to_gone, to_kept;
    cv::distanceTransform(~gone, to_gone, cv::DIST_L2, 3);
    cv::distanceTransform(~kept, to_kept, cv::DIST_L2, 3);
    cv::Mat rest = out.mask(roi) & inside;
    for (int y = 0; y < roi.height; ++y) {
      uchar* r = rest.ptr<uchar>(y);
      const uchar* g = gone.ptr<uchar>(y);
      const uchar* kp = kept.ptr<uchar>(y);
      const float* dg = to_gone.ptr<float>(y);
      const float* dk = to_kept.ptr<float>(y);
      for (int x = 0; x < roi.width; ++x)
        if (r[x] && !g[x] && !kp[x] && dg[x] < dk[x]) r[x] = 0;  // in the blob, without depth
    }
    out.mask(roi).setTo(0, (out.mask(roi) & inside) & ~rest);
    // What the normal test left of a support along its edges, where the normal mixes two faces: pixels
    // within its plane's distance threshold in strips narrower than min_width_m (an opening with a disc of
    // that size at the blob's depth takes them; it takes nothing else: an object's holey mask stays).
    const int k = int(std::lround(cfg.min_width_m * cam.fx / z_med));
    if (k >= 2) {
      cv::Mat opened;
      cv::morphologyEx(rest, opened, cv::MORPH_OPEN,
                       cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k | 1, k | 1)));
      for (std::size_t i = 0; i < all.size(); ++i) {
        const int x = all[i].u - roi.x, y = all[i].v - roi.y;
        if (band[i] && rest.ptr<uchar>(y)[x] && !opened.ptr<uchar>(y)[x]) {
          rest.ptr<uchar>(y)[x] = 0;
          out.mask.ptr<uchar>(all[i].v)[all[i].u] = 0;
        }
      }
    }
    // And specks: pieces of what is left of the blob below min_keep_px.
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(rest, labels, stats, centroids, 8, CV_32S);
    for (int y = 0; y < roi.height; ++y) {
      const int* l = labels.ptr<int>(y);
      uchar* m = out.mask.ptr<uchar>(roi.y + y) + roi.x;
      for (int x = 0; x < roi.width; ++x)
        if (l[x] > 0 && l[x] < n && stats.at<int>(l[x], cv::CC_STAT_AREA) < cfg.min_keep_px) m[x] = 0;
    }
  }
  return out;
}

}  // namespace gf::geometry
