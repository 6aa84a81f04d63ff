#include "env/image/image.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace xgdrl::env {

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

}  // namespace xgdrl::env
