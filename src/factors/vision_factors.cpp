#include <rgbdvio/factors/vision_factors.h>

#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>

namespace rgbdvio {
namespace {

Transform poseFromBlock(const double* block) {
  return Transform(Eigen::Quaterniond(poseRotation(block)), Eigen::Vector3d(posePosition(block)));
}

bool anyJacobian(double** jacobians, int n) {
  if (jacobians == nullptr) return false;
  for (int k = 0; k < n; ++k) {
    if (jacobians[k] != nullptr) return true;
  }
  return false;
}

// The tangent Jacobian of a pose block into Ceres' R×7 row-major storage (7th column zero).
// Fixed-size: this runs for every residual evaluation.
template <int R>
void writePoseJacobian(const Eigen::Matrix<double, R, 6>& J6, double* out) {
  Eigen::Map<Eigen::Matrix<double, R, 7, Eigen::RowMajor>> J(out);
  J.template leftCols<6>() = J6;
  J.col(6).setZero();
}

// The anchored chain of the blocks [pose_i, pose_j, λ, t_d, T_b_c] that the vision factors take.
AnchoredChain chainFromBlocks(double const* const* parameters, const AnchoredObservation& obs) {
  return anchoredChain(parameters[0], parameters[1], parameters[4], parameters[2][0], obs, parameters[3][0]);
}

}  // namespace

ReprojectionFactor::ReprojectionFactor(const AnchoredObservation& obs, double sigma)
    : obs_(obs), sqrt_info_(1.0 / sigma) {}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[3][0];
  const bool need_j = anyJacobian(jacobians, 5);
  const AnchoredChain chain = chainFromBlocks(parameters, obs_);
  const Eigen::Vector3d& P = chain.p_cj;
  const Eigen::Vector3d ray_j = obs_.rayJ(td);
  const double inv_z = 1.0 / P.z();
  Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_info_ * (P.head<2>() * inv_z - ray_j.head<2>());
  if (!need_j) return true;
  Eigen::Matrix<double, 2, 3> dr_dP;
  dr_dP << inv_z, 0.0, -P.x() * inv_z * inv_z,  //
      0.0, inv_z, -P.y() * inv_z * inv_z;
  dr_dP *= sqrt_info_;
  // x̄_j = x_j − (t_d − t_ref) ẋ_j enters with a minus sign: d r / d t_d gains +ẋ_j.
  const Eigen::Vector2d dr_dtd = sqrt_info_ * obs_.velocity_j;
  writeChainJacobians<2>(chain, dr_dP, dr_dtd, jacobians);
  return true;
}

InverseDepthPrior::InverseDepthPrior(double measured_depth_m, double sigma_inverse_depth)
    : measured_inverse_depth_(1.0 / measured_depth_m), sqrt_info_(1.0 / sigma_inverse_depth) {}

bool InverseDepthPrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  residuals[0] = sqrt_info_ * (measured_inverse_depth_ - parameters[0][0]);
  if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = -sqrt_info_;
  return true;
}

DepthEdgeFactor::DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, double sigma_normalized,
                                 const DepthNoiseModel& noise)
    : obs_(obs),
      depth_j_(depth_j_m),
      inv_sigma_xy_(1.0 / (depth_j_m * sigma_normalized)),
      inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m)) {}

bool DepthEdgeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[3][0];
  const bool need_j = anyJacobian(jacobians, 5);
  const AnchoredChain chain = chainFromBlocks(parameters, obs_);
  const Eigen::Vector3d& P = chain.p_cj;
  const Eigen::Vector3d measured = depth_j_ * obs_.rayJ(td);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r.x() = inv_sigma_xy_ * (measured.x() - P.x());
  r.y() = inv_sigma_xy_ * (measured.y() - P.y());
  r.z() = inv_sigma_lambda_ * (1.0 / depth_j_ - 1.0 / P.z());
  if (!need_j) return true;
  Eigen::Matrix3d dr_dP = Eigen::Matrix3d::Zero();
  dr_dP(0, 0) = -inv_sigma_xy_;
  dr_dP(1, 1) = -inv_sigma_xy_;
  dr_dP(2, 2) = inv_sigma_lambda_ / (P.z() * P.z());
  // The measured X, Y move with the time-shifted ray: d/d t_d = −Z_j ẋ_j.
  const Eigen::Vector3d dr_dtd(-inv_sigma_xy_ * depth_j_ * obs_.velocity_j.x(),
                               -inv_sigma_xy_ * depth_j_ * obs_.velocity_j.y(), 0.0);
  writeChainJacobians<3>(chain, dr_dP, dr_dtd, jacobians);
  return true;
}

InverseDepthEdgeFactor::InverseDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m,
                                               const DepthNoiseModel& noise)
    : obs_(obs), inverse_depth_j_(1.0 / depth_j_m), inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m)) {}

bool InverseDepthEdgeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const bool need_j = anyJacobian(jacobians, 5);
  const AnchoredChain chain = chainFromBlocks(parameters, obs_);
  const double z = chain.p_cj.z();
  residuals[0] = inv_sigma_lambda_ * (inverse_depth_j_ - 1.0 / z);
  if (!need_j) return true;
  const Eigen::Matrix<double, 1, 3> dr_dP(0.0, 0.0, inv_sigma_lambda_ / (z * z));
  writeChainJacobians<1>(chain, dr_dP, Eigen::Matrix<double, 1, 1>::Zero(), jacobians);
  return true;
}

MapPointFactor::MapPointFactor(const Eigen::Vector3d& p_w, const Eigen::Vector2d& xy_j, double sigma_normalized)
    : p_w_(p_w), xy_j_(xy_j), sqrt_info_(1.0 / sigma_normalized) {}

bool MapPointFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Vector3d p_w_b(posePosition(parameters[0]));
  const Eigen::Matrix3d R_w_b = Eigen::Quaterniond(poseRotation(parameters[0])).normalized().toRotationMatrix();
  const Transform T_c_b = poseFromBlock(parameters[1]).inverse();
  const Eigen::Vector3d P_b = R_w_b.transpose() * (p_w_ - p_w_b);
  const Eigen::Vector3d P = T_c_b * P_b;
  const double inv_z = 1.0 / P.z();
  Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_info_ * (P.head<2>() * inv_z - xy_j_);
  if (!anyJacobian(jacobians, 2)) return true;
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
    writePoseJacobian<2>(dr_dP * R_c_b * dPb, jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    // P = R_c_b (P_b − p_b_c): d/dδp = −R_c_b; R_b_c ← R_b_c Exp(δθ): d/dδθ = [P]×.
    Eigen::Matrix<double, 3, 6> dP;
    dP.leftCols<3>() = -R_c_b;
    dP.rightCols<3>() = skew(P);
    writePoseJacobian<2>(dr_dP * dP, jacobians[1]);
  }
  return true;
}

}  // namespace rgbdvio
