#include "env/image/video_writer.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace xgdrl::env {

VideoWriter::VideoWriter(std::unique_ptr<cv::VideoWriter> writer,
                         std::string path, int width, int height)
    : writer_(std::move(writer)),
      path_(std::move(path)),
      width_(width),
      height_(height) {}

VideoWriter::~VideoWriter() { (void)Close(); }

StatusOr<std::unique_ptr<VideoWriter>> VideoWriter::Open(
    const std::string& path, int width, int height, double fps) {
  if (width < 1 || height < 1 || !(fps > 0)) {
    return InvalidArgumentError("video " + std::to_string(width) + "x" +
                                std::to_string(height) + " at " +
                                std::to_string(fps) + " fps is invalid");
  }
  auto writer = std::make_unique<cv::VideoWriter>();
  try {
    // FFmpeg explicitly: the GStreamer backend would be tried first and
    // only warns on failure.
    writer->open(path, cv::CAP_FFMPEG,
                 cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                 cv::Size(width, height), /*isColor=*/true);
  } catch (const cv::Exception& e) {
    return UnavailableError("cannot open video '" + path + "': " + e.what());
  }
  if (!writer->isOpened()) {
    return UnavailableError("cannot open video '" + path +
                            "' for writing (directory, permission or no mp4v "
                            "encoder)");
  }
  return std::unique_ptr<VideoWriter>(
      new VideoWriter(std::move(writer), path, width, height));
}

Status VideoWriter::Write(const std::vector<uint8_t>& rgb) {
  if (writer_ == nullptr) {
    return FailedPreconditionError("video '" + path_ + "' is closed");
  }
  const size_t want = static_cast<size_t>(width_) * height_ * 3;
  if (rgb.size() != want) {
    return InvalidArgumentError(
        "video '" + path_ + "' wants " + std::to_string(width_) + "x" +
        std::to_string(height_) + " RGB frames (" + std::to_string(want) +
        " bytes), got " + std::to_string(rgb.size()));
  }
  const cv::Mat src(height_, width_, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
  try {
    writer_->write(bgr);
  } catch (const cv::Exception& e) {
    return UnavailableError("writing video '" + path_ + "': " + e.what());
  }
  ++frames_;
  return Status::Ok();
}

Status VideoWriter::Close() {
  if (writer_ == nullptr) return Status::Ok();
  try {
    writer_->release();
  } catch (const cv::Exception& e) {
    writer_.reset();
    return UnavailableError("closing video '" + path_ + "': " + e.what());
  }
  writer_.reset();
  return Status::Ok();
}

}  // namespace xgdrl::env
