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
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace rgbdvio {

class ReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 1, 1, 7> {
 public:
  /// σ in normalized-plane units: σ_τ (px) / f.
  ReprojectionFactor(const AnchoredObservation& obs, double sigma_normalized);
  /// Σ^(-1/2) of the bearing error in normalized-plane units, for a noise that is not the same
  /// in every direction (bearingSqrtInformation).
  ReprojectionFactor(const AnchoredObservation& obs, const Eigen::Matrix2d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  Eigen::Matrix2d sqrt_info_;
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
  /// `extra_sigma_z_m`: a further error of the reading beyond `noise` (σ_z, metres; 0: none).
  DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, double sigma_normalized,
                  const DepthNoiseModel& noise, double extra_sigma_z_m = 0.0);
  /// The bearing's Σ^(-1/2) in normalized-plane units (bearingSqrtInformation); X, Y's is it / Z_j.
  DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, const Eigen::Matrix2d& sqrt_info,
                  const DepthNoiseModel& noise, double extra_sigma_z_m = 0.0);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  double depth_j_;
  Eigen::Matrix2d sqrt_info_xy_;  ///< of X_j, Y_j (metres)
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
  /// `extra_sigma_z_m`: a further error of the reading beyond `noise` (σ_z, metres; 0: none).
  RobustDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, double sigma_normalized,
                        const DepthNoiseModel& noise, double bearing_loss_scale, double depth_loss_scale,
                        double extra_sigma_z_m = 0.0);
  /// The bearing's Σ^(-1/2) in normalized-plane units (bearingSqrtInformation).
  RobustDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, const Eigen::Matrix2d& sqrt_info,
                        const DepthNoiseModel& noise, double bearing_loss_scale, double depth_loss_scale,
                        double extra_sigma_z_m = 0.0);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  AnchoredObservation obs_;
  double inverse_depth_j_;
  Eigen::Matrix2d sqrt_info_xy_;  ///< Σ^(-1/2) in normalized-plane units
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

// ---- definitions ------------------------------------------------------------------------

namespace vision_detail {

inline Transform poseFromBlock(const double* block) {
  return Transform(Eigen::Quaterniond(poseRotation(block)), Eigen::Vector3d(posePosition(block)));
}

inline bool anyJacobian(double** jacobians, int n) {
  if (jacobians == nullptr) return false;
  for (int k = 0; k < n; ++k) {
    if (jacobians[k] != nullptr) return true;
  }
  return false;
}

// The tangent Jacobian of a pose block into Ceres' R×7 row-major storage (7th column zero).
// Fixed-size: this runs for every residual evaluation.
template <int R>
inline void writePoseJacobian(const Eigen::Matrix<double, R, 6>& J6, double* out) {
  Eigen::Map<Eigen::Matrix<double, R, 7, Eigen::RowMajor>> J(out);
  J.template leftCols<6>() = J6;
  J.col(6).setZero();
}

// The anchored chain of the blocks [pose_i, pose_j, λ, t_d, T_b_c] that the vision factors take.
inline AnchoredChain chainFromBlocks(double const* const* parameters, const AnchoredObservation& obs) {
  return anchoredChain(parameters[0], parameters[1], parameters[4], parameters[2][0], obs, parameters[3][0]);
}

// Cauchy's ρ(s) = b log(1 + s/b) and ρ'(s); b = 0: no loss (ρ = s).
struct Cauchy {
  double rho = 0.0;
  double rho1 = 1.0;
};

inline Cauchy cauchy(double s, double b) {
  if (b <= 0.0) return {s, 1.0};
  const double u = s / b;
  return {b * std::log1p(u), 1.0 / (1.0 + u)};
}

}  // namespace vision_detail

inline ReprojectionFactor::ReprojectionFactor(const AnchoredObservation& obs, double sigma)
    : ReprojectionFactor(obs, Eigen::Matrix2d::Identity() * (1.0 / sigma)) {}

inline ReprojectionFactor::ReprojectionFactor(const AnchoredObservation& obs, const Eigen::Matrix2d& sqrt_info)
    : obs_(obs), sqrt_info_(sqrt_info) {}

inline bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[3][0];
  const bool need_j = vision_detail::anyJacobian(jacobians, 5);
  const AnchoredChain chain = vision_detail::chainFromBlocks(parameters, obs_);
  const Eigen::Vector3d& P = chain.p_cj;
  const Eigen::Vector3d ray_j = obs_.rayJ(td);
  const double inv_z = 1.0 / P.z();
  Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_info_ * (P.head<2>() * inv_z - ray_j.head<2>());
  if (!need_j) return true;
  Eigen::Matrix<double, 2, 3> dr_dP;
  dr_dP << inv_z, 0.0, -P.x() * inv_z * inv_z,  //
      0.0, inv_z, -P.y() * inv_z * inv_z;
  dr_dP = sqrt_info_ * dr_dP;
  // x̄_j = x_j − (t_d − t_ref) ẋ_j enters with a minus sign: d r / d t_d gains +ẋ_j.
  const Eigen::Vector2d dr_dtd = sqrt_info_ * obs_.velocity_j;
  writeChainJacobians<2>(chain, dr_dP, dr_dtd, jacobians);
  return true;
}

