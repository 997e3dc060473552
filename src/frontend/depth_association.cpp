// Robust depth association (see depth_association.h).
#include <rgbdvio/error.h>
#include <rgbdvio/frontend/depth_association.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace rgbdvio {

void DepthAssociationOptions::validate() const {
  if (window_radius_px < 0 || window_radius_px > kMaxDepthWindowRadius) {
    throw ConfigError("DepthAssociationOptions.window_radius_px: expected 0.." + std::to_string(kMaxDepthWindowRadius) +
                      ", got " + std::to_string(window_radius_px));
  }
  if (!(min_depth_m > 0.0) || !(max_depth_m > min_depth_m) || !std::isfinite(max_depth_m)) {
    throw ConfigError("DepthAssociationOptions.min_depth_m/max_depth_m: expected 0 < min < max < inf, got " +
                      std::to_string(min_depth_m) + ", " + std::to_string(max_depth_m));
  }
  if (!(min_valid_fraction > 0.0) || min_valid_fraction > 1.0) {
    throw ConfigError("DepthAssociationOptions.min_valid_fraction: expected (0, 1], got " +
                      std::to_string(min_valid_fraction));
  }
  if (!(max_relative_spread > 0.0) || !std::isfinite(max_relative_spread)) {
    throw ConfigError("DepthAssociationOptions.max_relative_spread: expected > 0, got " +
                      std::to_string(max_relative_spread));
  }
}

double associateDepth(const cv::Mat& depth, const Eigen::Vector2d& uv, const DepthAssociationOptions& options) {
  if (depth.empty() || depth.type() != CV_32FC1) return 0.0;
  const int cu = static_cast<int>(std::lround(uv.x()));
  const int cv_ = static_cast<int>(std::lround(uv.y()));
  const int r = std::clamp(options.window_radius_px, 0, kMaxDepthWindowRadius);
  if (cu < 0 || cv_ < 0 || cu >= depth.cols || cv_ >= depth.rows) return 0.0;

  constexpr int kMaxSide = 2 * kMaxDepthWindowRadius + 1;
  std::array<float, kMaxSide * kMaxSide> values;
  int n = 0;
  const float lo = static_cast<float>(options.min_depth_m);
  const float hi = static_cast<float>(options.max_depth_m);
  float vmin = hi;
  float vmax = lo;
  for (int y = cv_ - r; y <= cv_ + r; ++y) {
    if (y < 0 || y >= depth.rows) continue;
    const float* row = depth.ptr<float>(y);
    for (int x = cu - r; x <= cu + r; ++x) {
      if (x < 0 || x >= depth.cols) continue;
      const float d = row[x];
      // NaN fails both comparisons, so it is skipped with 0 and out-of-range readings.
      if (!(d >= lo && d <= hi)) continue;
      values[n++] = d;
      vmin = std::min(vmin, d);
      vmax = std::max(vmax, d);
    }
  }
  // The window counts as (2r+1)² even when clipped by the border, so edge pixels need more support.
  const int full = (2 * r + 1) * (2 * r + 1);
  if (n == 0 || n < options.min_valid_fraction * full) return 0.0;
  auto mid = values.begin() + n / 2;
  std::nth_element(values.begin(), mid, values.begin() + n);
  double median = *mid;
  if (n % 2 == 0) {
    // Even count: the mean of the two central values (the lower one is the max of the lower half).
    const float lower = *std::max_element(values.begin(), mid);
    median = 0.5 * (median + lower);
  }
  if ((vmax - vmin) > options.max_relative_spread * median) return 0.0;
  return median;
}

}  // namespace rgbdvio
