// FrameStack: the last `depth` gray frames, oldest first, as the network's
// input (the paper stacks 3 grayscale 96x96 frames, car_racing.md 8).
//
//   FrameStack stack;                  // 3 x 96 x 96
//   XG_RETURN_IF_ERROR(stack.Reset(gray0));   // 3 copies of the reset frame
//   XG_RETURN_IF_ERROR(stack.Push(gray1));    // drops the oldest
//   stack.WriteFloat(input);           // [3][96][96] in [0, 1]
//
// Not thread-safe; a value type (copyable).
#ifndef XGDRL_ENV_IMAGE_FRAME_STACK_H_
#define XGDRL_ENV_IMAGE_FRAME_STACK_H_

#include <cstdint>
#include <vector>

#include "common/status.h"

namespace xgdrl::env {

class FrameStack {
 public:
  // REQUIRES: depth, width, height >= 1.
  explicit FrameStack(int depth = 3, int width = 96, int height = 96);

  int depth() const { return depth_; }
  int frame_size() const { return width_ * height_; }
  // depth * width * height: the element count of WriteFloat/WriteUint8.
  int size() const { return depth_ * frame_size(); }

  // Fills every slot with `gray` (width*height bytes, rows top first).
  // InvalidArgument on a size mismatch.
  Status Reset(const std::vector<uint8_t>& gray);

  // Appends the newest frame, dropping the oldest. FailedPrecondition
  // before the first Reset; InvalidArgument on a size mismatch.
  Status Push(const std::vector<uint8_t>& gray);

  // Channel-major [depth][height][width], channel 0 = oldest.
  // REQUIRES: Reset was called; out holds size() elements.
  void WriteFloat(float* out) const;  // value / 255, in [0, 1]
  void WriteUint8(uint8_t* out) const;

 private:
  Status CheckFrame(const std::vector<uint8_t>& gray) const;
  const uint8_t* Slot(int age_from_oldest) const;

  int depth_;
  int width_;
  int height_;
  std::vector<uint8_t> frames_;  // ring of depth_ frames
  int oldest_ = 0;               // ring index of the oldest frame
  bool filled_ = false;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_IMAGE_FRAME_STACK_H_
