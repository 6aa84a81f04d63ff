// EncodePngGray8: an 8-bit gray image as a PNG file (RFC 2083), in memory.
//
// The actor compresses every observation frame it sends. OpenCV's
// imgcodecs would do this too, but loading it maps GDAL, Poppler, GDCM and
// their kin into every actor (about 30 MB resident measured, of an actor's
// ~120 MB); this writer needs only zlib, through protobuf's
// GzipOutputStream. Any PNG decoder (the replay and the learner use
// OpenCV's) reads the result back losslessly.
//
// Rows are filtered as libpng does by default: each row takes the filter
// (None, Sub, Up, Average, Paeth) whose output has the smallest sum of
// absolute values as signed bytes. Pure function; thread-safe.
#ifndef XGDRL_TRANSPORT_PNG_WRITER_H_
#define XGDRL_TRANSPORT_PNG_WRITER_H_

#include <cstdint>
#include <string>

namespace xgdrl::transport {

// pixels: height rows of width bytes. level: zlib effort 0..9 (clamped).
// REQUIRES: 1 <= width, height <= 2^31 - 1.
std::string EncodePngGray8(const uint8_t* pixels, uint32_t height,
                           uint32_t width, int level);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_PNG_WRITER_H_
