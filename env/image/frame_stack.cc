#include "env/image/frame_stack.h"

#include <algorithm>
#include <string>

namespace xgdrl::env {

FrameStack::FrameStack(int depth, int width, int height)
    : depth_(depth), width_(width), height_(height) {
  XG_CHECK(depth >= 1 && width >= 1 && height >= 1)
      << "FrameStack " << depth << "x" << width << "x" << height;
  frames_.resize(static_cast<size_t>(size()));
}

Status FrameStack::CheckFrame(const std::vector<uint8_t>& gray) const {
  if (static_cast<int>(gray.size()) != frame_size()) {
    return InvalidArgumentError("frame stack wants " + std::to_string(width_) +
                                "x" + std::to_string(height_) +
                                " gray frames (" +
                                std::to_string(frame_size()) + " bytes), got " +
                                std::to_string(gray.size()) + " bytes");
  }
  return Status::Ok();
}

Status FrameStack::Reset(const std::vector<uint8_t>& gray) {
  XG_RETURN_IF_ERROR(CheckFrame(gray));
  for (int i = 0; i < depth_; ++i) {
    std::copy(gray.begin(), gray.end(), frames_.begin() + i * frame_size());
  }
  oldest_ = 0;
  filled_ = true;
  return Status::Ok();
}

Status FrameStack::Push(const std::vector<uint8_t>& gray) {
  if (!filled_) return FailedPreconditionError("FrameStack::Push before Reset");
  XG_RETURN_IF_ERROR(CheckFrame(gray));
  // The oldest slot becomes the newest.
  std::copy(gray.begin(), gray.end(), frames_.begin() + oldest_ * frame_size());
  oldest_ = (oldest_ + 1) % depth_;
  return Status::Ok();
}

const uint8_t* FrameStack::Slot(int age_from_oldest) const {
  return frames_.data() +
         static_cast<size_t>((oldest_ + age_from_oldest) % depth_) *
             frame_size();
}

void FrameStack::WriteFloat(float* out) const {
  XG_CHECK(filled_) << "FrameStack::WriteFloat before Reset";
  constexpr float kScale = 1.0f / 255.0f;
  for (int k = 0; k < depth_; ++k) {
    const uint8_t* src = Slot(k);
    for (int i = 0; i < frame_size(); ++i) *out++ = src[i] * kScale;
  }
}

void FrameStack::WriteUint8(uint8_t* out) const {
  XG_CHECK(filled_) << "FrameStack::WriteUint8 before Reset";
  for (int k = 0; k < depth_; ++k) {
    out = std::copy(Slot(k), Slot(k) + frame_size(), out);
  }
}

}  // namespace xgdrl::env
