#include "env/image/image.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace xgdrl::env {
namespace {

Status CheckRgb(const std::vector<uint8_t>& rgb, int width, int height) {
  if (width < 1 || height < 1) {
    return InvalidArgumentError("image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is not positive");
  }
  const size_t want = static_cast<size_t>(width) * height * 3;
  if (rgb.size() != want) {
    return InvalidArgumentError("RGB image " + std::to_string(width) + "x" +
                                std::to_string(height) + " needs " +
                                std::to_string(want) + " bytes, got " +
                                std::to_string(rgb.size()));
  }
  return Status::Ok();
}

}  // namespace

Status ToGray(const std::vector<uint8_t>& rgb, int width, int height,
              GrayWeights weights, std::vector<uint8_t>* gray) {
  XG_RETURN_IF_ERROR(CheckRgb(rgb, width, height));
  gray->resize(static_cast<size_t>(width) * height);
  const cv::Mat src(height, width, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat dst(height, width, CV_8UC1, gray->data());
  cv::cvtColor(
      src, dst,
      weights == GrayWeights::kRgb ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
  XG_CHECK(dst.data == gray->data()) << "cvtColor reallocated its output";
  return Status::Ok();
}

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
