#include "transport/png_writer.h"

#include <google/protobuf/io/gzip_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "common/check.h"

namespace xgdrl::transport {
namespace {

// CRC-32 (ISO 3309, the polynomial PNG chunks use), table-driven.
uint32_t Crc32(const uint8_t* data, size_t n, uint32_t crc = 0) {
  static const std::array<uint32_t, 256> kTable = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (size_t i = 0; i < n; ++i)
    crc = kTable[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

void PutBigEndian32(uint32_t v, std::string* out) {
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                         static_cast<char>(v >> 8), static_cast<char>(v)};
  out->append(bytes, 4);
}

// length, type, data, CRC of type + data.
void PutChunk(const char type[4], const std::string& data, std::string* out) {
  PutBigEndian32(static_cast<uint32_t>(data.size()), out);
  const size_t start = out->size();
  out->append(type, 4);
  out->append(data);
  PutBigEndian32(Crc32(reinterpret_cast<const uint8_t*>(out->data()) + start,
                       out->size() - start),
                 out);
}

uint8_t Paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return static_cast<uint8_t>(a);
  return static_cast<uint8_t>(pb <= pc ? b : c);
}

// Writes filter byte + filtered row to out (width + 1 bytes); prev is the
// row above (zeros for the first row).
void FilterRow(const uint8_t* row, const uint8_t* prev, uint32_t width,
               std::array<std::vector<uint8_t>, 5>* candidates, uint8_t* out) {
  for (int f = 0; f < 5; ++f) {
    uint8_t* d = (*candidates)[f].data();
    for (uint32_t i = 0; i < width; ++i) {
      const int a = i > 0 ? row[i - 1] : 0, b = prev[i];
      const int c = i > 0 ? prev[i - 1] : 0;
      int predicted = 0;
      switch (f) {
        case 1:
          predicted = a;
          break;
        case 2:
          predicted = b;
          break;
        case 3:
          predicted = (a + b) / 2;
          break;
        case 4:
          predicted = Paeth(a, b, c);
          break;
        default:
          break;
      }
      d[i] = static_cast<uint8_t>(row[i] - predicted);
    }
  }
  int best = 0;
  uint64_t best_cost = ~uint64_t{0};
  for (int f = 0; f < 5; ++f) {
    uint64_t cost = 0;
    for (uint8_t v : (*candidates)[f]) cost += std::abs(static_cast<int8_t>(v));
    if (cost < best_cost) {
      best_cost = cost;
      best = f;
    }
  }
  out[0] = static_cast<uint8_t>(best);
  std::memcpy(out + 1, (*candidates)[best].data(), width);
}

}  // namespace

std::string EncodePngGray8(const uint8_t* pixels, uint32_t height,
                           uint32_t width, int level) {
  XG_CHECK(width >= 1 && height >= 1 && width < (1u << 31) &&
           height < (1u << 31))
      << "PNG of " << height << "x" << width;
  const size_t stride = size_t{width} + 1;
  std::vector<uint8_t> filtered(stride * height);
  std::array<std::vector<uint8_t>, 5> candidates;
  for (auto& c : candidates) c.resize(width);
  const std::vector<uint8_t> zeros(width, 0);
  for (uint32_t y = 0; y < height; ++y) {
    const uint8_t* row = pixels + size_t{y} * width;
    const uint8_t* prev = y > 0 ? row - width : zeros.data();
    FilterRow(row, prev, width, &candidates, filtered.data() + y * stride);
  }

  std::string idat;
  {
    namespace io = google::protobuf::io;
    io::StringOutputStream sink(&idat);
    io::GzipOutputStream::Options options;
    options.format = io::GzipOutputStream::ZLIB;
    options.compression_level = std::clamp(level, 0, 9);
    io::GzipOutputStream zlib(&sink, options);
    size_t done = 0;
    while (done < filtered.size()) {
      void* buffer = nullptr;
      int size = 0;
      XG_CHECK(zlib.Next(&buffer, &size))
          << "zlib: " << zlib.ZlibErrorMessage();
      const size_t n =
          std::min(filtered.size() - done, static_cast<size_t>(size));
      std::memcpy(buffer, filtered.data() + done, n);
      done += n;
      zlib.BackUp(size - static_cast<int>(n));
    }
    XG_CHECK(zlib.Close()) << "zlib: " << zlib.ZlibErrorMessage();
  }

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  PutBigEndian32(width, &ihdr);
  PutBigEndian32(height, &ihdr);
  ihdr.append("\x08\x00\x00\x00\x00",
              5);  // 8-bit, gray, deflate, -, no interlace
  PutChunk("IHDR", ihdr, &png);
  PutChunk("IDAT", idat, &png);
  PutChunk("IEND", std::string(), &png);
  return png;
}

}  // namespace xgdrl::transport
