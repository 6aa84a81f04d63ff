// Encoding of 8-bit gray observation frames for the wire and for storage
// (proto::Frame, FRAME_RAW_GRAY8 or FRAME_PNG_GRAY8). PNG encoding is
// transport/png_writer.h (zlib only); decoding is OpenCV's, in
// frame_decode.cc, so an encoder-only process never loads imgcodecs.
//
// Decoding validates everything a peer controls before allocating: declared
// and actual dimensions must equal the expected ones (a PNG header is checked
// before it is decompressed), and a decode failure is InvalidArgument.
// Thread-compatible (pure functions).
#ifndef XGDRL_TRANSPORT_FRAME_CODEC_H_
#define XGDRL_TRANSPORT_FRAME_CODEC_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "proto/wire.pb.h"

namespace xgdrl::transport {

// Fills frame->{height,width,encoding,data} from height*width row-major
// pixels. png_level is 0..9 (zlib effort). frame_id is left unchanged.
Status EncodeGrayFrame(const uint8_t* pixels, uint32_t height, uint32_t width,
                       proto::FrameEncoding encoding, int png_level,
                       proto::Frame* frame);

// Checks encoding, declared shape == (height, width) and, for PNG, the IHDR
// (size, 8-bit gray) without decompressing. Cheap: use it on every receive.
Status ValidateFrameHeader(const proto::Frame& frame, uint32_t height,
                           uint32_t width);

// Decodes into height*width pixels (resized). Validates first.
Status DecodeGrayFrame(const proto::Frame& frame, uint32_t height,
                       uint32_t width, std::vector<uint8_t>* pixels);

// Rebuilds a stacked state from a SampleBatch: decodes batch.frames[i] for
// each i in `indices` (oldest first) into stack * height * width pixels.
// InvalidArgument on an index out of range or a bad frame.
Status DecodeStack(const proto::SampleBatch& batch,
                   const google::protobuf::RepeatedField<uint32_t>& indices,
                   uint32_t height, uint32_t width, std::vector<uint8_t>* out);

// "HxW", for messages.
std::string FrameShape(uint32_t height, uint32_t width);

// Re-encodes `frame` in place as FRAME_PNG_GRAY8 if it is raw.
Status CompressFrameToPng(int png_level, proto::Frame* frame);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_FRAME_CODEC_H_
