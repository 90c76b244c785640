#include "graspflow/stages/io/pcd_reader.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "graspflow/stages/io/tum_index.hpp"

namespace fs = std::filesystem;

namespace gf::io {
namespace {

const pcl::PCLPointField* field(const pcl::PCLPointCloud2& c, const char* name) {
  for (const auto& f : c.fields)
    if (f.name == name) return &f;
  return nullptr;
}

float read_float(const uint8_t* p, const pcl::PCLPointField& f) {
  switch (f.datatype) {
    case pcl::PCLPointField::FLOAT32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case pcl::PCLPointField::FLOAT64: {
      double v;
      std::memcpy(&v, p, 8);
      return float(v);
    }
    default:
      return std::numeric_limits<float>::quiet_NaN();
  }
}

// PCL's reader trusts the header (a file without points or fields crashes it, a 1 KB file that claims
// 20000x20000 points makes it allocate gigabytes), so check the header first: known keywords only,
// FIELDS/SIZE/TYPE/COUNT of one length with sizes 1, 2, 4 or 8 and types F, I or U, WIDTH * HEIGHT == POINTS
// > 0, a DATA line, and a body that can hold POINTS points: binary POINTS x point size bytes, ascii at least
// two characters per value, binary_compressed a compressed block inside the file that LZF can expand to the
// point data (LZF expands at most ~100x). Nothing is allocated from the header before these checks.
// PCL's header parser also matches keywords by prefix (`COLUMNS179514` is a FIELDS line to it), takes them in
// any order and any number of times, and reads on past DATA until the first line that is not a keyword: a
// SIZE after COUNT drops the counts from the offsets, and a header line after DATA redefines the cloud after
// this check (fuzz_pcd: `COLUMNS179514` after `DATA ascii` left PCL with no fields, and its reader crashed).
// So each keyword comes at most once and in the PCD order, and the line after DATA must not read as a header
// line to PCL (read_pcd hands the file to PCL only when it sees the header checked here).
// A header line's first word as PCL's parser sees it: false for the lines it skips (empty, or a first word
// starting with `#`); otherwise `word` (empty for a blank line that is not empty).
bool pcd_first_word(const std::string& line, std::istringstream& ls, std::string& word) {
  if (line.empty()) return false;
  ls.clear();
  ls.str(line);
  word.clear();
  ls >> word;
  return word.rfind('#', 0) != 0;
}

// Returns "" when the header is sound, else what is wrong. Sets `height`.
std::string check_pcd_header(const std::string& file, long& height) {
  std::ifstream f(file, std::ios::binary);
  std::error_code ec;
  const auto file_size = fs::file_size(file, ec);
  if (ec) return "cannot read the file size";
  std::string line;
  std::vector<std::string> sizes, types, counts;
  std::size_t fields = 0;
  long width = -1, points = -1;
  height = 1;
  std::string data;
  static const char* const kOrder[] = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                       "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  const std::string order = "VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA";
  int last = -1, lineno = 0;
  for (int n = 0; n < 64 && data.empty() && std::getline(f, line); ++n) {
    ++lineno;
    // As PCL: only an empty line is skipped, a first word starting with `#` is a comment, and any other line
    // that is not a keyword line ends the header (a line of only `\r` or spaces too: fuzz_pcd).
    std::istringstream ls;
    std::string key;
    if (!pcd_first_word(line, ls, key)) continue;
    if (key.empty())
      return "line " + std::to_string(lineno) +
             " is blank but not empty (PCL's reader ends the header there, before DATA)";
    // PCL splits a header line at spaces, tabs and \r for the count of values and reads the values with
    // >> (which also splits at \v, \f and stops at a byte it cannot parse): printable ASCII keeps both the
    // same.
    for (const char ch : line)
      if (!((ch >= 0x20 && ch < 0x7f) || ch == '\t' || ch == '\r')) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", unsigned(static_cast<unsigned char>(ch)));
        return "header field " + key.substr(0, 20) + " (line " + std::to_string(lineno) + ") holds byte " +
               hex + ", not printable ASCII";
      }
    const auto at = std::find(std::begin(kOrder), std::end(kOrder), key);
    if (at == std::end(kOrder)) return "not a PCD header (line '" + line.substr(0, 40) + "')";
    const int rank = int(at - std::begin(kOrder));
    if (rank <= last)
      return "header field " + key + " (line " + std::to_string(lineno) + ") " +
             (rank == last ? std::string("given twice") : "after " + std::string(kOrder[last])) +
             "; a PCD header lists " + order + " in this order, each at most once";
    last = rank;
    std::vector<std::string> vals;
    for (std::string v; ls >> v;) vals.push_back(v);
    auto number = [&](long& out) {
      if (vals.size() != 1) return false;
      char* end = nullptr;
      out = std::strtol(vals[0].c_str(), &end, 10);
      return end && *end == 0 && out >= 0 && out < (1L << 31);
    };
    if (key == "VERSION") continue;
    if (key == "VIEWPOINT") {  // PCL reads 7 floats with >> and keeps whatever it got
      bool ok = vals.size() == 7;
      for (const auto& v : vals) {
        char* end = nullptr;
        std::strtod(v.c_str(), &end);
        ok = ok && end != v.c_str() && *end == 0;
      }
      if (!ok) return "bad VIEWPOINT line (7 numbers: tx ty tz qw qx qy qz)";
      continue;
    }
    if (key == "FIELDS")
      fields = vals.size();
    else if (key == "SIZE")
      sizes = vals;
    else if (key == "TYPE")
      types = vals;
    else if (key == "COUNT")
      counts = vals;
    else if (key == "WIDTH") {
      if (!number(width)) return "bad WIDTH line";
    } else if (key == "HEIGHT") {
      if (!number(height)) return "bad HEIGHT line";
    } else if (key == "POINTS") {
      if (!number(points)) return "bad POINTS line";
    } else {  // DATA
      if (vals.size() != 1) return "bad DATA line";
      data = vals[0];
    }
  }
  if (data.empty()) return "no DATA line in the header";
  if (fields == 0 || sizes.size() != fields || types.size() != fields)
    return "FIELDS, SIZE and TYPE do not match";
  if (!counts.empty() && counts.size() != fields) return "FIELDS and COUNT do not match";
  if (width <= 0 || points <= 0) return "the cloud has no points";
  if (points != width * std::max(height, 1L)) return "POINTS is not WIDTH x HEIGHT";
  uint64_t point_bytes = 0, values = 0;  // per point
  for (std::size_t i = 0; i < fields; ++i) {
    if (sizes[i] != "1" && sizes[i] != "2" && sizes[i] != "4" && sizes[i] != "8")
      return "SIZE " + sizes[i].substr(0, 20) + " is not 1, 2, 4 or 8";
    if (types[i] != "F" && types[i] != "I" && types[i] != "U")
      return "TYPE " + types[i].substr(0, 20) + " is not F, I or U";
    if (types[i] == "F" && sizes[i] != "4" && sizes[i] != "8") return "TYPE F needs SIZE 4 or 8";
    long count = 1;
    if (!counts.empty()) {
      char* end = nullptr;
      count = std::strtol(counts[i].c_str(), &end, 10);
      if (!end || *end != 0 || count < 1 || count > (1L << 20)) return "bad COUNT value";
    }
    point_bytes += uint64_t(std::stoi(sizes[i])) * uint64_t(count);
    values += uint64_t(count);
  }
  const std::streamoff body_at = f.tellg();
  if (body_at < 0) return "the header is not followed by point data";
  // What PCL's header parser reads after DATA: empty lines and lines whose first word starts with `#` are
  // skipped, a line whose first word starts with a keyword is parsed as header, anything else ends the
  // header.
  for (std::string next; std::getline(f, next);) {
    ++lineno;
    std::istringstream ls;
    std::string word;
    if (!pcd_first_word(next, ls, word)) continue;
    for (const char* k : {"VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT",
                          "VIEWPOINT", "POINTS", "DATA"})
      if (word.rfind(k, 0) == 0)
        return "line " + std::to_string(lineno) + " after DATA ('" + next.substr(0, 40) + "') is a " + k +
               (std::string(k) == "COLUMNS" ? " (FIELDS)" : "") +
               " header line to PCL's reader (it matches keywords by prefix and reads header lines past "
               "DATA), which would redefine the cloud after this check";
    break;
  }
  f.clear();
  f.seekg(body_at);
  const uint64_t body = file_size - std::min<uint64_t>(file_size, uint64_t(body_at));
  const uint64_t n = uint64_t(points);  // < 2^31, point_bytes < 2^27: no overflow
  const std::string claims = "the header claims " + std::to_string(points) + " points (" +
                             std::to_string(width) + "x" + std::to_string(height) + ")";
  if (data == "binary") {
    if (n * point_bytes > body)
      return claims + " of " + std::to_string(point_bytes) + " bytes, but the file holds " +
             std::to_string(body) + " bytes of point data";
  } else if (data == "ascii") {
    if (n * values * 2 > body + 1)
      return claims + " of " + std::to_string(values) + " values, but the file holds only " +
             std::to_string(body) + " characters of point data";
  } else if (data == "binary_compressed") {
    uint32_t sz[2] = {0, 0};  // compressed, uncompressed
    if (body < 8 || !f.read(reinterpret_cast<char*>(sz), 8))
      return "binary_compressed data has no size header";
    if (sz[1] != n * point_bytes)
      return claims + " of " + std::to_string(point_bytes) + " bytes, but the compressed block expands to " +
             std::to_string(sz[1]) + " bytes";
    if (sz[0] == 0 || sz[0] > body - 8)
      return "the compressed block (" + std::to_string(sz[0]) + " bytes) does not fit in the file";
    if (uint64_t(sz[1]) > 104 * uint64_t(sz[0]) + 64)
      return claims + ", more than a " + std::to_string(sz[0]) + "-byte compressed block can hold";
  } else {
    return "DATA " + data.substr(0, 20) + " is not ascii, binary or binary_compressed";
  }
  return "";
}

}  // namespace

