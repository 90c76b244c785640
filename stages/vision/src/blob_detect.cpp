#include "graspflow/stages/vision/blob_detect.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "graspflow/stages/vision/contour_tools.hpp"

namespace gf::vision {

namespace {

// One 8-connected component, from its outer border and the borders of its holes (cv::findContours,
// RETR_CCOMP). Every pixel of the component with a 4-neighbour outside it lies on one of these borders.
struct Component {
  int outer = 0;           // index of the outer contour
  std::vector<int> holes;  // indices of its hole contours
  cv::Rect box;
  int area = 0;
  cv::Point2d centroid;
};

// A merge between two components with the nearest pixels that justify it (the bridge of the contour).
struct Link {
  int a, b;
  cv::Point pa, pb;
};

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

double box_gap(const cv::Rect& a, const cv::Rect& b) {
  const int gx = std::max({0, b.x - (a.x + a.width - 1), a.x - (b.x + b.width - 1)});
  const int gy = std::max({0, b.y - (a.y + a.height - 1), a.y - (b.y + b.height - 1)});
  return std::hypot(gx, gy);
}

// The component's own pixels inside `roi` (255), drawn into `out` (CV_8UC1 of roi's size, not cleared):
// its outer border filled, its holes cut out, and the result ANDed with the mask.
void paint_component(const cv::Mat& mask, const std::vector<std::vector<cv::Point>>& contours,
                     const Component& c, cv::Rect roi, cv::Mat& out) {
  cv::Mat fill(roi.size(), CV_8UC1, cv::Scalar(0));
  cv::drawContours(fill, contours, c.outer, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0,
                   -roi.tl());
  for (int h : c.holes) {  // a hole's interior is background or another component; its border is ours
    cv::drawContours(fill, contours, h, cv::Scalar(0), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -roi.tl());
    cv::drawContours(fill, contours, h, cv::Scalar(255), 1, cv::LINE_8, cv::noArray(), 0, -roi.tl());
  }
  const cv::Mat m = mask(roi);
  for (int y = 0; y < roi.height; ++y) {
    const uint8_t* f = fill.ptr<uint8_t>(y);
    const uint8_t* s = m.ptr<uint8_t>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < roi.width; ++x)
      if (f[x] && s[x]) o[x] = 255;
  }
}

// Smallest pixel-centre distance between two components' border points, only looking at points that can be
// within `limit` of the other box. Returns +inf when no pair is within the limit.
double nearest_pair(const std::vector<std::vector<cv::Point>>& contours, const Component& a,
                    const Component& b, double limit, cv::Point& qa, cv::Point& qb) {
  const int grow = int(std::ceil(limit));
  auto near_points = [&](const Component& c, const cv::Rect& other) {
    const cv::Rect zone(other.x - grow, other.y - grow, other.width + 2 * grow, other.height + 2 * grow);
    std::vector<cv::Point> out;
    auto take = [&](int i) {
      for (const auto& p : contours[i])
        if (zone.contains(p)) out.push_back(p);
    };
    take(c.outer);
    for (int h : c.holes) take(h);
    return out;
  };
  const auto sa = near_points(a, b.box), sb = near_points(b, a.box);
  double best = limit * limit + 1e-9;
  bool found = false;
  for (const auto& p : sa)
    for (const auto& q : sb) {
      const double d = double(p.x - q.x) * (p.x - q.x) + double(p.y - q.y) * (p.y - q.y);
      if (d <= best) best = d, qa = p, qb = q, found = true;
    }
  return found ? std::sqrt(best) : std::numeric_limits<double>::infinity();
}

}  // namespace

