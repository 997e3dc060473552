// HybridPnP, the paper's HPnP (section V.A, eq. 1-3): rotation from all 2D-2D correspondences
// (essential matrix RANSAC), translation from the inliers with depth in frame i.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/init/relative_pose_solver.h>

#include <cmath>
#include <string>

namespace rgbdvio {

struct HybridPnPOptions {
  double focal_length_px = 460.0;    ///< converts the pixel thresholds and σ to normalized units
  double ransac_threshold_px = 2.0;  ///< Sampson distance threshold of the essential RANSAC
  double ransac_confidence = 0.999;
  int ransac_max_iterations = 1000;
  int min_correspondences = 8;  ///< below: too_few_correspondences (5-point needs 5; margin)
  int min_inliers = 10;         ///< essential inliers needed to trust the rotation
  int min_depth_points = 2;     ///< eq. 3 needs two (each gives two equations for 3 unknowns)
  /// Points whose (rotation-compensated) median parallax is below this are treated as a
  /// pure rotation: E is then not defined and the recovered rotation cannot be trusted.
  double min_parallax_px = 0.5;
  /// Smallest/largest singular value of the centred image points (frame i and j) below which the
  /// points are called collinear (e.g. all in one epipolar plane): degenerate_configuration.
  double min_spread_ratio = 1e-3;
  double pixel_sigma_px = 1.0;  ///< pixel noise assumed for the weights
  DepthNoiseModel depth_noise;  ///< depth noise assumed for the weights
  /// Per-axis uncertainty of the essential-matrix rotation, propagated into the weights of the
  /// translation residuals (0 = the rotation is taken as exact).
  double rotation_sigma_deg = 0.2;
  /// Refine R and the direction of t on the Sampson error of all essential inliers (Cauchy)
  /// before the translation step: the RANSAC model is a single 5-point sample.
  bool refine_essential = true;
  bool refine = true;  ///< LM refinement of t (robust, weighted) after linear LS
  /// Jointly refine R with t: reprojection of the depth inliers plus the Sampson error of every
  /// essential inlier. On by default: bench_init_hpnp measures it more accurate than the
  /// translation-only refinement at every depth count (docs/initialization.md).
  bool refine_rotation = true;
  double robust_loss_scale = 1.0;  ///< Cauchy scale on the whitened residual (in σ)
  /// After refinement, depth points whose whitened residual exceeds this (σ) are outliers and
  /// the solve is repeated without them once.
  double depth_outlier_sigma = 5.0;
  void validate() const;
};

class HybridPnP final : public RelativePoseSolver {
 public:
  explicit HybridPnP(const HybridPnPOptions& options = {});
  std::string name() const override { return options_.refine_rotation ? "hpnp" : "hpnp-fixedR"; }
  RelativePoseResult solve(const std::vector<TwoViewCorrespondence>& correspondences) const override;

  /// Translation step alone (eq. 3) for a known rotation: linear least squares on
  /// A_k t = b_k over the correspondences with depth in frame i whose `use` flag is set,
  /// then the robust weighted refinement if enabled. Exposed for tests and for callers that
  /// have the rotation from elsewhere (e.g. the gyroscope).
  RelativePoseResult solveTranslation(const std::vector<TwoViewCorrespondence>& correspondences,
                                      const Eigen::Matrix3d& R_ji, const std::vector<uint8_t>& use) const;

  const HybridPnPOptions& options() const { return options_; }

 private:
  HybridPnPOptions options_;
};

inline void HybridPnPOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("HybridPnPOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(focal_length_px, "focal_length_px");
  positive(ransac_threshold_px, "ransac_threshold_px");
  positive(pixel_sigma_px, "pixel_sigma_px");
  positive(robust_loss_scale, "robust_loss_scale");
  positive(depth_outlier_sigma, "depth_outlier_sigma");
  if (!(rotation_sigma_deg >= 0.0)) throw ConfigError("HybridPnPOptions: rotation_sigma_deg must be >= 0");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    throw ConfigError("HybridPnPOptions: ransac_confidence must be in (0, 1), got " +
                      std::to_string(ransac_confidence));
  }
  if (ransac_max_iterations < 1) throw ConfigError("HybridPnPOptions: ransac_max_iterations must be >= 1");
  if (min_correspondences < 5) throw ConfigError("HybridPnPOptions: min_correspondences must be >= 5 (5-point)");
  if (min_inliers < 5) throw ConfigError("HybridPnPOptions: min_inliers must be >= 5");
  if (min_depth_points < 2) throw ConfigError("HybridPnPOptions: min_depth_points must be >= 2 (eq. 3)");
  if (!(min_parallax_px >= 0.0)) throw ConfigError("HybridPnPOptions: min_parallax_px must be >= 0");
  if (!(min_spread_ratio >= 0.0 && min_spread_ratio < 1.0)) {
    throw ConfigError("HybridPnPOptions: min_spread_ratio must be in [0, 1)");
  }
  depth_noise.validate();
}

}  // namespace rgbdvio
