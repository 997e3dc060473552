// Exposure: from the linear colour of the passes to the camera's 8-bit image. The gain is the
// fixed gain × the frame's gain, a random per-frame jitter, the auto-exposure (from the frame's
// own mean grey) and the camera's post-exposure steps; then vignetting, read and shot noise,
// clamping and rounding.
#include "render_noise_sources.h"

#include <rgbdvio/error.h>
#include <rgbdvio/sim/renderer.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace rgbdvio::sim {

void RgbdRenderer::expose(const float* rgb, const FrameCapture& capture, RenderedFrame* out) const {
  const size_t n = static_cast<size_t>(w_) * h_;
  detail::NormalSource color_noise(normal_table_, capture.frame_seed, 1);
  double gain = opt_.exposure_gain * capture.exposure_gain;
  if (opt_.exposure_jitter > 0.0) gain *= std::exp(opt_.exposure_jitter * color_noise.next());
  if (opt_.auto_exposure) {
    double sum = 0.0;
    size_t count = 0;
    for (size_t i = 0; i < n; i += 7, ++count)
      sum += 0.114 * rgb[3 * i] + 0.587 * rgb[3 * i + 1] + 0.299 * rgb[3 * i + 2];
    const double mean = std::max(1.0, gain * sum / static_cast<double>(std::max<size_t>(1, count)));
    gain *= std::clamp(std::pow(opt_.auto_exposure_target_dn / mean, opt_.auto_exposure_strength),
                       opt_.exposure_gain_min, opt_.exposure_gain_max);
  }
  if (!(capture.post_exposure_gain > 0.0) || !std::isfinite(capture.post_exposure_gain)) {
    throw InputError("RgbdRenderer::render: post_exposure_gain must be finite and > 0");
  }
  gain *= capture.post_exposure_gain;
  out->exposure_gain = gain;
  out->color.create(h_, w_, CV_8UC3);
  const float read2 = static_cast<float>(opt_.read_noise_dn * opt_.read_noise_dn);
  const float shot = static_cast<float>(opt_.shot_noise_gain);
  const bool noisy = read2 > 0.0f || shot > 0.0f;
  // σ(I) = sqrt(read² + gain · I) tabulated per DN (the signal is clamped to [0, 255] first; a
  // table look-up instead of a square root per channel).
  float sigma_table[256];
  for (int v = 0; v < 256; ++v) sigma_table[v] = std::sqrt(read2 + shot * static_cast<float>(v));
  for (int y = 0; y < h_; ++y) {
    uint8_t* row = out->color.ptr<uint8_t>(y);
    for (int x = 0; x < w_; ++x) {
      const size_t i = static_cast<size_t>(y) * w_ + x;
      const float g = static_cast<float>(gain) * vignette_[i];
      for (int c = 0; c < 3; ++c) {
        float val = std::clamp(rgb[3 * i + c] * g, 0.0f, 255.0f);
        if (noisy) val += sigma_table[static_cast<int>(val + 0.5f)] * color_noise.next();
        row[3 * x + c] = static_cast<uint8_t>(std::clamp(val, 0.0f, 255.0f) + 0.5f);
      }
    }
  }
}

}  // namespace rgbdvio::sim
