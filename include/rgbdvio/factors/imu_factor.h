// IMU preintegration factor ur_j between consecutive keyframes i and j (15-d residual of
// Preintegration::residual(), whitened by its covariance), with analytic Jacobians.
#pragma once

#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>

#include <ceres/sized_cost_function.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <memory>

namespace rgbdvio {

/// Parameter blocks: pose_i (7), speed_bias_i (9), pose_j (7), speed_bias_j (9).
class ImuFactor final : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  /// `preintegration` is shared with the estimator, which may repropagate it between solves.
  ImuFactor(std::shared_ptr<const Preintegration> preintegration, const Eigen::Vector3d& gravity_w);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  /// Upper-triangular square root of the information, so that r = S · residual().
  static Matrix15d sqrtInformation(const Preintegration& preintegration);

 private:
  std::shared_ptr<const Preintegration> preint_;
  Eigen::Vector3d gravity_w_;
  Matrix15d sqrt_info_;
};

// ---- definitions ------------------------------------------------------------------------

inline ImuFactor::ImuFactor(std::shared_ptr<const Preintegration> preintegration, const Eigen::Vector3d& gravity_w)
    : preint_(std::move(preintegration)), gravity_w_(gravity_w), sqrt_info_(sqrtInformation(*preint_)) {}

inline Matrix15d ImuFactor::sqrtInformation(const Preintegration& p) {
  // Information = Σ⁻¹ = Sᵀ S with S = Lᵀ from Σ⁻¹ = L Lᵀ. A tiny diagonal keeps Σ invertible
  // for intervals of one or two samples, whose bias blocks are nearly zero.
  Matrix15d cov = p.covariance();
  cov.diagonal().array() += 1e-12;
  const Matrix15d info = cov.inverse();
  const Eigen::LLT<Matrix15d> llt(0.5 * (info + info.transpose()));
  return llt.matrixL().transpose();
}

// Residual blocks (see Preintegration::residual):
//   r_p = R_iᵀ(p_j − p_i − v_i T − ½gT²) − Δp̃,   r_θ = Log(ΔR̃ᵀ R_iᵀ R_j),
//   r_v = R_iᵀ(v_j − v_i − gT) − Δṽ,              r_ba = b_aj − b_ai,  r_bg = b_gj − b_gi,
// with Δ̃ corrected to the biases of i (δb = b_i − b_lin). Rotations are perturbed on the right.
inline bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  using namespace imu_block;
  using Eigen::Matrix3d;
  using Eigen::Quaterniond;
  using Eigen::Vector3d;
  using RowMajor15x7 = Eigen::Matrix<double, 15, 7, Eigen::RowMajor>;
  using RowMajor15x9 = Eigen::Matrix<double, 15, 9, Eigen::RowMajor>;
  const NavState si = unpackState(parameters[0], parameters[1]);
  const NavState sj = unpackState(parameters[2], parameters[3]);
  const Preintegration& pre = *preint_;
  const double T = pre.deltaTime();

  const Matrix3d Ri = si.q_w_b.toRotationMatrix();
  const Matrix3d Rj = sj.q_w_b.toRotationMatrix();
  const Matrix3d Ri_t = Ri.transpose();
  const Vector3d dbg = si.gyro_bias - pre.linearizationGyroBias();
  const Vector3d c = pre.dR_dBg() * dbg;
  const Quaterniond dq_corr = pre.correctedDeltaQ(si.gyro_bias);

  const Vector3d dp_world = sj.p_w_b - si.p_w_b - si.v_w_b * T - 0.5 * gravity_w_ * T * T;
  const Vector3d dv_world = sj.v_w_b - si.v_w_b - gravity_w_ * T;
  Vector15d r;
  r.segment<3>(kP) = Ri_t * dp_world - pre.correctedDeltaP(si.accel_bias, si.gyro_bias);
  const Quaterniond e = dq_corr.conjugate() * si.q_w_b.conjugate() * sj.q_w_b;
  const Vector3d r_theta = logQuaternion(e);
  r.segment<3>(kR) = r_theta;
  r.segment<3>(kV) = Ri_t * dv_world - pre.correctedDeltaV(si.accel_bias, si.gyro_bias);
  r.segment<3>(kBa) = sj.accel_bias - si.accel_bias;
  r.segment<3>(kBg) = sj.gyro_bias - si.gyro_bias;
  Eigen::Map<Vector15d>{residuals} = sqrt_info_ * r;

  if (jacobians == nullptr) return true;
  const Matrix3d Jr_inv = rightJacobianInverseSO3(r_theta);
  const Matrix3d Rj_t_Ri = Rj.transpose() * Ri;

  if (jacobians[0] != nullptr) {
    RowMajor15x7 J = RowMajor15x7::Zero();
    J.block<3, 3>(kP, 0) = -Ri_t;
    J.block<3, 3>(kP, 3) = skew(Ri_t * dp_world);
    J.block<3, 3>(kR, 3) = -Jr_inv * Rj_t_Ri;
    J.block<3, 3>(kV, 3) = skew(Ri_t * dv_world);
    Eigen::Map<RowMajor15x7>{jacobians[0]} = sqrt_info_ * J;
  }
  if (jacobians[1] != nullptr) {
    RowMajor15x9 J = RowMajor15x9::Zero();
    J.block<3, 3>(kP, 0) = -Ri_t * T;
    J.block<3, 3>(kP, 3) = -pre.dP_dBa();
    J.block<3, 3>(kP, 6) = -pre.dP_dBg();
    // d Log(Exp(−c) A) / d b_g = −Jr⁻¹(r) Exp(r)ᵀ Jr(c) dR_dBg   (A = ΔRᵀ R_iᵀ R_j).
    J.block<3, 3>(kR, 6) = -Jr_inv * expSO3(r_theta).transpose() * rightJacobianSO3(c) * pre.dR_dBg();
    J.block<3, 3>(kV, 0) = -Ri_t;
    J.block<3, 3>(kV, 3) = -pre.dV_dBa();
    J.block<3, 3>(kV, 6) = -pre.dV_dBg();
    J.block<3, 3>(kBa, 3) = -Matrix3d::Identity();
    J.block<3, 3>(kBg, 6) = -Matrix3d::Identity();
    Eigen::Map<RowMajor15x9>{jacobians[1]} = sqrt_info_ * J;
  }
  if (jacobians[2] != nullptr) {
    RowMajor15x7 J = RowMajor15x7::Zero();
    J.block<3, 3>(kP, 0) = Ri_t;
    J.block<3, 3>(kR, 3) = Jr_inv;
    Eigen::Map<RowMajor15x7>{jacobians[2]} = sqrt_info_ * J;
  }
  if (jacobians[3] != nullptr) {
    RowMajor15x9 J = RowMajor15x9::Zero();
    J.block<3, 3>(kV, 0) = Ri_t;
    J.block<3, 3>(kBa, 3) = Matrix3d::Identity();
    J.block<3, 3>(kBg, 6) = Matrix3d::Identity();
    Eigen::Map<RowMajor15x9>{jacobians[3]} = sqrt_info_ * J;
  }
  return true;
}

}  // namespace rgbdvio
