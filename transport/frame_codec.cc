#include "transport/frame_codec.h"

#include <algorithm>
#include <cstring>

#include "transport/png_writer.h"

namespace xgdrl::transport {

std::string FrameShape(uint32_t h, uint32_t w) {
  return std::to_string(h) + "x" + std::to_string(w);
}

namespace {

constexpr uint8_t kPngSignature[8] = {0x89, 'P',  'N',  'G',
                                      '\r', '\n', 0x1a, '\n'};
constexpr uint8_t kPngColorGray = 0;

uint32_t ReadBigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) |
         (uint32_t{p[2]} << 8) | uint32_t{p[3]};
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
    return InvalidArgumentError("PNG is " + FrameShape(png_height, png_width) +
                                ", expected " + FrameShape(height, width));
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
      if (height == 0 || width == 0) {
        return InvalidArgumentError("an empty frame has no PNG");
      }
      frame->set_data(EncodePngGray8(pixels, height, width, png_level));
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
                                " is " +
                                FrameShape(frame.height(), frame.width()) +
                                ", expected " + FrameShape(height, width));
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
