// pygame.transform.smoothscale's shrink filter (car_racing.md 6.5), the step
// that turns Gymnasium's 1000x800 drawing into the 96x96 state.
//
// SmoothscaleShrink is a port of the separable 16.16 fixed-point area filter
// (X pass into dst_w x src_h, then the Y pass). Its truncations make flat
// colours come out about 2 lower (204 -> 202 at 1000x800 -> 96x96).
// SmoothscaleFlatLut gives, for each value v, what the filter returns for a
// flat image of v: the renderer applies it to its own area average so that
// flat regions carry the same offset. Both are pure functions.
#ifndef XGDRL_ENV_RENDER_SMOOTHSCALE_H_
#define XGDRL_ENV_RENDER_SMOOTHSCALE_H_

#include <array>
#include <cstdint>

namespace xgdrl::env {

// src: src_h rows x src_w x RGB; dst: dst_h x dst_w x RGB.
// REQUIRES: 1 <= dst_w < src_w and 1 <= dst_h < src_h (a strict shrink in
// both axes, the only case CarRacing uses).
void SmoothscaleShrink(const uint8_t* src, int src_w, int src_h, uint8_t* dst,
                       int dst_w, int dst_h);

// lut[v] = the filter's output for a flat src_w x src_h image of value v
// (the value at most output pixels). Same REQUIRES.
std::array<uint8_t, 256> SmoothscaleFlatLut(int src_w, int src_h, int dst_w,
                                            int dst_h);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_SMOOTHSCALE_H_
