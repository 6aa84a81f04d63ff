// A frame's bytes as the replay, the learner and the explainer decode them
// (transport/frame_codec.h). The first byte picks the declared encoding and
// the expected shape, the rest is the payload.
#include <vector>

#include "transport/frame_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint32_t side = 1 + (data[0] & 0x3f);  // 1..64
  xgdrl::proto::Frame frame;
  frame.set_encoding((data[0] & 0x40) != 0 ? xgdrl::proto::FRAME_RAW_GRAY8
                                           : xgdrl::proto::FRAME_PNG_GRAY8);
  frame.set_height(side);
  frame.set_width(side);
  frame.set_data(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<uint8_t> pixels;
  if (xgdrl::transport::ValidateFrameHeader(frame, side, side).ok()) {
    (void)xgdrl::transport::DecodeGrayFrame(frame, side, side, &pixels);
  }
  (void)xgdrl::transport::DecodeGrayFrame(frame, 96, 96, &pixels);
  return 0;
}