inline InverseDepthPrior::InverseDepthPrior(double measured_depth_m, double sigma_inverse_depth)
    : measured_inverse_depth_(1.0 / measured_depth_m), sqrt_info_(1.0 / sigma_inverse_depth) {}

inline bool InverseDepthPrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  // In the reading's units: the reading 1/Z against the prediction λ/s, so σ_λ (of the reading)
  // holds whatever s is; against s λ_m with that σ, shrinking s would shrink every residual.
  const double lambda = parameters[0][0], inv_s = 1.0 / parameters[1][0];
  residuals[0] = sqrt_info_ * (measured_inverse_depth_ - lambda * inv_s);
  if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = -sqrt_info_ * inv_s;
  if (jacobians != nullptr && jacobians[1] != nullptr) jacobians[1][0] = sqrt_info_ * lambda * inv_s * inv_s;
  return true;
}

inline DepthEdgeFactor::DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, double sigma_normalized,
                                        const DepthNoiseModel& noise, double extra_sigma_z_m)
    : obs_(obs),
      depth_j_(depth_j_m),
      sqrt_info_xy_(Eigen::Matrix2d::Identity() * (1.0 / (depth_j_m * sigma_normalized))),
      inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m, extra_sigma_z_m)) {}

inline DepthEdgeFactor::DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m,
                                        const Eigen::Matrix2d& sqrt_info, const DepthNoiseModel& noise,
                                        double extra_sigma_z_m)
    : obs_(obs),
      depth_j_(depth_j_m),
      sqrt_info_xy_(sqrt_info / depth_j_m),
      inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m, extra_sigma_z_m)) {}

inline bool DepthEdgeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[3][0];
  const bool need_j = vision_detail::anyJacobian(jacobians, 5);
  const AnchoredChain chain = vision_detail::chainFromBlocks(parameters, obs_);
  const Eigen::Vector3d& P = chain.p_cj;
  const Eigen::Vector3d measured = depth_j_ * obs_.rayJ(td);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r.head<2>() = sqrt_info_xy_ * (measured.head<2>() - P.head<2>());
  r.z() = inv_sigma_lambda_ * (1.0 / depth_j_ - 1.0 / P.z());
  if (!need_j) return true;
  Eigen::Matrix3d dr_dP = Eigen::Matrix3d::Zero();
  dr_dP.topLeftCorner<2, 2>() = -sqrt_info_xy_;
  dr_dP(2, 2) = inv_sigma_lambda_ / (P.z() * P.z());
  // The measured X, Y move with the time-shifted ray: d/d t_d = −Z_j ẋ_j.
  Eigen::Vector3d dr_dtd = Eigen::Vector3d::Zero();
  dr_dtd.head<2>() = (-sqrt_info_xy_ * depth_j_) * obs_.velocity_j;
  writeChainJacobians<3>(chain, dr_dP, dr_dtd, jacobians);
  return true;
}

inline RobustDepthEdgeFactor::RobustDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m,
                                                    double sigma_normalized, const DepthNoiseModel& noise,
                                                    double bearing_loss_scale, double depth_loss_scale,
                                                    double extra_sigma_z_m)
    : RobustDepthEdgeFactor(obs, depth_j_m, Eigen::Matrix2d::Identity() * (1.0 / sigma_normalized), noise,
                            bearing_loss_scale, depth_loss_scale, extra_sigma_z_m) {}

inline RobustDepthEdgeFactor::RobustDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m,
                                                    const Eigen::Matrix2d& sqrt_info, const DepthNoiseModel& noise,
                                                    double bearing_loss_scale, double depth_loss_scale,
                                                    double extra_sigma_z_m)
    : obs_(obs),
      inverse_depth_j_(1.0 / depth_j_m),
      sqrt_info_xy_(sqrt_info),
      inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m, extra_sigma_z_m)),
      bearing_b_(bearing_loss_scale > 0.0 ? bearing_loss_scale * bearing_loss_scale : 0.0),
      depth_b_(depth_loss_scale > 0.0 ? depth_loss_scale * depth_loss_scale : 0.0) {}

