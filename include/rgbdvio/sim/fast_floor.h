// floor() to an integer by truncation and a correction. Baseline x86-64 has no SSE4.1 round
// instruction, so std::floor is a library call; in the renderer's per-pixel loops (two per
// bilinear texture sample, one per depth pixel) that call was a third of a sample's time.
#pragma once

#include <cstdint>

namespace rgbdvio::sim {

/// ⌊x⌋ for finite x with |x| < 2⁶³ (float or double), the same integer as std::floor.
template <typename T>
inline int64_t floorToInt(T x) {
  const auto i = static_cast<int64_t>(x);
  return static_cast<T>(i) > x ? i - 1 : i;
}

}  // namespace rgbdvio::sim
