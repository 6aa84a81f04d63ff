// Decoding (OpenCV's imdecode), apart from frame_codec.cc so that a process
// that only encodes (the actor) does not load OpenCV's imgcodecs.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "transport/frame_codec.h"

namespace xgdrl::transport {

Status DecodeGrayFrame(const proto::Frame& frame, uint32_t height,
                       uint32_t width, std::vector<uint8_t>* pixels) {
  XG_RETURN_IF_ERROR(ValidateFrameHeader(frame, height, width));
  const size_t size = size_t{height} * width;
  if (frame.encoding() == proto::FRAME_RAW_GRAY8) {
    pixels->assign(frame.data().begin(), frame.data().end());
    return Status::Ok();
  }
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(frame.data().size()), CV_8UC1,
                         const_cast<char*>(frame.data().data()));
    image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return InvalidArgumentError(std::string("PNG decode failed: ") + e.what());
  }
  if (image.empty() || image.type() != CV_8UC1 ||
      image.rows != static_cast<int>(height) ||
      image.cols != static_cast<int>(width) || !image.isContinuous()) {
    return InvalidArgumentError(
        "PNG frame " + std::to_string(frame.frame_id()) +
        " does not decode to " + FrameShape(height, width) + " gray");
  }
  pixels->assign(image.data, image.data + size);
  return Status::Ok();
}

Status DecodeStack(const proto::SampleBatch& batch,
                   const google::protobuf::RepeatedField<uint32_t>& indices,
                   uint32_t height, uint32_t width, std::vector<uint8_t>* out) {
  const size_t frame_size = size_t{height} * width;
  out->resize(frame_size * indices.size());
  std::vector<uint8_t> pixels;
  for (int i = 0; i < indices.size(); ++i) {
    if (indices[i] >= static_cast<uint32_t>(batch.frames_size())) {
      return InvalidArgumentError("frame index " + std::to_string(indices[i]) +
                                  " outside the batch's " +
                                  std::to_string(batch.frames_size()) +
                                  " frames");
    }
    XG_RETURN_IF_ERROR(
        DecodeGrayFrame(batch.frames(indices[i]), height, width, &pixels));
    std::copy(pixels.begin(), pixels.end(), out->begin() + i * frame_size);
  }
  return Status::Ok();
}

}  // namespace xgdrl::transport
