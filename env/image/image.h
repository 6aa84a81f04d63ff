// Image utilities on OpenCV for CarRacing frames: grayscale conversion and
// PNG files. Frames are tightly packed uint8 rows, top row first; colour
// frames are RGB (HxWx3), as the renderer writes them. All functions are
// pure or touch only the named file; thread-safe.
#ifndef XGDRL_ENV_IMAGE_IMAGE_H_
#define XGDRL_ENV_IMAGE_IMAGE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace xgdrl::env {

// Which weights turn RGB into gray. Both use OpenCV's 8-bit fixed point
// (cv::cvtColor, 14-bit coefficients, rounded):
enum class GrayWeights {
  // COLOR_RGB2GRAY, the proper luma: (4899 R + 9617 G + 1868 B + 8192) >> 14,
  // i.e. 0.299 R + 0.587 G + 0.114 B.
  kRgb,
  // What the paper's code did: COLOR_BGR2GRAY applied to an RGB frame, so
  // red and blue swap weights: (1868 R + 9617 G + 4899 B + 8192) >> 14,
  // i.e. 0.114 R + 0.587 G + 0.299 B (car_racing.md 8).
  kPaper,
};

// InvalidArgument unless width, height >= 1 and rgb holds width*height*3
// bytes.
Status CheckRgb(const std::vector<uint8_t>& rgb, int width, int height);

// Writes width*height gray bytes. InvalidArgument if a size is < 1 or the
// input does not hold width*height*3 bytes.
Status ToGray(const std::vector<uint8_t>& rgb, int width, int height,
              GrayWeights weights, std::vector<uint8_t>* gray);

// Writes an RGB frame to a PNG file with the colours as given (OpenCV
// stores BGR, so the channels are swapped on the way out).
// InvalidArgument for a size mismatch; Unavailable if the file cannot be
// written (missing directory, no permission).
Status WritePng(const std::string& path, const std::vector<uint8_t>& rgb,
                int width, int height);

// A decoded image, RGB or gray (channels 3 or 1).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<uint8_t> pixels;  // height x width x channels
};

// Reads a PNG (or any format cv::imread knows) as RGB. NotFound if the file
// is missing or not an image.
StatusOr<Image> ReadRgb(const std::string& path);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_IMAGE_IMAGE_H_
