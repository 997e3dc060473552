// EpnpRansac, the VINS-RGBD baseline: 3D-2D PnP (EPnP in RANSAC) on the features with depth in
// frame i, then an optional Levenberg-Marquardt refinement on its inliers.
#pragma once

#include <rgbdvio/init/relative_pose_solver.h>

namespace rgbdvio {

struct EpnpRansacOptions {
  double focal_length_px = 460.0;    ///< converts the pixel threshold to normalized units
  double ransac_threshold_px = 2.0;  ///< reprojection threshold in frame j
  double ransac_confidence = 0.99;
  int ransac_max_iterations = 100;
  int min_depth_points = 4;  ///< EPnP needs at least 4 (OpenCV's RANSAC samples 5 when it can)
  int min_inliers = 4;
  bool refine = true;  ///< cv::solvePnPRefineLM on the inliers
  /// Correspondences without depth are labelled inliers when their Sampson distance under the
  /// found pose is below this (so the SfM can triangulate them).
  double epipolar_threshold_px = 1.0;
  void validate() const;
};

class EpnpRansac final : public RelativePoseSolver {
 public:
  explicit EpnpRansac(const EpnpRansacOptions& options = {});
  std::string name() const override { return "epnp"; }
  RelativePoseResult solve(const std::vector<TwoViewCorrespondence>& correspondences) const override;
  const EpnpRansacOptions& options() const { return options_; }

 private:
  EpnpRansacOptions options_;
};

}  // namespace rgbdvio
