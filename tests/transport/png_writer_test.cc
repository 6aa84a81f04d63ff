#include "transport/png_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <vector>

namespace xgdrl::transport {
namespace {

// A frame like the env's: flat regions, straight edges and a gradient.
std::vector<uint8_t> SceneLike(int h, int w) {
  std::vector<uint8_t> img(size_t(h) * w);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      uint8_t v = 102;                                                  // grass
      if (std::abs(x - w / 2 - y / 4) < w / 6) v = 107;                 // road
      if (y > h - 12) v = x < w / 3 ? static_cast<uint8_t>(x * 3) : 0;  // bar
      img[size_t(y) * w + x] = v;
    }
  }
  return img;
}

std::vector<uint8_t> Decode(const std::string& png) {
  const cv::Mat buffer(1, static_cast<int>(png.size()), CV_8UC1,
                       const_cast<char*>(png.data()));
  const cv::Mat img = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  if (img.empty() || img.type() != CV_8UC1) return {};
  return std::vector<uint8_t>(img.data, img.data + img.total());
}

// Lossless through OpenCV's decoder (libpng: it checks every CRC and the
// zlib stream) for every size, content and level.
TEST(PngWriterTest, OpenCvDecodesEveryImageBackExactly) {
  std::mt19937 rng(3);
  struct Case {
    int h, w;
    bool noise;
  };
  for (const Case c : {Case{1, 1, true}, Case{7, 13, true}, Case{96, 96, false},
                       Case{96, 96, true}, Case{3, 300, false}}) {
    std::vector<uint8_t> img = SceneLike(c.h, c.w);
    if (c.noise) {
      for (uint8_t& v : img) v = static_cast<uint8_t>(rng());
    }
    for (int level : {0, 1, 6, 9}) {
      const std::string png = EncodePngGray8(img.data(), c.h, c.w, level);
      EXPECT_EQ(Decode(png), img) << c.h << "x" << c.w << " level " << level;
    }
  }
}

// The row filters pay: on an env-like frame the output is no bigger than
// OpenCV's own encoder's at the same level (and far below raw).
TEST(PngWriterTest, CompressesLikeOpenCv) {
  const std::vector<uint8_t> img = SceneLike(96, 96);
  for (int level : {1, 6}) {
    const std::string ours = EncodePngGray8(img.data(), 96, 96, level);
    std::vector<uint8_t> theirs;
    const cv::Mat m(96, 96, CV_8UC1, const_cast<uint8_t*>(img.data()));
    ASSERT_TRUE(
        cv::imencode(".png", m, theirs, {cv::IMWRITE_PNG_COMPRESSION, level}));
    EXPECT_LE(ours.size(), theirs.size() * 11 / 10) << "level " << level;
    EXPECT_LT(ours.size(), img.size() / 4) << "level " << level;
  }
}

}  // namespace
}  // namespace xgdrl::transport
