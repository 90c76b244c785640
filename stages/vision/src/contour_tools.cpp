#include "graspflow/stages/vision/contour_tools.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace gf::vision {

std::vector<cv::Point> outer_contour(const cv::Mat& binary, cv::Point offset) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, offset);
  if (contours.empty()) return {};
  std::size_t best = 0;
  double best_area = -1;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    // Ties (several single-pixel pieces have zero polygon area) go to the longest contour.
    const double a = cv::contourArea(contours[i]) + 1e-6 * double(contours[i].size());
    if (a > best_area) best_area = a, best = i;
  }
  return std::move(contours[best]);
}

double outline_length_px(const std::vector<cv::Point>& contour) {
  const std::size_t n = contour.size();
  if (n < 2) return M_PI;  // a single pixel: the outline of a unit disk, not zero
  // Freeman code of each step: even = axis-aligned, odd = diagonal.
  auto code = [](cv::Point d) {
    static const int table[3][3] = {{3, 2, 1}, {4, -1, 0}, {5, 6, 7}};  // [dy + 1][dx + 1]
    return table[std::clamp(d.y, -1, 1) + 1][std::clamp(d.x, -1, 1) + 1];
  };
  int n_even = 0, n_odd = 0, n_corners = 0, previous = code(contour[0] - contour[n - 1]);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = code(contour[(i + 1) % n] - contour[i]);
    if (c < 0) continue;  // repeated point
    (c % 2 == 0 ? n_even : n_odd) += 1;
    n_corners += c != previous;
    previous = c;
  }
  return 0.980 * n_even + 1.406 * n_odd - 0.091 * n_corners + M_PI;
}

double circularity_of(double area_px, const std::vector<cv::Point>& contour) {
  const double p = outline_length_px(contour);
  return p > 0 ? 4 * M_PI * area_px / (p * p) : 0;
}

PrincipalAxis principal_axis(const std::vector<cv::Point>& contour) {
  PrincipalAxis a;
  if (contour.size() < 3) return a;
  const cv::Moments m = cv::moments(contour);
  if (!(m.m00 > 1e-9)) return a;
  const double mu20 = m.mu20 / m.m00, mu02 = m.mu02 / m.m00, mu11 = m.mu11 / m.m00;
  const double mean = 0.5 * (mu20 + mu02), dev = 0.5 * std::hypot(mu20 - mu02, 2 * mu11);
  a.valid = true;
  a.center = {m.m10 / m.m00, m.m01 / m.m00};
  a.angle_rad = 0.5 * std::atan2(2 * mu11, mu20 - mu02);
  if (a.angle_rad <= -M_PI / 2) a.angle_rad += M_PI;
  a.major_px = std::sqrt(12 * (mean + dev));
  a.minor_px = std::sqrt(std::max(0.0, 12 * (mean - dev)));
  return a;
}

CircleFit fit_circle(const std::vector<cv::Point>& points) {
  CircleFit f;
  const int n = int(points.size());
  if (n < 3) return f;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += Eigen::Vector2d(p.x, p.y);
  mean /= n;
  // x^2 + y^2 + D x + E y + F = 0 in coordinates centred on the mean (numerically stable).
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double x = points[i].x - mean.x(), y = points[i].y - mean.y();
    A.row(i) << x, y, 1;
    b(i) = -(x * x + y * y);
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  const double r2 = 0.25 * (s(0) * s(0) + s(1) * s(1)) - s(2);
  if (!std::isfinite(r2) || r2 <= 0) return f;
  f.valid = true;
  f.center = {mean.x() - 0.5 * s(0), mean.y() - 0.5 * s(1)};
  f.radius = std::sqrt(r2);
  double sum2 = 0;
  std::vector<double> angles;
  angles.reserve(n);
  for (const auto& p : points) {
    const double dx = p.x - f.center.x, dy = p.y - f.center.y, e = std::hypot(dx, dy) - f.radius;
    sum2 += e * e;
    angles.push_back(std::atan2(dy, dx));
  }
  f.rms = std::sqrt(sum2 / n);
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + 2 * M_PI - angles.back();
  for (int i = 1; i < n; ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
  f.span_rad = 2 * M_PI - gap;
  return f;
}

double ellipse_rms_px(const std::vector<cv::Point>& contour) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (contour.size() < 6) return kInf;
  const cv::RotatedRect e = cv::fitEllipseDirect(contour);
  const double a = 0.5 * e.size.width, b = 0.5 * e.size.height;
  if (!(a > 0.5 && b > 0.5) || !std::isfinite(e.center.x) || !std::isfinite(e.center.y)) return kInf;
  const double th = e.angle * CV_PI / 180, c = std::cos(th), s = std::sin(th);
  double sum = 0;
  for (const cv::Point& p : contour) {
    // In the ellipse's frame: f = (x/a)^2 + (y/b)^2 - 1, distance ~ |f| / |grad f|.
    const double dx = p.x - e.center.x, dy = p.y - e.center.y;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    const double f = x * x / (a * a) + y * y / (b * b) - 1;
    const double g = 2 * std::hypot(x / (a * a), y / (b * b));
    const double d = g > 0 ? f / g : 0;
    sum += d * d;
  }
  return std::sqrt(sum / double(contour.size()));
}

std::vector<std::string> borders_touched(const cv::Rect& b, cv::Size image, int margin_px) {
  std::vector<std::string> out;
  if (b.x <= margin_px) out.push_back("left");
  if (b.y <= margin_px) out.push_back("top");
  if (b.x + b.width - 1 >= image.width - 1 - margin_px) out.push_back("right");
  if (b.y + b.height - 1 >= image.height - 1 - margin_px) out.push_back("bottom");
  return out;
}

std::string join_words(const std::vector<std::string>& w) {
  std::string s;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i > 0) s += i + 1 == w.size() ? " and " : ", ";
    s += w[i];
  }
  return s;
}

const Blob* select_blob(const Blobs& blobs, int index, std::string& why) {
  if (index >= 0 && index < int(blobs.items.size())) return &blobs.items[index];
  if (blobs.items.empty())
    why = "no blob" + (blobs.reason.empty() ? std::string() : " (" + blobs.reason + ")");
  else
    why = "no blob at index " + std::to_string(index) + " (" + std::to_string(blobs.items.size()) + " blobs)";
  return nullptr;
}

double fold_axis_deg(double deg) {
  double d = std::fmod(deg, 180.0);
  if (d <= -90) d += 180;
  if (d > 90) d -= 180;
  return d;
}

}  // namespace gf::vision
