// The visual factors of the paper's cost (eq. 4), all on the inverse depth λ of a landmark in
// its anchor keyframe i:
//   pr_kj  ReprojectionFactor   reprojection into keyframe j of a feature without depth there
//   dr_k   InverseDepthPrior    (1/Z_k − λ_k)/σ_λ from the anchor's depth measurement
//   dr_kj  DepthEdgeFactor      Σ^(-1/2)[X_j − X̂_j, Y_j − Ŷ_j, 1/Z_j − 1/Ẑ_j] in keyframe j
//          InverseDepthEdgeFactor  (1/Z_j − 1/Ẑ_j)/σ_λ alone: with a ReprojectionFactor beside it,
//                               dr_kj split so that each part has its own robust loss
//          MapPointFactor       reprojection of a fixed world point of the reused map (map
//                               reuse, estimator/keyframe_map.h) into keyframe j: pose_j only
// Parameter blocks: pose_i (7), pose_j (7), λ (1), t_d (1), T_b_c (7, the camera-IMU extrinsic
// in the pose layout); MapPointFactor: pose_j, T_b_c. Hold t_d and T_b_c constant when they are
// not estimated online: Ceres then asks for no Jacobian of them. Jacobians in the tangent
// convention of state_blocks.h.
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

class InverseDepthPrior final : public ceres::SizedCostFunction<1, 1> {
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

/// The depth row of dr_kj on its own, (1/Z_j − 1/Ẑ_j)/σ_λ(Z_j): paired with a
/// ReprojectionFactor for the same observation, a depth reading that is an outlier (a track
/// that slid onto another surface, a mixed pixel) is down-weighted without losing the
/// observation's bearing, which a single robust loss over the 3-vector would also discount.
class InverseDepthEdgeFactor final : public ceres::SizedCostFunction<1, 7, 7, 1, 1, 7> {
 public:
  InverseDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, const DepthNoiseModel& noise);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  double inverse_depth_j_;
  double inv_sigma_lambda_;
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
