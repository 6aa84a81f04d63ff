#include "env/image/frame_stack.h"

#include <gtest/gtest.h>

namespace xgdrl::env {
namespace {

std::vector<uint8_t> Frame(uint8_t base, int n) {
  std::vector<uint8_t> f(n);
  for (int i = 0; i < n; ++i) f[i] = static_cast<uint8_t>(base + i % 5);
  return f;
}

TEST(FrameStackTest, ResetFillsCopiesAndPushShiftsOldestFirst) {
  FrameStack stack(3, 4, 2);  // 3 frames of 4x2
  const int n = 8;
  ASSERT_EQ(stack.size(), 24);
  ASSERT_TRUE(stack.Reset(Frame(10, n)).ok());
  std::vector<uint8_t> out(stack.size());
  stack.WriteUint8(out.data());
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(
        std::vector<uint8_t>(out.begin() + k * n, out.begin() + (k + 1) * n),
        Frame(10, n));
  }
  ASSERT_TRUE(stack.Push(Frame(20, n)).ok());
  ASSERT_TRUE(stack.Push(Frame(30, n)).ok());
  ASSERT_TRUE(stack.Push(Frame(40, n)).ok());  // drops the reset frames
  stack.WriteUint8(out.data());
  std::vector<uint8_t> want = Frame(20, n);
  for (uint8_t base : {30, 40}) {
    const auto f = Frame(base, n);
    want.insert(want.end(), f.begin(), f.end());
  }
  EXPECT_EQ(out, want);
  std::vector<float> f(stack.size());
  stack.WriteFloat(f.data());
  for (int i = 0; i < stack.size(); ++i) {
    EXPECT_FLOAT_EQ(f[i], want[i] / 255.0f) << i;
  }
}

TEST(FrameStackTest, FloatOutputIsChannelMajorInUnitRange) {
  FrameStack stack;  // 3 x 96 x 96
  std::vector<uint8_t> black(96 * 96, 0), white(96 * 96, 255);
  ASSERT_TRUE(stack.Reset(black).ok());
  ASSERT_TRUE(stack.Push(white).ok());
  std::vector<float> f(stack.size());
  stack.WriteFloat(f.data());
  // [oldest black, black, newest white].
  EXPECT_EQ(f[0], 0.0f);
  EXPECT_EQ(f[2 * 96 * 96 - 1], 0.0f);
  EXPECT_EQ(f[2 * 96 * 96], 1.0f);
  EXPECT_EQ(f[3 * 96 * 96 - 1], 1.0f);
}

TEST(FrameStackTest, ReportsMisuse) {
  FrameStack stack(3, 4, 2);
  EXPECT_EQ(stack.Push(Frame(1, 8)).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(stack.Reset(Frame(1, 7)).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(stack.Reset(Frame(1, 8)).ok());
  EXPECT_EQ(stack.Push(Frame(1, 9)).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace xgdrl::env
