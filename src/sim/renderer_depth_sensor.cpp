// The depth sensor's reading of the true depth: invalid bands along discontinuities, noise
// σ_z(z) (white plus spatially correlated), quantization to the sensor's unit, range limits,
// grazing incidence, isolated dropouts, blob-shaped holes, and flying pixels that mix the depths
// on both sides of an edge.
#include "render_noise_sources.h"
#include "renderer_internal.h"

#include <rgbdvio/sim/fast_floor.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace rgbdvio::sim {

void RgbdRenderer::senseDepth(const Buffers& bd, uint64_t frame_seed, RenderedFrame* out) const {
  using detail::CorrelatedField;
  using detail::inverseNormalCdf;
  using detail::NormalSource;
  // Invalid along depth discontinuities: 4-neighbours whose true depths differ by more than the
  // relative threshold (or one of which sees nothing), dilated into a band.
  cv::Mat invalid = cv::Mat::zeros(h_, w_, CV_8U);
  if (opt_.depth_edge_threshold > 0.0) {
    const float thr = static_cast<float>(opt_.depth_edge_threshold);
    const auto jump = [thr](float a, float c) {
      return (a <= 0.0f) != (c <= 0.0f) || std::abs(a - c) > thr * std::min(a, c);
    };
    for (int y = 0; y < h_; ++y) {
      const float* z0 = out->depth_true_m.ptr<float>(y);
      const float* z1 = y + 1 < h_ ? out->depth_true_m.ptr<float>(y + 1) : nullptr;
      uint8_t* m0 = invalid.ptr<uint8_t>(y);
      uint8_t* m1 = y + 1 < h_ ? invalid.ptr<uint8_t>(y + 1) : nullptr;
      for (int x = 0; x < w_; ++x) {
        if (x + 1 < w_ && jump(z0[x], z0[x + 1])) m0[x] = m0[x + 1] = 1;
        if (z1 != nullptr && jump(z0[x], z1[x])) m0[x] = m1[x] = 1;
      }
    }
    if (opt_.depth_edge_band_px > 0) {
      const int k = 2 * opt_.depth_edge_band_px + 1;
      cv::dilate(invalid, invalid, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
    }
  }

  out->depth_m.create(h_, w_, CV_32F);
  NormalSource depth_noise(normal_table_, frame_seed, 2);
  NormalSource hole_noise(normal_table_, frame_seed, 3);
  const bool correlated = opt_.depth_noise && opt_.depth_noise_correlation > 0.0;
  std::optional<CorrelatedField> field;
  if (correlated) field.emplace(w_, h_, opt_.depth_noise_cell_px, &depth_noise);
  const bool holes = opt_.depth_hole_fraction > 0.0;
  std::optional<CorrelatedField> hole_field;
  if (holes) hole_field.emplace(w_, h_, opt_.depth_hole_cell_px, &hole_noise);
  const float hole_threshold = holes ? static_cast<float>(inverseNormalCdf(1.0 - opt_.depth_hole_fraction)) : 0.0f;
  const float w_white = static_cast<float>(std::sqrt(1.0 - opt_.depth_noise_correlation));
  const float w_corr = static_cast<float>(std::sqrt(opt_.depth_noise_correlation));
  const float cos_min = static_cast<float>(std::cos(opt_.depth_max_incidence_deg * 3.14159265358979 / 180.0));
  const double zmin = depth_.min_depth_m, zmax = depth_.max_depth_m, scale = depth_.depth_scale;
  const double p_drop = opt_.depth_dropout_probability;
  const double p_fly = opt_.flying_pixel_probability;
  NormalSource fly_noise(normal_table_, frame_seed, 4);
  std::vector<float> field_row(static_cast<size_t>(w_), 0.0f), hole_row(static_cast<size_t>(w_), 0.0f);
  for (int y = 0; y < h_; ++y) {
    const float* zt = out->depth_true_m.ptr<float>(y);
    const uint8_t* bad = invalid.ptr<uint8_t>(y);
    float* zo = out->depth_m.ptr<float>(y);
    if (field) field->row(y, w_, field_row.data());
    if (hole_field) hole_field->row(y, w_, hole_row.data());
    for (int x = 0; x < w_; ++x) {
      const size_t i = static_cast<size_t>(y) * w_ + x;
      double z = zt[x];
      if (opt_.depth_noise && z > 0.0) {
        const float nrm =
            correlated ? w_white * depth_noise.next() + w_corr * field_row[static_cast<size_t>(x)] : depth_noise.next();
        z += depthSigma(opt_, z) * nrm;
      }
      if (opt_.quantize_depth) z = static_cast<double>(floorToInt(z * scale + 0.5)) / scale;
      bool valid = zt[x] > 0.0f && z >= zmin && z <= zmax && !bad[x] && bd.cosi[i] >= cos_min;
      if (valid && p_drop > 0.0 && hole_noise.uniform() < p_drop) valid = false;
      if (valid && holes && hole_row[static_cast<size_t>(x)] > hole_threshold) valid = false;
      if (bad[x] && p_fly > 0.0 && zt[x] > 0.0f) {
        // The 3×3 true depths the sensor's window mixes (nothing seen counts as no surface).
        float near = zt[x], far = zt[x];
        for (int dy = -1; dy <= 1; ++dy) {
          if (y + dy < 0 || y + dy >= h_) continue;
          const float* zr = out->depth_true_m.ptr<float>(y + dy);
          for (int dx = -1; dx <= 1; ++dx) {
            if (x + dx < 0 || x + dx >= w_ || zr[x + dx] <= 0.0f) continue;
            near = std::min(near, zr[x + dx]), far = std::max(far, zr[x + dx]);
          }
        }
        if (far - near > static_cast<float>(opt_.depth_edge_threshold) * near && fly_noise.uniform() < p_fly) {
          const double zf = near + fly_noise.uniform() * (far - near);
          const double zq = opt_.quantize_depth ? static_cast<double>(floorToInt(zf * scale + 0.5)) / scale : zf;
          valid = zq >= zmin && zq <= zmax;
          z = zq;
        }
      }
      zo[x] = valid ? static_cast<float>(z) : 0.0f;
    }
  }
}

}  // namespace rgbdvio::sim
