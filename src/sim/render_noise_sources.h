// Random variates of the renderer: a seedable xoshiro256** stream, standard normal variates by
// table look-up, and spatially correlated unit-variance noise fields. Every random effect of a
// frame draws from streams seeded by the frame's seed, so a frame is reproducible on its own.
// Internal to the simulator library.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace rgbdvio::sim::detail {

inline uint64_t splitmix(uint64_t& x) {
  uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// xoshiro256**: fast, statistically strong, and seedable per stream.
class Rng {
 public:
  Rng(uint64_t seed, uint64_t stream) {
    uint64_t x = seed ^ (stream * 0xd1b54a32d192ed03ULL);
    for (uint64_t& s : s_) s = splitmix(x);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// Standard normal variates by table look-up of the inverse CDF at 65536 equiprobable points:
// four variates per 64-bit draw, exact quantiles to 1/65536, tails to ±4.3σ. Much faster than
// std::normal_distribution (the renderer draws ~1.3 million per frame).
class NormalSource {
 public:
  NormalSource(const std::vector<float>& table, uint64_t seed, uint64_t stream)
      : table_(table.data()), rng_(seed, stream) {}
  float next() {
    if (left_ == 0) {
      bits_ = rng_.next();
      left_ = 4;
    }
    const float v = table_[bits_ & 0xffffu];
    bits_ >>= 16;
    --left_;
    return v;
  }
  double uniform() { return rng_.uniform(); }

 private:
  const float* table_;
  Rng rng_;
  uint64_t bits_ = 0;
  int left_ = 0;
};

// Acklam's rational approximation of the inverse standard normal CDF (relative error < 1.2e-9).
inline double inverseNormalCdf(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double p_low = 0.02425;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  if (p > 1.0 - p_low) return -inverseNormalCdf(1.0 - p);
  const double q = p - 0.5;
  const double r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

// A lattice of unit normal variates, interpolated bilinearly and renormalized to unit variance
// at every pixel (bilinear weights shrink the variance by Σw²).
class CorrelatedField {
 public:
  CorrelatedField(int width, int height, int cell, NormalSource* normals)
      : cell_(cell),
        gw_(width / cell + 2),
        gh_(height / cell + 2),
        grid_(static_cast<size_t>(gw_ * gh_)),
        norm_(static_cast<size_t>(cell * cell)) {
    for (float& g : grid_) g = normals->next();
    for (int j = 0; j < cell; ++j) {
      for (int i = 0; i < cell; ++i) {
        const float ax = (i + 0.5f) / cell, ay = (j + 0.5f) / cell;
        const float s = (1 - ax) * (1 - ax) * (1 - ay) * (1 - ay) + ax * ax * (1 - ay) * (1 - ay) +
                        (1 - ax) * (1 - ax) * ay * ay + ax * ax * ay * ay;
        norm_[static_cast<size_t>(j * cell + i)] = 1.0f / std::sqrt(s);
      }
    }
  }
  /// The values of row y (width entries), without a division per pixel.
  void row(int y, int width, float* out) const {
    const int gy = y / cell_, j = y % cell_;
    const float ay = (j + 0.5f) / cell_;
    const float* g0 = grid_.data() + gy * gw_;
    const float* g1 = g0 + gw_;
    const float* nrm = norm_.data() + static_cast<size_t>(j * cell_);
    for (int gx = 0, x = 0; x < width; ++gx) {
      const float c0 = (1 - ay) * g0[gx] + ay * g1[gx];
      const float c1 = (1 - ay) * g0[gx + 1] + ay * g1[gx + 1];
      for (int i = 0; i < cell_ && x < width; ++i, ++x) {
        const float ax = (i + 0.5f) / cell_;
        out[x] = ((1 - ax) * c0 + ax * c1) * nrm[i];
      }
    }
  }

 private:
  int cell_, gw_, gh_;
  std::vector<float> grid_;
  std::vector<float> norm_;
};

}  // namespace rgbdvio::sim::detail