inline bool RobustDepthEdgeFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  const double td = parameters[3][0];
  const AnchoredChain chain = vision_detail::chainFromBlocks(parameters, obs_);
  const Eigen::Vector3d& P = chain.p_cj;
  const double inv_z = 1.0 / P.z();
  const Eigen::Vector2d r_xy = sqrt_info_xy_ * (P.head<2>() * inv_z - obs_.rayJ(td).head<2>());
  // In the reading's units (see InverseDepthPrior): 1/Z_j against 1/(s Ẑ_j).
  const double inv_s = 1.0 / parameters[5][0];
  const double r_lambda = inv_sigma_lambda_ * (inverse_depth_j_ - inv_z * inv_s);
  const double s_xy = r_xy.squaredNorm();
  const double s_lambda = r_lambda * r_lambda;
  const vision_detail::Cauchy c_xy = vision_detail::cauchy(s_xy, bearing_b_);
  const vision_detail::Cauchy c_lambda = vision_detail::cauchy(s_lambda, depth_b_);
  const double w_xy = std::sqrt(c_xy.rho1);
  const double w_lambda = std::sqrt(c_lambda.rho1);
  // Rows 0-2: the parts reweighted as Ceres reweights a block under Cauchy (√ρ' r, √ρ' J);
  // row 3: what the cost lacks then, ρ − ρ' s ≥ 0 (ρ concave), as a row without Jacobian.
  residuals[0] = w_xy * r_xy.x();
  residuals[1] = w_xy * r_xy.y();
  residuals[2] = w_lambda * r_lambda;
  residuals[3] = std::sqrt(std::max(0.0, c_xy.rho - c_xy.rho1 * s_xy + c_lambda.rho - c_lambda.rho1 * s_lambda));
  if (!vision_detail::anyJacobian(jacobians, 6)) return true;
  Eigen::Matrix3d dr_dP;
  dr_dP << inv_z, 0.0, -P.x() * inv_z * inv_z,  //
      0.0, inv_z, -P.y() * inv_z * inv_z,       //
      0.0, 0.0, inv_z * inv_z * inv_s;
  const Eigen::Matrix2d w_sqrt_info = w_xy * sqrt_info_xy_;
  dr_dP.topRows<2>() = w_sqrt_info * dr_dP.topRows<2>();
  dr_dP.row(2) *= w_lambda * inv_sigma_lambda_;
  // x̄_j = x_j − (t_d − t_ref) ẋ_j enters the bearing rows with a minus sign.
  Eigen::Vector3d dr_dtd = Eigen::Vector3d::Zero();
  dr_dtd.head<2>() = w_sqrt_info * obs_.velocity_j;
  // Ceres' storage is row-major, 4 × (block size): the first three rows are a 3-row Jacobian's
  // storage, the fourth follows it.
  writeChainJacobians<3>(chain, dr_dP, dr_dtd, jacobians);
  for (int k = 0; k < 5; ++k) {
    if (jacobians[k] == nullptr) continue;
    const int n = parameter_block_sizes()[k];
    std::fill(jacobians[k] + 3 * n, jacobians[k] + 4 * n, 0.0);
  }
  if (jacobians[5] != nullptr) {
    jacobians[5][0] = 0.0;
    jacobians[5][1] = 0.0;
    jacobians[5][2] = w_lambda * inv_sigma_lambda_ * inv_z * inv_s * inv_s;
    jacobians[5][3] = 0.0;
  }
  return true;
}

inline MapPointFactor::MapPointFactor(const Eigen::Vector3d& p_w, const Eigen::Vector2d& xy_j, double sigma_normalized)
    : p_w_(p_w), xy_j_(xy_j), sqrt_info_(1.0 / sigma_normalized) {}

inline bool MapPointFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Vector3d p_w_b(posePosition(parameters[0]));
  const Eigen::Matrix3d R_w_b = Eigen::Quaterniond(poseRotation(parameters[0])).normalized().toRotationMatrix();
  const Transform T_c_b = vision_detail::poseFromBlock(parameters[1]).inverse();
  const Eigen::Vector3d P_b = R_w_b.transpose() * (p_w_ - p_w_b);
  const Eigen::Vector3d P = T_c_b * P_b;
  const double inv_z = 1.0 / P.z();
  Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_info_ * (P.head<2>() * inv_z - xy_j_);
  if (!vision_detail::anyJacobian(jacobians, 2)) return true;
  Eigen::Matrix<double, 2, 3> dr_dP;
  dr_dP << inv_z, 0.0, -P.x() * inv_z * inv_z,  //
      0.0, inv_z, -P.y() * inv_z * inv_z;
  dr_dP *= sqrt_info_;
  const Eigen::Matrix3d R_c_b = T_c_b.rotationMatrix();
  if (jacobians[0] != nullptr) {
    // P_b = Rᵀ(P_w − p): d/dδp = −Rᵀ; R ← R Exp(δθ) turns P_b into Exp(−δθ) P_b: d/dδθ = [P_b]×.
    Eigen::Matrix<double, 3, 6> dPb;
    dPb.leftCols<3>() = -R_w_b.transpose();
    dPb.rightCols<3>() = skew(P_b);
    vision_detail::writePoseJacobian<2>(dr_dP * R_c_b * dPb, jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    // P = R_c_b (P_b − p_b_c): d/dδp = −R_c_b; R_b_c ← R_b_c Exp(δθ): d/dδθ = [P]×.
    Eigen::Matrix<double, 3, 6> dP;
    dP.leftCols<3>() = -R_c_b;
    dP.rightCols<3>() = skew(P);
    vision_detail::writePoseJacobian<2>(dr_dP * dP, jacobians[1]);
  }
  return true;
}

}  // namespace rgbdvio
