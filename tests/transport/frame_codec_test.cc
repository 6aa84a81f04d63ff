#include "transport/frame_codec.h"

#include <gtest/gtest.h>

namespace xgdrl::transport {
namespace {

std::vector<uint8_t> Pattern(uint32_t h, uint32_t w) {
  std::vector<uint8_t> p(size_t{h} * w);
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x)
      p[y * w + x] = (x / 8 + y / 8) % 2 ? 100 : 200;
  }
  return p;
}

TEST(FrameCodecTest, PngAndRawRoundTripExactly) {
  const auto pixels = Pattern(96, 96);
  for (auto enc : {proto::FRAME_RAW_GRAY8, proto::FRAME_PNG_GRAY8}) {
    proto::Frame f;
    ASSERT_TRUE(EncodeGrayFrame(pixels.data(), 96, 96, enc, 6, &f).ok());
    std::vector<uint8_t> out;
    ASSERT_TRUE(DecodeGrayFrame(f, 96, 96, &out).ok());
    EXPECT_EQ(out, pixels);
  }
}

TEST(FrameCodecTest, PngIsSmallerThanRaw) {
  const auto pixels = Pattern(96, 96);
  proto::Frame f;
  ASSERT_TRUE(
      EncodeGrayFrame(pixels.data(), 96, 96, proto::FRAME_RAW_GRAY8, 6, &f)
          .ok());
  ASSERT_TRUE(CompressFrameToPng(6, &f).ok());
  EXPECT_EQ(f.encoding(), proto::FRAME_PNG_GRAY8);
  EXPECT_LT(f.data().size(), 9216u / 4);
}

TEST(FrameCodecTest, RejectsShapeLiesBeforeDecoding) {
  const auto pixels = Pattern(96, 96);
  proto::Frame f;
  ASSERT_TRUE(
      EncodeGrayFrame(pixels.data(), 96, 96, proto::FRAME_PNG_GRAY8, 6, &f)
          .ok());
  // Declared shape differs from the expected one.
  EXPECT_FALSE(ValidateFrameHeader(f, 84, 84).ok());
  // Declared shape matches but the PNG itself is another size.
  const auto small = Pattern(48, 48);
  proto::Frame g;
  ASSERT_TRUE(
      EncodeGrayFrame(small.data(), 48, 48, proto::FRAME_PNG_GRAY8, 6, &g)
          .ok());
  g.set_height(96);
  g.set_width(96);
  Status s = ValidateFrameHeader(g, 96, 96);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("PNG is 48x48"), std::string::npos) << s;
  // Raw frame with the wrong byte count; PNG with corrupt body.
  proto::Frame raw;
  raw.set_height(96);
  raw.set_width(96);
  raw.set_encoding(proto::FRAME_RAW_GRAY8);
  raw.set_data(std::string(100, 'x'));
  EXPECT_FALSE(ValidateFrameHeader(raw, 96, 96).ok());
  proto::Frame corrupt = f;
  corrupt.mutable_data()->resize(40);
  std::vector<uint8_t> out;
  EXPECT_EQ(DecodeGrayFrame(corrupt, 96, 96, &out).code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace xgdrl::transport
