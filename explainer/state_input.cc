#include "explainer/state_input.h"

#include "transport/frame_codec.h"

namespace xgdrl::explainer {

Status DecodeFrames(
    const google::protobuf::RepeatedPtrField<proto::Frame>& frames, int depth,
    int size, std::vector<uint8_t>* pixels) {
  if (frames.size() != depth) {
    return InvalidArgumentError("a state needs " + std::to_string(depth) +
                                " frames, got " +
                                std::to_string(frames.size()));
  }
  const size_t frame_bytes = size_t(size) * size;
  pixels->assign(frame_bytes * depth, 0);
  std::vector<uint8_t> one;
  for (int i = 0; i < depth; ++i) {
    Status s = transport::DecodeGrayFrame(frames[i], size, size, &one);
    if (!s.ok()) return s.WithContext("frame " + std::to_string(i));
    std::copy(one.begin(), one.end(), pixels->begin() + i * frame_bytes);
  }
  return Status::Ok();
}

std::vector<float> ToNetworkInput(const std::vector<uint8_t>& pixels) {
  std::vector<float> input(pixels.size());
  for (size_t i = 0; i < pixels.size(); ++i) input[i] = pixels[i] / 255.0f;
  return input;
}

Status AppendPngFrames(const std::vector<uint8_t>& pixels, int depth, int size,
                       google::protobuf::RepeatedPtrField<proto::Frame>* out) {
  const size_t frame_bytes = size_t(size) * size;
  if (pixels.size() != frame_bytes * depth) {
    return InvalidArgumentError("pixel buffer does not hold the frames");
  }
  for (int i = 0; i < depth; ++i) {
    proto::Frame* frame = out->Add();
    frame->set_frame_id(i);
    XG_RETURN_IF_ERROR(
        transport::EncodeGrayFrame(pixels.data() + i * frame_bytes, size, size,
                                   proto::FRAME_PNG_GRAY8, 1, frame));
  }
  return Status::Ok();
}

}  // namespace xgdrl::explainer
