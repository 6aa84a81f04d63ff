#include "transport/frame_codec.h"

#include <algorithm>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace xgdrl::transport {
namespace {

constexpr uint8_t kPngSignature[8] = {0x89, 'P',  'N',  'G',
                                      '\r', '\n', 0x1a, '\n'};
constexpr uint8_t kPngColorGray = 0;

uint32_t ReadBigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) |
         (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

std::string Shape(uint32_t h, uint32_t w) {
  return std::to_string(h) + "x" + std::to_string(w);
}

// The PNG IHDR chunk directly follows the signature: length(4) "IHDR"(4)
// width(4) height(4) bit_depth(1) color_type(1) ...
Status CheckPngHeader(const std::string& data, uint32_t height,
                      uint32_t width) {
  const auto* p = reinterpret_cast<const uint8_t*>(data.data());
  if (data.size() < 8 + 8 + 13 + 4 || std::memcmp(p, kPngSignature, 8) != 0 ||
      std::memcmp(p + 12, "IHDR", 4) != 0) {
    return InvalidArgumentError("frame data is not a PNG");
  }
  const uint32_t png_width = ReadBigEndian32(p + 16);
  const uint32_t png_height = ReadBigEndian32(p + 20);
  if (png_width != width || png_height != height) {
    return InvalidArgumentError("PNG is " + Shape(png_height, png_width) +
                                ", expected " + Shape(height, width));
  }
  if (p[24] != 8 || p[25] != kPngColorGray) {
    return InvalidArgumentError("PNG is not 8-bit gray");
  }
  return Status::Ok();
}

}  // namespace

Status EncodeGrayFrame(const uint8_t* pixels, uint32_t height, uint32_t width,
                       proto::FrameEncoding encoding, int png_level,
                       proto::Frame* frame) {
  frame->set_height(height);
  frame->set_width(width);
  frame->set_encoding(encoding);
  const size_t size = size_t{height} * width;
  switch (encoding) {
    case proto::FRAME_RAW_GRAY8:
      frame->set_data(pixels, size);
      return Status::Ok();
    case proto::FRAME_PNG_GRAY8: {
      // cv::Mat borrows the pixels; imencode only reads them.
      cv::Mat image(static_cast<int>(height), static_cast<int>(width), CV_8UC1,
                    const_cast<uint8_t*>(pixels));
      std::vector<uint8_t> png;
      try {
        if (!cv::imencode(".png", image, png,
                          {cv::IMWRITE_PNG_COMPRESSION, png_level})) {
          return InternalError("PNG encoding failed");
        }
      } catch (const cv::Exception& e) {
        return InternalError(std::string("PNG encoding failed: ") + e.what());
      }
      frame->set_data(png.data(), png.size());
      return Status::Ok();
    }
    default:
      return InvalidArgumentError("unknown frame encoding " +
                                  std::to_string(encoding));
  }
}

Status ValidateFrameHeader(const proto::Frame& frame, uint32_t height,
                           uint32_t width) {
  if (frame.height() != height || frame.width() != width) {
    return InvalidArgumentError("frame " + std::to_string(frame.frame_id()) +
                                " is " + Shape(frame.height(), frame.width()) +
                                ", expected " + Shape(height, width));
  }
  switch (frame.encoding()) {
    case proto::FRAME_RAW_GRAY8:
      if (frame.data().size() != size_t{height} * width) {
        return InvalidArgumentError(
            "raw frame has " + std::to_string(frame.data().size()) +
            " bytes, expected " + std::to_string(size_t{height} * width));
      }
      return Status::Ok();
    case proto::FRAME_PNG_GRAY8:
      return CheckPngHeader(frame.data(), height, width);
    default:
      return InvalidArgumentError("unknown frame encoding " +
                                  std::to_string(frame.encoding()));
  }
}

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
        " does not decode to " + Shape(height, width) + " gray");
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

Status CompressFrameToPng(int png_level, proto::Frame* frame) {
  if (frame->encoding() != proto::FRAME_RAW_GRAY8) return Status::Ok();
  XG_RETURN_IF_ERROR(
      ValidateFrameHeader(*frame, frame->height(), frame->width()));
  const std::string raw = frame->data();
  return EncodeGrayFrame(reinterpret_cast<const uint8_t*>(raw.data()),
                         frame->height(), frame->width(),
                         proto::FRAME_PNG_GRAY8, png_level, frame);
}

}  // namespace xgdrl::transport
