#include "env/image/video_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <opencv2/videoio.hpp>

namespace xgdrl::env {
namespace {

TEST(VideoWriterTest, WritesAnMp4ThatOpenCvCanRead) {
  const std::string path =
      ::testing::TempDir() + "xgdrl_video_" + std::to_string(getpid()) + ".mp4";
  auto video = VideoWriter::Open(path, 64, 48, 50);
  ASSERT_TRUE(video.ok()) << video.status();
  for (int i = 0; i < 10; ++i) {
    std::vector<uint8_t> rgb(64 * 48 * 3, static_cast<uint8_t>(20 * i));
    ASSERT_TRUE((*video)->Write(rgb).ok());
  }
  EXPECT_EQ((*video)->frames_written(), 10);
  ASSERT_TRUE((*video)->Close().ok());
  EXPECT_EQ((*video)->Write(std::vector<uint8_t>(64 * 48 * 3)).code(),
            StatusCode::kFailedPrecondition);
  cv::VideoCapture capture(path);
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) {
    EXPECT_EQ(frame.cols, 64);
    EXPECT_EQ(frame.rows, 48);
    ++frames;
  }
  EXPECT_EQ(frames, 10);
  std::remove(path.c_str());
}

TEST(VideoWriterTest, ReportsBadPathsAndSizes) {
  EXPECT_EQ(VideoWriter::Open("/nonexistent_dir_xgdrl/v.mp4", 64, 48, 50)
                .status()
                .code(),
            StatusCode::kUnavailable);
  EXPECT_EQ(VideoWriter::Open(::testing::TempDir() + "x.mp4", 0, 48, 50)
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  const std::string path = ::testing::TempDir() + "xgdrl_video_size_" +
                           std::to_string(getpid()) + ".mp4";
  auto video = VideoWriter::Open(path, 64, 48, 50);
  ASSERT_TRUE(video.ok()) << video.status();
  EXPECT_EQ((*video)->Write(std::vector<uint8_t>(10)).code(),
            StatusCode::kInvalidArgument);
  ASSERT_TRUE((*video)->Close().ok());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace xgdrl::env
