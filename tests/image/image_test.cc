#include "env/image/image.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

namespace xgdrl::env {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "xgdrl_image_" + std::to_string(getpid()) +
         "_" + name;
}

TEST(GrayTest, UsesOpenCvFixedPointWeights) {
  // Pure red, green, blue, the CarRacing grass and an arbitrary colour.
  const std::vector<uint8_t> rgb = {255, 0,   0,   0,   255, 0,   0, 0,
                                    255, 102, 230, 102, 17,  200, 90};
  std::vector<uint8_t> gray, paper;
  ASSERT_TRUE(ToGray(rgb, 5, 1, GrayWeights::kRgb, &gray).ok());
  ASSERT_TRUE(ToGray(rgb, 5, 1, GrayWeights::kPaper, &paper).ok());
  ASSERT_EQ(gray.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const int r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
    EXPECT_EQ(gray[i], (4899 * r + 9617 * g + 1868 * b + 8192) >> 14) << i;
    EXPECT_EQ(paper[i], (1868 * r + 9617 * g + 4899 * b + 8192) >> 14) << i;
  }
  EXPECT_EQ(gray[0], 76);   // 0.299 * 255
  EXPECT_EQ(paper[0], 29);  // 0.114 * 255: red and blue swapped
}

TEST(GrayTest, RejectsWrongSizes) {
  std::vector<uint8_t> gray;
  EXPECT_EQ(
      ToGray(std::vector<uint8_t>(10), 2, 2, GrayWeights::kRgb, &gray).code(),
      StatusCode::kInvalidArgument);
  EXPECT_EQ(ToGray({}, 0, 0, GrayWeights::kRgb, &gray).code(),
            StatusCode::kInvalidArgument);
}

TEST(PngTest, RoundTripKeepsRgbOrder) {
  const int w = 7, h = 5;
  std::vector<uint8_t> rgb(w * h * 3);
  for (int i = 0; i < w * h; ++i) {
    rgb[3 * i] = static_cast<uint8_t>(200 + i % 50);  // red dominant
    rgb[3 * i + 1] = static_cast<uint8_t>(i * 7);
    rgb[3 * i + 2] = static_cast<uint8_t>(10 + i);
  }
  const std::string path = TempPath("round_trip.png");
  ASSERT_TRUE(WritePng(path, rgb, w, h).ok());
  // OpenCV reads BGR: channel 2 must hold our red.
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(bgr.rows, h);
  ASSERT_EQ(bgr.cols, w);
  ASSERT_EQ(bgr.channels(), 3);
  for (int i = 0; i < w * h; ++i) {
    const cv::Vec3b px = bgr.at<cv::Vec3b>(i / w, i % w);
    EXPECT_EQ(px[2], rgb[3 * i]);
    EXPECT_EQ(px[1], rgb[3 * i + 1]);
    EXPECT_EQ(px[0], rgb[3 * i + 2]);
  }
  auto back = ReadRgb(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->width, w);
  EXPECT_EQ(back->height, h);
  EXPECT_EQ(back->pixels, rgb);
  std::remove(path.c_str());
}

TEST(PngTest, ReportsBadPathsAndSizes) {
  const std::vector<uint8_t> rgb(4 * 4 * 3, 9);
  const Status unwritable =
      WritePng("/nonexistent_dir_xgdrl/frame.png", rgb, 4, 4);
  EXPECT_EQ(unwritable.code(), StatusCode::kUnavailable);
  EXPECT_NE(unwritable.message().find("/nonexistent_dir_xgdrl/frame.png"),
            std::string::npos);
  EXPECT_EQ(WritePng(TempPath("bad.png"), rgb, 5, 4).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadRgb(TempPath("missing.png")).status().code(),
            StatusCode::kNotFound);
}

}  // namespace
}  // namespace xgdrl::env
