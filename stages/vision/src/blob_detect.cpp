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

struct Component {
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

// Pixels of each label with a 4-neighbour of another label or outside the image: the nearest pixel of a
// region to anything outside it is always one of these.
std::vector<std::vector<cv::Point>> boundary_pixels(const cv::Mat& labels, int n,
                                                    const std::vector<char>& want) {
  std::vector<std::vector<cv::Point>> out(n);
  const int rows = labels.rows, cols = labels.cols;
  for (int y = 0; y < rows; ++y) {
    const int* row = labels.ptr<int>(y);
    const int* up = y > 0 ? labels.ptr<int>(y - 1) : nullptr;
    const int* down = y + 1 < rows ? labels.ptr<int>(y + 1) : nullptr;
    for (int x = 0; x < cols; ++x) {
      const int l = row[x];
      if (l == 0 || !want[l]) continue;
      const bool edge = x == 0 || x + 1 == cols || !up || !down || row[x - 1] != l || row[x + 1] != l ||
                        up[x] != l || down[x] != l;
      if (edge) out[l].emplace_back(x, y);
    }
  }
  return out;
}

// Smallest pixel-centre distance between two boundary sets, only looking at points that can be within
// `limit` of the other box. Returns +inf when no pair is within the limit.
double nearest_pair(const std::vector<cv::Point>& pa, const cv::Rect& ba, const std::vector<cv::Point>& pb,
                    const cv::Rect& bb, double limit, cv::Point& qa, cv::Point& qb) {
  const int grow = int(std::ceil(limit));
  const cv::Rect near_b(bb.x - grow, bb.y - grow, bb.width + 2 * grow, bb.height + 2 * grow);
  const cv::Rect near_a(ba.x - grow, ba.y - grow, ba.width + 2 * grow, ba.height + 2 * grow);
  std::vector<cv::Point> sa, sb;
  for (const auto& p : pa)
    if (near_b.contains(p)) sa.push_back(p);
  for (const auto& p : pb)
    if (near_a.contains(p)) sb.push_back(p);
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

  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  if (n <= 1) {
    result.reason = "empty mask";
    return result;
  }
  std::vector<Component> comp(n);
  for (int i = 1; i < n; ++i) {
    comp[i].box = {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                   stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT)};
    comp[i].area = stats.at<int>(i, cv::CC_STAT_AREA);
    comp[i].centroid = {centroids.at<double>(i, 0), centroids.at<double>(i, 1)};
  }

  // Merge: candidate pairs by box gap (sweep over x), then the exact nearest-pixel distance.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<Link> links;
  const double d = config.merge_distance_px;
  if (d > 0 && n > 2) {
    std::vector<int> order(n - 1);
    std::iota(order.begin(), order.end(), 1);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return comp[a].box.x < comp[b].box.x; });
    std::vector<std::pair<int, int>> candidates;
    for (std::size_t i = 0; i < order.size(); ++i) {
      const cv::Rect& a = comp[order[i]].box;
      for (std::size_t j = i + 1; j < order.size() && comp[order[j]].box.x <= a.x + a.width - 1 + d; ++j)
        if (box_gap(a, comp[order[j]].box) <= d) candidates.emplace_back(order[i], order[j]);
    }
    if (!candidates.empty()) {
      std::vector<char> want(n, 0);
      for (auto [a, b] : candidates) want[a] = want[b] = 1;
      const auto edge = boundary_pixels(labels, n, want);
      for (auto [a, b] : candidates) {
        Link link{a, b, {}, {}};
        if (nearest_pair(edge[a], comp[a].box, edge[b], comp[b].box, d, link.pa, link.pb) <= d) {
          links.push_back(link);
          const int ra = find_root(parent, a), rb = find_root(parent, b);
          if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);  // the root is the first label
        }
      }
    }
  }

  // Groups: pixel count, weighted centroid, box union, parts.
  struct Group {
    int root = 0, area = 0, parts = 0;
    cv::Point2d sum;
    cv::Rect box;
  };
  std::vector<int> group_of(n, -1);
  std::vector<Group> groups;
  int largest = 0;
  for (int i = 1; i < n; ++i) {
    const int r = find_root(parent, i);
    if (group_of[r] < 0) {
      group_of[r] = int(groups.size());
      groups.push_back({r, 0, 0, {0, 0}, comp[i].box});
    }
    Group& g = groups[group_of[r]];
    g.area += comp[i].area;
    g.parts += 1;
    g.sum += comp[i].centroid * double(comp[i].area);
    g.box |= comp[i].box;
    group_of[i] = group_of[r];
    largest = std::max(largest, g.area);
  }
  std::vector<int> keep;
  for (int g = 0; g < int(groups.size()); ++g)
    if (groups[g].area >= config.min_area_px) keep.push_back(g);
  std::stable_sort(keep.begin(), keep.end(), [&](int a, int b) { return groups[a].area > groups[b].area; });
  if (int(keep.size()) > config.max_blobs) keep.resize(std::max(0, config.max_blobs));
  if (keep.empty()) {
    result.reason = "no blob >= " + std::to_string(config.min_area_px) + " px (largest " +
                    std::to_string(largest) + " px)";
    return result;
  }

  const cv::Rect image(0, 0, mask.cols, mask.rows);
  for (int g : keep) {
    const Group& grp = groups[g];
    Blob b;
    b.center = grp.sum / double(grp.area);
    b.area_px = grp.area;
    b.bbox = grp.box;
    b.label = grp.root;
    b.parts = grp.parts;
    b.touches_border = grp.box.x == 0 || grp.box.y == 0 || grp.box.x + grp.box.width == mask.cols ||
                       grp.box.y + grp.box.height == mask.rows;
    // The group's pixels (plus bridges) in a ROI with a one-pixel frame, for one outer contour.
    const cv::Rect roi = (grp.box + cv::Size(2, 2) - cv::Point(1, 1)) & image;
    cv::Mat region(roi.size(), CV_8UC1, cv::Scalar(0));
    for (int y = 0; y < roi.height; ++y) {
      const int* l = labels.ptr<int>(roi.y + y) + roi.x;
      uint8_t* o = region.ptr<uint8_t>(y);
      for (int x = 0; x < roi.width; ++x) o[x] = (l[x] != 0 && group_of[l[x]] == g) ? 255 : 0;
    }
    if (grp.parts > 1)
      for (const Link& k : links)
        if (group_of[k.a] == g)
          cv::line(region, k.pa - roi.tl(), k.pb - roi.tl(), cv::Scalar(255), 1, cv::LINE_8);
    b.contour = outer_contour(region, roi.tl());
    b.perimeter_px = cv::arcLength(b.contour, true);
    result.items.push_back(std::move(b));
  }
  return result;
}

}  // namespace gf::vision
