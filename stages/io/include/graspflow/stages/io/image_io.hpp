// Loading the images of a recorded stream, with a reason when a frame cannot be used.
//
// Every failure is a value, not an exception: `reason` is a short key for drop counters ("missing file",
// "not a png", "unreadable image", "wrong depth format", "size mismatch") and `message` the full line for
// the user, naming the file. A recorded stream with one bad frame goes on with the next one.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace gf::io {

struct ImageLoad {
  cv::Mat mat;          // empty when the image could not be used
  std::string reason;   // empty on success
  std::string message;  // "<path>: PNG is truncated or corrupt"
  bool ok() const { return reason.empty(); }
};

// Colour PNG (8- or 16-bit, grey, RGB or RGBA) -> CV_8UC3 in RGB order.
ImageLoad load_rgb_png(const std::string& path);
// Depth PNG, which must be 16-bit single channel -> CV_32FC1 metres (raw / depth_scale), NaN where raw is 0.
ImageLoad load_depth_png(const std::string& path, double depth_scale);
// Raw uint16 depth -> CV_32FC1 metres, NaN for 0.
cv::Mat depth_to_metres(const cv::Mat& raw_u16, double depth_scale);

}  // namespace gf::io
