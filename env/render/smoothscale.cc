#include "env/render/smoothscale.h"

#include <vector>

#include "common/check.h"

namespace xgdrl::env {
namespace {

// One pass of the filter along a line of `n_src` pixels (3 channels, `step`
// bytes apart) into `n_dst` pixels. The arithmetic (32-bit counters, >>16
// truncations, the reciprocal) follows pygame's C filter.
void ShrinkLine(const uint8_t* src, int n_src, int src_step, uint8_t* dst,
                int n_dst, int dst_step) {
  const int space = static_cast<int>(0x10000LL * n_src / n_dst);
  const int recip = static_cast<int>(0x100000000LL / space);
  uint32_t acc[3] = {0, 0, 0};
  int counter = space;
  for (int i = 0; i < n_src; ++i, src += src_step) {
    if (counter > 0x10000) {
      for (int c = 0; c < 3; ++c) acc[c] += src[c];
      counter -= 0x10000;
    } else {
      const int frac = 0x10000 - counter;
      for (int c = 0; c < 3; ++c) {
        dst[c] = static_cast<uint8_t>(
            ((acc[c] + ((src[c] * counter) >> 16)) * recip) >> 16);
        acc[c] = (src[c] * frac) >> 16;
      }
      dst += dst_step;
      counter = space - frac;
    }
  }
}

}  // namespace

void SmoothscaleShrink(const uint8_t* src, int src_w, int src_h, uint8_t* dst,
                       int dst_w, int dst_h) {
  XG_CHECK(dst_w >= 1 && dst_w < src_w && dst_h >= 1 && dst_h < src_h)
      << "smoothscale shrink " << src_w << "x" << src_h << " -> " << dst_w
      << "x" << dst_h;
  std::vector<uint8_t> tmp(static_cast<size_t>(dst_w) * src_h * 3);
  for (int y = 0; y < src_h; ++y) {
    ShrinkLine(src + static_cast<size_t>(y) * src_w * 3, src_w, 3,
               tmp.data() + static_cast<size_t>(y) * dst_w * 3, dst_w, 3);
  }
  for (int x = 0; x < dst_w; ++x) {
    ShrinkLine(tmp.data() + x * 3, src_h, dst_w * 3, dst + x * 3, dst_h,
               dst_w * 3);
  }
}

std::array<uint8_t, 256> SmoothscaleFlatLut(int src_w, int src_h, int dst_w,
                                            int dst_h) {
  // Run both passes on a flat line per value and take the most common
  // output (the boundary truncations differ slightly between pixels).
  std::array<uint8_t, 256> lut{};
  auto flat_pass = [](int value, int n_src, int n_dst) {
    std::vector<uint8_t> line(static_cast<size_t>(n_src) * 3,
                              static_cast<uint8_t>(value));
    std::vector<uint8_t> out(static_cast<size_t>(n_dst) * 3);
    ShrinkLine(line.data(), n_src, 3, out.data(), n_dst, 3);
    int count[256] = {0};
    for (int i = 0; i < n_dst; ++i) ++count[out[3 * i]];
    int best = 0;
    for (int v = 1; v < 256; ++v) {
      if (count[v] > count[best]) best = v;
    }
    return best;
  };
  for (int v = 0; v < 256; ++v) {
    lut[v] = static_cast<uint8_t>(
        flat_pass(flat_pass(v, src_w, dst_w), src_h, dst_h));
  }
  return lut;
}

}  // namespace xgdrl::env