std::optional<IntrinsicsFit> fit_intrinsics(const cv::Mat& grid) {
  // Two independent 2-parameter linear fits: u = fx*(x/z) + cx, v = fy*(y/z) + cy.
  double su = 0, suu = 0, sU = 0, suU = 0, sv = 0, svv = 0, sV = 0, svV = 0;
  long n = 0;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.cols; ++c) {
      const cv::Vec3f p = grid.at<cv::Vec3f>(r, c);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) || p[2] <= 0) continue;
      const double a = p[0] / p[2], b = p[1] / p[2];
      su += a, suu += a * a, sU += c, suU += a * c;
      sv += b, svv += b * b, sV += r, svV += b * r;
      ++n;
    }
  if (n < 16) return std::nullopt;
  const double du = n * suu - su * su, dv = n * svv - sv * sv;
  if (!(du > 1e-12 * n * n) || !(dv > 1e-12 * n * n)) return std::nullopt;
  IntrinsicsFit f;
  f.fx = (n * suU - su * sU) / du;
  f.cx = (sU - f.fx * su) / n;
  f.fy = (n * svV - sv * sV) / dv;
  f.cy = (sV - f.fy * sv) / n;
  f.points = int(n);
  double eu = 0, ev = 0;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.cols; ++c) {
      const cv::Vec3f p = grid.at<cv::Vec3f>(r, c);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) || p[2] <= 0) continue;
      eu += std::pow(f.fx * p[0] / p[2] + f.cx - c, 2);
      ev += std::pow(f.fy * p[1] / p[2] + f.cy - r, 2);
    }
  f.rms_u_px = std::sqrt(eu / n);
  f.rms_v_px = std::sqrt(ev / n);
  return f;
}

