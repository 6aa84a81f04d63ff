#include "env/render/canvas.h"

#include <algorithm>
#include <cstring>

#if defined(__AVX512BW__) && defined(__AVX512VBMI__)
#include <immintrin.h>
// GCC 12's AVX-512 intrinsics pass _mm*_undefined_*() to the builtins, which
// -Wmaybe-uninitialized reports at every use (GCC bug 105593).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "env/render/cpu_canvas.h"
#include "env/render/osmesa_canvas.h"

namespace xgdrl::env {

Canvas::Canvas(int width, int height, int supersample)
    : width_(width), height_(height), supersample_(supersample) {
  // sum of ss*ss samples -> rounded mean: a table lookup instead of an
  // integer division per byte (which cost ~100 us per 96x96 frame).
  average_.resize(static_cast<size_t>(255 * supersample * supersample + 1));
  std::array<uint8_t, 256> identity;
  for (int v = 0; v < 256; ++v) identity[v] = static_cast<uint8_t>(v);
  SetOutputLut(identity);
}

void Canvas::Clear(Rgb color) {
  clear_ = color;
  vertices_.clear();
  queued_polygons_ = 0;
  transform_ = Affine2();
}

void Canvas::FillPolygon(const Vec2* pts, int n, Rgb color) {
  XG_CHECK(n >= 3) << "a polygon needs 3 vertices, got " << n;
  // Transform into supersampled pixels once; the same points serve the cull
  // test and the triangle fan.
  constexpr int kMaxVertices = 16;
  XG_CHECK(n <= kMaxVertices) << "polygon with " << n << " vertices";
  Vec2 p[kMaxVertices];
  const float ss = static_cast<float>(supersample_);
  float min_x = 1e30f, max_x = -1e30f, min_y = 1e30f, max_y = -1e30f;
  for (int i = 0; i < n; ++i) {
    p[i] = transform_.Apply(pts[i]);
    p[i].x *= ss;
    p[i].y *= ss;
    min_x = std::min(min_x, p[i].x);
    max_x = std::max(max_x, p[i].x);
    min_y = std::min(min_y, p[i].y);
    max_y = std::max(max_y, p[i].y);
  }
  if (max_x <= 0 || max_y <= 0 || min_x >= width_ * ss ||
      min_y >= height_ * ss || max_x - min_x <= 0 || max_y - min_y <= 0) {
    return;
  }
  const Vertex v0{p[0].x, p[0].y, {color.r, color.g, color.b, 255}};
  for (int i = 1; i + 1 < n; ++i) {
    vertices_.push_back(v0);
    vertices_.push_back({p[i].x, p[i].y, {color.r, color.g, color.b, 255}});
    vertices_.push_back(
        {p[i + 1].x, p[i + 1].y, {color.r, color.g, color.b, 255}});
  }
  ++queued_polygons_;
}

void Canvas::SetOutputLut(const std::array<uint8_t, 256>& lut) {
  lut_ = lut;
  const int samples = supersample_ * supersample_;
  for (int sum = 0; sum <= 255 * samples; ++sum) {
    average_[sum] = lut[(sum + samples / 2) / samples];
  }
}

void Canvas::AverageRow2x2(const uint8_t* a, const uint8_t* b,
                           uint8_t* dst) const {
  int col = 0;
#if defined(__AVX512BW__) && defined(__AVX512VBMI__)
  // 8 output pixels per step: the 16 samples (64 bytes) of each row are
  // widened to 16-bit lanes and summed; each 128-bit lane then holds the
  // two samples of one pixel, and a shift by 8 bytes adds them. The rounded
  // mean goes through lut_ as two 128-entry byte permutes, and a byte
  // permute packs R, G, B of the 8 pixels into 24 bytes.
  const __m512i two = _mm512_set1_epi16(2);
  const __m512i lut_lo = _mm512_loadu_si512(lut_.data());
  const __m512i lut_hi = _mm512_loadu_si512(lut_.data() + 64);
  const __m512i lut_lo2 = _mm512_loadu_si512(lut_.data() + 128);
  const __m512i lut_hi2 = _mm512_loadu_si512(lut_.data() + 192);
  // Byte 8p + c of the means is pixel p's channel c (c < 3 kept).
  alignas(64) static constexpr uint8_t kPackIndex[64] = {
      0,  1,  2,  8,  9,  10, 16, 17, 18, 24, 25, 26,
      32, 33, 34, 40, 41, 42, 48, 49, 50, 56, 57, 58};
  const __m512i pack = _mm512_load_si512(kPackIndex);
  constexpr __mmask64 kStoreMask = (__mmask64{1} << 24) - 1;
  for (; col + 8 <= width_; col += 8, a += 64, b += 64, dst += 24) {
    const auto half = [](const uint8_t* p) {
      return _mm512_cvtepu8_epi16(
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
    };
    __m512i lo = _mm512_add_epi16(half(a), half(b));
    __m512i hi = _mm512_add_epi16(half(a + 32), half(b + 32));
    lo = _mm512_srli_epi16(
        _mm512_add_epi16(_mm512_add_epi16(lo, _mm512_bsrli_epi128(lo, 8)), two),
        2);
    hi = _mm512_srli_epi16(
        _mm512_add_epi16(_mm512_add_epi16(hi, _mm512_bsrli_epi128(hi, 8)), two),
        2);
    // Means as bytes: pixels 0-3 in the low 32 bytes, 4-7 in the high.
    const __m512i means =
        _mm512_inserti64x4(_mm512_castsi256_si512(_mm512_cvtepi16_epi8(lo)),
                           _mm512_cvtepi16_epi8(hi), 1);
    const __m512i low_half = _mm512_permutex2var_epi8(lut_lo, means, lut_hi);
    const __m512i high_half = _mm512_permutex2var_epi8(lut_lo2, means, lut_hi2);
    const __m512i mapped =
        _mm512_mask_blend_epi8(_mm512_movepi8_mask(means), low_half, high_half);
    _mm512_mask_storeu_epi8(dst, kStoreMask,
                            _mm512_permutexvar_epi8(pack, mapped));
  }
#endif
  // Each sample is 4 bytes RGBA; masking a 32-bit load into two 16-bit
  // lanes sums R and B (and G) of the 2x2 block in one add per sample
  // (max 4 x 255 fits a lane).
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
                "the lane masks assume R in the low byte");
  constexpr uint32_t kLanes = 0x00FF00FFu;
  for (; col < width_; ++col, a += 8, b += 8, dst += 3) {
    uint32_t s[4];
    std::memcpy(&s[0], a, 4);
    std::memcpy(&s[1], a + 4, 4);
    std::memcpy(&s[2], b, 4);
    std::memcpy(&s[3], b + 4, 4);
    uint32_t red_blue = 0, green = 0;
    for (uint32_t v : s) {
      red_blue += v & kLanes;  // R in bits 0-7, B in 16-23
      green += (v >> 8) & kLanes;
    }
    dst[0] = average_[red_blue & 0xFFFFu];
    dst[1] = average_[green & 0xFFFFu];
    dst[2] = average_[red_blue >> 16];
  }
}

void Canvas::ReadRgb(uint8_t* out) {
  const uint8_t* rgba = Draw(clear_, vertices_);
  const int ss = supersample_;
  const size_t src_stride = static_cast<size_t>(width_) * ss * 4;
  if (ss == 2) {
    for (int row = 0; row < height_; ++row) {
      const uint8_t* a = rgba + 2 * row * src_stride;
      AverageRow2x2(a, a + src_stride,
                    out + static_cast<size_t>(row) * width_ * 3);
    }
    return;
  }
  // Generic box average: sum each block of ss rows into `sums`, then map.
  std::vector<uint32_t>& sums = row_sums_;
  sums.resize(static_cast<size_t>(width_) * 3);
  for (int row = 0; row < height_; ++row) {
    std::fill(sums.begin(), sums.end(), 0u);
    for (int k = 0; k < ss; ++k) {
      const uint8_t* src =
          rgba + static_cast<size_t>(row * ss + k) * src_stride;
      for (int col = 0; col < width_; ++col) {
        uint32_t r = 0, g = 0, b = 0;
        for (int m = 0; m < ss; ++m, src += 4) {
          r += src[0];
          g += src[1];
          b += src[2];
        }
        sums[3 * col + 0] += r;
        sums[3 * col + 1] += g;
        sums[3 * col + 2] += b;
      }
    }
    uint8_t* dst = out + static_cast<size_t>(row) * width_ * 3;
    for (int i = 0; i < width_ * 3; ++i) dst[i] = average_[sums[i]];
  }
}

StatusOr<std::unique_ptr<Canvas>> CreateCanvas(const CanvasOptions& options) {
  if (options.width < 1 || options.height < 1 || options.width > 4096 ||
      options.height > 4096) {
    return InvalidArgumentError("canvas size " + std::to_string(options.width) +
                                "x" + std::to_string(options.height) +
                                " is outside 1..4096");
  }
  if (options.supersample < 1 || options.supersample > 8) {
    return InvalidArgumentError("canvas supersample " +
                                std::to_string(options.supersample) +
                                " is outside 1..8");
  }
  if (options.backend == "osmesa") return CreateOsmesaCanvas(options);
  if (options.backend == "cpu") return CreateCpuCanvas(options);
  return InvalidArgumentError("unknown canvas backend '" + options.backend +
                              "' (known: " + KnownCanvasBackends() + ")");
}

bool IsCanvasBackend(const std::string& name) {
  return name == "osmesa" || name == "cpu";
}

std::string KnownCanvasBackends() { return "osmesa, cpu"; }

}  // namespace xgdrl::env
