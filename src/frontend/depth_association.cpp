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

namespace {

// The median of v[0..n) (n > 0; reorders v): for even n the mean of the two central values.
double medianOf(float* v, int n) {
  float* mid = v + n / 2;
  std::nth_element(v, mid, v + n);
  double median = *mid;
  if (n % 2 == 0) median = 0.5 * (median + *std::max_element(v, mid));  // the lower half's largest
  return median;
}

}  // namespace

DepthReading readDepth(const cv::Mat& depth, const Eigen::Vector2d& uv, const DepthAssociationOptions& options) {
  DepthReading reading;
  if (depth.empty() || depth.type() != CV_32FC1) return reading;
  const int cu = static_cast<int>(std::lround(uv.x()));
  const int cv_ = static_cast<int>(std::lround(uv.y()));
  const int r = std::clamp(options.window_radius_px, 0, kMaxDepthWindowRadius);
  if (cu < 0 || cv_ < 0 || cu >= depth.cols || cv_ >= depth.rows) return reading;

  constexpr int kMaxSide = 2 * kMaxDepthWindowRadius + 1;
  const float lo = static_cast<float>(options.min_depth_m);
  const float hi = static_cast<float>(options.max_depth_m);
  // Calls f(d, x, y) for each valid reading d of the window, (x, y) its offset from the centre.
  const auto forEachReading = [&](auto&& f) {
    for (int y = cv_ - r; y <= cv_ + r; ++y) {
      if (y < 0 || y >= depth.rows) continue;
      const float* row = depth.ptr<float>(y);
      for (int x = cu - r; x <= cu + r; ++x) {
        if (x < 0 || x >= depth.cols) continue;
        const float d = row[x];
        // NaN fails both comparisons, so it is skipped with 0 and out-of-range readings.
        if (d >= lo && d <= hi) f(d, x - cu, y - cv_);
      }
    }
  };
  std::array<float, kMaxSide * kMaxSide> values;
  int n = 0;
  float vmin = hi;
  float vmax = lo;
  forEachReading([&](float d, int, int) {
    values[n++] = d;
    vmin = std::min(vmin, d);
    vmax = std::max(vmax, d);
  });
  // The window counts as (2r+1)² even when clipped by the border, so edge pixels need more support.
  const int full = (2 * r + 1) * (2 * r + 1);
  if (n == 0 || n < options.min_valid_fraction * full) return reading;
  double median = medianOf(values.data(), n);
  if ((vmax - vmin) > options.max_relative_spread * median) return reading;
  if (r > 0) {
    // The plane z = z0 + gx x + gy y through the readings (least squares, centred sums).
    double sx = 0.0, sy = 0.0, sz = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0, sxz = 0.0, syz = 0.0;
    forEachReading([&](float z_reading, int dx, int dy) {
      const double x = dx, y = dy, z = z_reading;
      sx += x;
      sy += y;
      sz += z;
      sxx += x * x;
      syy += y * y;
      sxy += x * y;
      sxz += x * z;
      syz += y * z;
    });
    const double m = static_cast<double>(n);
    const double cxx = sxx - sx * sx / m, cyy = syy - sy * sy / m, cxy = sxy - sx * sy / m;
    const double cxz = sxz - sx * sz / m, cyz = syz - sy * sz / m;
    const double det = cxx * cyy - cxy * cxy;
    if (det > 1e-9 * (cxx + cyy) * (cxx + cyy)) {
      const double gx = (cyy * cxz - cxy * cyz) / det;
      const double gy = (cxx * cyz - cxy * cxz) / det;
      reading.gradient_m_px = Eigen::Vector2d(gx, gy);
      if (options.subpixel_slope) {
        // The level is the median of the readings less the slope, robust as the plain median is.
        int k = 0;
        forEachReading([&](float z, int x, int y) { values[k++] = static_cast<float>(z - gx * x - gy * y); });
        median = medianOf(values.data(), n) + gx * (uv.x() - cu) + gy * (uv.y() - cv_);
      }
    }
  }
  reading.depth_m = median;
  return reading;
}

}  // namespace rgbdvio