PcdFrame read_pcd(const std::string& file) {
  pcl::PCLPointCloud2 cloud;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw PcdError("missing file", file + ": no such PCD file");
  long height = 1;
  if (std::string bad = check_pcd_header(file, height); !bad.empty())
    throw PcdError("unreadable pcd", file + ": not a readable PCD file: " + bad);
  if (height <= 1)
    throw PcdError("not organized",
                   file + ": cloud is not organized (HEIGHT " + std::to_string(height) +
                       "); pcd_source needs an image grid (height > 1) to make depth images");
  pcl::PCDReader reader;
  int rc = -1;
  try {
    int version = 0;
    rc = reader.read(file, cloud, origin, orientation, version);
  } catch (const std::exception& e) {
    throw PcdError("unreadable pcd", file + ": PCD reader failed: " + e.what());
  }
  if (rc < 0)
    throw PcdError("unreadable pcd",
                   file + ": not a readable PCD file (PCL error " + std::to_string(rc) + ")");
  if (cloud.height <= 1)
    throw PcdError("not organized",
                   file + ": cloud is not organized (" + std::to_string(cloud.width) + "x" +
                       std::to_string(cloud.height) +
                       "); pcd_source needs an image grid (height > 1) to make depth images");
  const auto* fx = field(cloud, "x");
  const auto* fy = field(cloud, "y");
  const auto* fz = field(cloud, "z");
  if (!fx || !fy || !fz) throw PcdError("no xyz", file + ": cloud has no x, y, z fields");
  const auto* frgb = field(cloud, "rgb");
  if (!frgb) frgb = field(cloud, "rgba");
  // Colour is a packed 4-byte value; another size (fuzz_pcd: `SIZE ... 1` for rgb) is not colour, and reading
  // 4 bytes of it would run past the last point.
  auto four_bytes = [](const pcl::PCLPointField* f) {
    return f->datatype == pcl::PCLPointField::FLOAT32 || f->datatype == pcl::PCLPointField::UINT32 ||
           f->datatype == pcl::PCLPointField::INT32;
  };
  if (frgb && !four_bytes(frgb)) frgb = nullptr;
  for (const auto* f : {fx, fy, fz, frgb})
    if (f && f->offset + (f->datatype == pcl::PCLPointField::FLOAT64 ? 8u : 4u) > cloud.point_step)
      throw PcdError("unreadable pcd", file + ": field " + f->name + " lies outside the point");
  if (cloud.point_step == 0 || std::size_t(cloud.row_step) < std::size_t(cloud.point_step) * cloud.width ||
      cloud.data.size() < std::size_t(cloud.row_step) * cloud.height)
    throw PcdError("unreadable pcd", file + ": point data is shorter than the header says");

  PcdFrame out;
  out.file = file;
  const int W = int(cloud.width), H = int(cloud.height);
  cv::Mat grid(H, W, CV_32FC3);
  out.depth.create(H, W, CV_32FC1);
  cv::Mat rgb(H, W, CV_8UC3);
  uint32_t first_rgb = 0;
  bool rgb_varies = false, rgb_seen = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const uint8_t* p =
          cloud.data.data() + std::size_t(r) * cloud.row_step + std::size_t(c) * cloud.point_step;
      cv::Vec3f v(read_float(p + fx->offset, *fx), read_float(p + fy->offset, *fy),
                  read_float(p + fz->offset, *fz));
      const bool ok = std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && v[2] > 0;
      grid.at<cv::Vec3f>(r, c) = ok ? v : cv::Vec3f(nan, nan, nan);
      out.depth.at<float>(r, c) = ok ? v[2] : nan;
      if (ok)
        out.xyz.emplace_back(v[0], v[1], v[2]);
      else
        ++out.nan_points;
      if (frgb) {
        uint32_t packed;
        std::memcpy(&packed, p + frgb->offset, 4);
        rgb.at<cv::Vec3b>(r, c) = cv::Vec3b((packed >> 16) & 255, (packed >> 8) & 255, packed & 255);
        if (!rgb_seen)
          first_rgb = packed & 0xffffff, rgb_seen = true;
        else if ((packed & 0xffffff) != first_rgb)
          rgb_varies = true;
      }
    }
  if (rgb_varies) out.rgb = rgb;
  auto fit = fit_intrinsics(grid);
  if (!fit)
    throw PcdError("no intrinsics", file + ": too few finite points to fit intrinsics from the cloud");
  out.fit = *fit;
  out.camera.width = W;
  out.camera.height = H;
  out.camera.fx = fit->fx;
  out.camera.fy = fit->fy;
  out.camera.cx = fit->cx;
  out.camera.cy = fit->cy;
  out.camera.depth_scale = 1000;
  Eigen::Isometry3d vp = Eigen::Isometry3d::Identity();
  vp.linear() = orientation.cast<double>().normalized().toRotationMatrix();
  vp.translation() = origin.head<3>().cast<double>();
  out.has_viewpoint = !vp.isApprox(Eigen::Isometry3d::Identity(), 1e-9) && vp.translation().allFinite();
  if (out.has_viewpoint) out.viewpoint = vp;
  return out;
}

std::vector<std::string> list_pcd(const std::string& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return {path};
  if (!fs::is_directory(path, ec)) throw std::runtime_error(path + ": no such PCD file or folder");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(path, ec))
    if (e.is_regular_file() && e.path().extension() == ".pcd") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<int64_t> stamp_from_filename(const std::string& file) {
  std::string stem = fs::path(file).stem().string();
  // Take the trailing run of digits and dots ("frame_1305031102.175304" -> "1305031102.175304").
  std::size_t i = stem.size();
  while (i > 0 && (std::isdigit(static_cast<unsigned char>(stem[i - 1])) || stem[i - 1] == '.')) --i;
  std::string num = stem.substr(i);
  if (num.find('.') == std::string::npos || num.front() == '.')
    return std::nullopt;  // "frame_0001" is an index
  return parse_stamp_ns(num);
}

}  // namespace gf::io
