// Robust depth of a feature from the aligned depth image: the median of the valid readings in a
// small window, refused on depth discontinuities, with too few readings or outside the valid range.
#pragma once

#include <opencv2/core/mat.hpp>

#include <Eigen/Core>

namespace rgbdvio {

struct DepthAssociationOptions {
  /// Half-size of the square window (radius r → (2r+1)² pixels); 0 uses the single pixel.
  int window_radius_px = 2;
  /// Readings outside [min_depth_m, max_depth_m] count as invalid (the sensor's range).
  double min_depth_m = 0.3;
  double max_depth_m = 5.0;
  /// At least this fraction of the window must hold valid readings.
  double min_valid_fraction = 0.5;
  /// Refused when the valid readings spread by more than this fraction of their median
  /// ((max − min) / median): the window straddles a depth edge.
  double max_relative_spread = 0.08;
  /// The window's median is the depth at its centre pixel, which is up to half a pixel from
  /// the feature: on a slanted surface (a floor seen at 3 m changes by about 13 mm per pixel)
  /// that offset is an error of the order of the sensor's noise. true corrects the median by
  /// the window's least-squares depth slope times the offset.
  bool subpixel_slope = false;
  void validate() const;
};

/// The largest window_radius_px accepted (the median buffer is fixed-size, no allocation).
inline constexpr int kMaxDepthWindowRadius = 4;

/// A feature's depth and the depth image's slope where it was read.
struct DepthReading {
  double depth_m = 0.0;  ///< 0 = refused
  /// ∂Z/∂u, ∂Z/∂v of the window's least-squares plane (metres per pixel); zero when refused or
  /// without a plane (a single reading, or readings on one line). A feature tracked δu off
  /// reads Z + ∇Z·δu: on a slanted surface the track's error becomes a depth error.
  Eigen::Vector2d gradient_m_px = Eigen::Vector2d::Zero();
};

/// Robust depth at pixel uv of a CV_32FC1 depth image (0 or NaN = no reading), with the
/// window's slope. Options are not re-validated here (hot path); validate them once.
DepthReading readDepth(const cv::Mat& depth, const Eigen::Vector2d& uv, const DepthAssociationOptions& options);

/// readDepth's depth alone (metres), or 0 when refused.
inline double associateDepth(const cv::Mat& depth, const Eigen::Vector2d& uv, const DepthAssociationOptions& options) {
  return readDepth(depth, uv, options).depth_m;
}

}  // namespace rgbdvio