Blobs blob_detect(const cv::Mat& mask, const BlobConfig& config) {
  if (mask.empty()) throw std::invalid_argument("blob_detect: the mask is empty (0 x 0)");
  if (mask.type() != CV_8UC1)
    throw std::invalid_argument("blob_detect: expected a CV_8UC1 mask, got type " +
                                cv::typeToString(mask.type()));
  Blobs result;
  result.image_size = mask.size();

  // Components from their borders: cv::findContours skips background runs, so it costs a fraction of a
  // full labelling pass (cv::connectedComponentsWithStats) on the sparse masks of a colour threshold.
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> tree;
  cv::findContours(mask, contours, tree, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  std::vector<Component> comp;
  std::vector<int> comp_of(contours.size(), -1);
  for (int i = 0; i < int(contours.size()); ++i)
    if (tree[i][3] < 0) {
      comp_of[i] = int(comp.size());
      comp.push_back({i, {}, cv::boundingRect(contours[i]), 0, {}});
    }
  for (int i = 0; i < int(contours.size()); ++i)
    if (tree[i][3] >= 0) comp[comp_of[tree[i][3]]].holes.push_back(i);
  const int n = int(comp.size());
  if (n == 0) {
    result.reason = "empty mask";
    return result;
  }
  // Exact pixel count and centroid of each component.
  for (Component& c : comp) {
    cv::Mat own(c.box.size(), CV_8UC1, cv::Scalar(0));
    paint_component(mask, contours, c, c.box, own);
    const cv::Moments m = cv::moments(own, true);
    c.area = int(std::lround(m.m00));
    c.centroid = {c.box.x + m.m10 / m.m00, c.box.y + m.m01 / m.m00};
  }

  // Merge: candidate pairs by box gap (sweep over x), then the exact nearest-pixel distance.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<Link> links;
  const double d = config.merge_distance_px;
  if (d > 0 && n > 1) {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return comp[a].box.x < comp[b].box.x; });
    for (std::size_t i = 0; i < order.size(); ++i) {
      const cv::Rect& box = comp[order[i]].box;
      for (std::size_t j = i + 1; j < order.size() && comp[order[j]].box.x <= box.x + box.width - 1 + d;
           ++j) {
        const int a = order[i], b = order[j];
        if (box_gap(box, comp[b].box) > d) continue;
        Link link{a, b, {}, {}};
        if (nearest_pair(contours, comp[a], comp[b], d, link.pa, link.pb) <= d) {
          links.push_back(link);
          const int ra = find_root(parent, a), rb = find_root(parent, b);
          if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
        }
      }
    }
  }

  // Groups: pixel count, weighted centroid, box union, parts.
  struct Group {
    int first = 0, area = 0, parts = 0;
    cv::Point2d sum;
    cv::Rect box;
  };
  std::vector<int> group_of(n, -1);
  std::vector<Group> groups;
  int largest = 0;
  for (int i = 0; i < n; ++i) {
    const int r = find_root(parent, i);
    if (group_of[r] < 0) {
      group_of[r] = int(groups.size());
      groups.push_back({i, 0, 0, {0, 0}, comp[i].box});
    }
    Group& g = groups[group_of[r]];
    g.area += comp[i].area;
    g.parts += 1;
    g.sum += comp[i].centroid * double(comp[i].area);
    g.box |= comp[i].box;
    group_of[i] = group_of[r];
    largest = std::max(largest, g.area);
  }
  // Raster order of the groups' first pixels, for ties and for `label`.
  auto raster = [&](const Group& g) {
    const cv::Point p =
        contours[comp[g.first].outer][0];  // findContours starts at the topmost-leftmost pixel
    return std::make_pair(p.y, p.x);
  };
  std::vector<int> keep;
  for (int g = 0; g < int(groups.size()); ++g)
    if (groups[g].area >= config.min_area_px) keep.push_back(g);
  std::sort(keep.begin(), keep.end(), [&](int a, int b) {
    if (groups[a].area != groups[b].area) return groups[a].area > groups[b].area;
    return raster(groups[a]) < raster(groups[b]);
  });
  if (int(keep.size()) > config.max_blobs) keep.resize(std::max(0, config.max_blobs));
  if (keep.empty()) {
    result.reason = "no blob >= " + std::to_string(config.min_area_px) + " px (largest " +
                    std::to_string(largest) + " px)";
    return result;
  }

  for (int g : keep) {
    const Group& grp = groups[g];
    Blob b;
    b.center = grp.sum / double(grp.area);
    b.area_px = grp.area;
    b.bbox = grp.box;
    b.label = grp.first + 1;
    b.parts = grp.parts;
    b.touches_border = grp.box.x == 0 || grp.box.y == 0 || grp.box.x + grp.box.width == mask.cols ||
                       grp.box.y + grp.box.height == mask.rows;
    if (grp.parts == 1) {
      b.contour = contours[comp[grp.first].outer];
    } else {  // the parts joined by their bridges, traced again as one region
      cv::Mat region(grp.box.size(), CV_8UC1, cv::Scalar(0));
      for (int i = 0; i < n; ++i)
        if (group_of[i] == g) {
          cv::Mat part = region(comp[i].box - grp.box.tl());
          paint_component(mask, contours, comp[i], comp[i].box, part);
        }
      for (const Link& k : links)
        if (group_of[k.a] == g)
          cv::line(region, k.pa - grp.box.tl(), k.pb - grp.box.tl(), cv::Scalar(255), 1, cv::LINE_8);
      b.contour = outer_contour(region, grp.box.tl());
    }
    b.perimeter_px = cv::arcLength(b.contour, true);
    result.items.push_back(std::move(b));
  }
  return result;
}

}  // namespace gf::vision
