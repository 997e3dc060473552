// The visual factors of the paper's cost (eq. 4), all on the inverse depth λ of a landmark in
// its anchor keyframe i:
//   pr_kj  ReprojectionFactor   reprojection into keyframe j of a feature without depth there
//   dr_k   InverseDepthPrior    (1/Z_k − λ_k/s)/σ_λ from the anchor's depth measurement
//   dr_kj  DepthEdgeFactor      Σ^(-1/2)[X_j − X̂_j, Y_j − Ŷ_j, 1/Z_j − 1/Ẑ_j] in keyframe j
//          RobustDepthEdgeFactor  the bearing rows of pr_kj and the row (1/Z_j − 1/Ẑ_j)/σ_λ,
//                               each part under its own Cauchy loss, applied by the factor
//          MapPointFactor       reprojection of a fixed world point of the reused map (map
//                               reuse, estimator/keyframe_map.h) into keyframe j: pose_j only
// Parameter blocks: pose_i (7), pose_j (7), λ (1), t_d (1), T_b_c (7, the camera-IMU extrinsic
// in the pose layout), and for the factors that read a depth in the inverse-depth form
// (InverseDepthPrior: λ, s; RobustDepthEdgeFactor: the five, then s) the depth camera's scale
// s (1): a reading Z is s times the true depth, and the depth rows compare the reading with the
// prediction times s in the reading's units (InverseDepthPrior::Evaluate says why).
// MapPointFactor: pose_j, T_b_c. Hold t_d, T_b_c and s constant when they are not estimated
// online: Ceres then asks for no Jacobian of them. Jacobians in the tangent convention of
// state_blocks.h.
#pragma once

#include <rgbdvio/factors/anchored_point.h>
#include <rgbdvio/factors/depth_noise_model.h>

#include <ceres/sized_cost_function.h>

namespace rgbdvio {

class ReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 1, 1, 7> {
 public:
  /// σ in normalized-plane units: σ_τ (px) / f.
  ReprojectionFactor(const AnchoredObservation& obs, double sigma_normalized);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  double sqrt_info_;
};

/// (1/Z_k − λ_k/s)/σ_λ; blocks λ and s.
class InverseDepthPrior final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  InverseDepthPrior(double measured_depth_m, double sigma_inverse_depth);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double measured_inverse_depth_;
  double sqrt_info_;
};

class DepthEdgeFactor final : public ceres::SizedCostFunction<3, 7, 7, 1, 1, 7> {
 public:
  /// `depth_j_m`: the depth measured at the feature in keyframe j; σx = σy = Z_j σ_τ / f,
  /// σ_λ = noise.sigmaInverseDepth(Z_j).
  DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, double sigma_normalized,
                  const DepthNoiseModel& noise);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  double depth_j_;
  double inv_sigma_xy_;
  double inv_sigma_lambda_;
};

/// dr_kj with a robust loss for each of its parts: the bearing rows (those of pr_kj) under a
/// Cauchy of scale `bearing_loss_scale`, the inverse-depth row (1/Z_j − 1/(s Ẑ_j))/σ_λ(Z_j) under
/// one of scale `depth_loss_scale`, both in whitened units; a scale ≤ 0 leaves its part
/// unweighted. A depth reading that is an outlier (a track that slid onto another surface, a
/// mixed pixel) is then discounted without the observation's bearing, which one loss over the
/// paper's 3-vector would discount with it. Ceres puts one loss over a whole residual block, so
/// the factor applies the two itself, the way Ceres applies Cauchy's to a block (ρ'' < 0:
/// residual and Jacobian scaled by √ρ'(s)): rows 0-2 are √ρ'_g(s_g) r_g for the parts g, s_g =
/// |r_g|², with Jacobians √ρ'_g J_g, and row 3 is √(Σ_g ρ_g − ρ'_g s_g), without Jacobian, so
/// that the cost ½|r|² is ½ Σ_g ρ_g(s_g). Cost, gradient and Gauss-Newton matrix are then those
/// of the two parts as two blocks under their own losses. Add it without a loss function. One
/// block instead of two: the landmark is carried through the poses once.
class RobustDepthEdgeFactor final : public ceres::SizedCostFunction<4, 7, 7, 1, 1, 7, 1> {
 public:
  RobustDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, double sigma_normalized,
                        const DepthNoiseModel& noise, double bearing_loss_scale, double depth_loss_scale);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  double inverse_depth_j_;
  double sqrt_info_xy_;  ///< 1/σ in normalized-plane units
  double inv_sigma_lambda_;
  double bearing_b_;  ///< Cauchy's b = scale², 0 for none
  double depth_b_;
};

/// Σ^(-1/2)(π(T_c_b T_bj_w P_w) − x_j) for a landmark of an earlier visit, held fixed at the
/// world point the map stored: it ties keyframe j to the map. Blocks pose_j (7), T_b_c (7).
class MapPointFactor final : public ceres::SizedCostFunction<2, 7, 7> {
 public:
  MapPointFactor(const Eigen::Vector3d& p_w, const Eigen::Vector2d& xy_j, double sigma_normalized);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d p_w_;
  Eigen::Vector2d xy_j_;
  double sqrt_info_;
};

}  // namespace rgbdvio
