// PNG files (OpenCV's imgcodecs), apart from image.cc so that a process that
// only converts frames to gray (the actor) does not load imgcodecs.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "env/image/image.h"

namespace xgdrl::env {

Status WritePng(const std::string& path, const std::vector<uint8_t>& rgb,
                int width, int height) {
  XG_RETURN_IF_ERROR(CheckRgb(rgb, width, height));
  const cv::Mat src(height, width, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
  bool written = false;
  try {
    written = cv::imwrite(path, bgr);
  } catch (const cv::Exception& e) {
    return UnavailableError("cannot write PNG '" + path + "': " + e.what());
  }
  if (!written) {
    return UnavailableError("cannot write PNG '" + path +
                            "' (missing directory or no permission?)");
  }
  return Status::Ok();
}

StatusOr<Image> ReadRgb(const std::string& path) {
  cv::Mat bgr;
  try {
    bgr = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return NotFoundError("cannot read image '" + path + "': " + e.what());
  }
  if (bgr.empty()) {
    return NotFoundError("cannot read image '" + path +
                         "' (missing or not an image)");
  }
  Image image;
  image.width = bgr.cols;
  image.height = bgr.rows;
  image.channels = 3;
  image.pixels.resize(static_cast<size_t>(bgr.cols) * bgr.rows * 3);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, image.pixels.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return image;
}

}  // namespace xgdrl::env
