#include <rgbdvio/factors/vision_factors.h>

#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>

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

// Writes d r / d {pose_i, pose_j, λ, t_d} = dr_dP · dP/d(·) (+ the direct t_d term).
template <int R>
void writeJacobians(const Eigen::Matrix<double, R, 3>& dr_dP, const AnchoredPoint& ap,
                    const Eigen::Matrix<double, R, 1>& dr_dtd_direct, double** jacobians) {
  using RowMajorRx7 = Eigen::Matrix<double, R, 7, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMajorRx7> J(jacobians[0]);
    J.template leftCols<6>() = dr_dP * ap.J_pose_i;
    J.col(6).setZero();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMajorRx7> J(jacobians[1]);
    J.template leftCols<6>() = dr_dP * ap.J_pose_j;
    J.col(6).setZero();
  }
  if (jacobians[2] != nullptr) Eigen::Map<Eigen::Matrix<double, R, 1>>{jacobians[2]} = dr_dP * ap.J_lambda;
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, R, 1>>{jacobians[3]} = dr_dP * ap.J_td + dr_dtd_direct;
  }
}

// The anchored point for the blocks [pose_i, pose_j, λ, t_d] that both vision factors take.
AnchoredPoint transferFromBlocks(double const* const* parameters, const Transform& T_b_c,
                                 const AnchoredObservation& obs, bool with_jacobians) {
  return transferAnchoredPoint(poseFromBlock(parameters[0]), poseFromBlock(parameters[1]), T_b_c, parameters[2][0], obs,
                               parameters[3][0], with_jacobians);
}

}  // namespace

ReprojectionFactor::ReprojectionFactor(const AnchoredObservation& obs, const Transform& T_b_c, double sigma)
    : obs_(obs), T_b_c_(T_b_c), sqrt_info_(1.0 / sigma) {}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[3][0];
  const bool need_j = anyJacobian(jacobians, 4);
  const AnchoredPoint ap = transferFromBlocks(parameters, T_b_c_, obs_, need_j);
  const Eigen::Vector3d& P = ap.p_cj;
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
  writeJacobians<2>(dr_dP, ap, dr_dtd, jacobians);
  return true;
}

InverseDepthPrior::InverseDepthPrior(double measured_depth_m, double sigma_inverse_depth)
    : measured_inverse_depth_(1.0 / measured_depth_m), sqrt_info_(1.0 / sigma_inverse_depth) {}

bool InverseDepthPrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  residuals[0] = sqrt_info_ * (measured_inverse_depth_ - parameters[0][0]);
  if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = -sqrt_info_;
  return true;
}

DepthEdgeFactor::DepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m, const Transform& T_b_c,
                                 double sigma_normalized, const DepthNoiseModel& noise)
    : obs_(obs),
      depth_j_(depth_j_m),
      T_b_c_(T_b_c),
      inv_sigma_xy_(1.0 / (depth_j_m * sigma_normalized)),
      inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m)) {}

bool DepthEdgeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[3][0];
  const bool need_j = anyJacobian(jacobians, 4);
  const AnchoredPoint ap = transferFromBlocks(parameters, T_b_c_, obs_, need_j);
  const Eigen::Vector3d& P = ap.p_cj;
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
  writeJacobians<3>(dr_dP, ap, dr_dtd, jacobians);
  return true;
}

InverseDepthEdgeFactor::InverseDepthEdgeFactor(const AnchoredObservation& obs, double depth_j_m,
                                               const Transform& T_b_c, const DepthNoiseModel& noise)
    : obs_(obs),
      inverse_depth_j_(1.0 / depth_j_m),
      T_b_c_(T_b_c),
      inv_sigma_lambda_(1.0 / noise.sigmaInverseDepth(depth_j_m)) {}

bool InverseDepthEdgeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const bool need_j = anyJacobian(jacobians, 4);
  const AnchoredPoint ap = transferFromBlocks(parameters, T_b_c_, obs_, need_j);
  const double z = ap.p_cj.z();
  residuals[0] = inv_sigma_lambda_ * (inverse_depth_j_ - 1.0 / z);
  if (!need_j) return true;
  const Eigen::Matrix<double, 1, 3> dr_dP(0.0, 0.0, inv_sigma_lambda_ / (z * z));
  writeJacobians<1>(dr_dP, ap, Eigen::Matrix<double, 1, 1>::Zero(), jacobians);
  return true;
}

MapPointFactor::MapPointFactor(const Eigen::Vector3d& p_w, const Eigen::Vector2d& xy_j, const Transform& T_b_c,
                               double sigma_normalized)
    : p_w_(p_w), xy_j_(xy_j), T_c_b_(T_b_c.inverse()), sqrt_info_(1.0 / sigma_normalized) {}

bool MapPointFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Vector3d p_w_b(posePosition(parameters[0]));
  const Eigen::Matrix3d R_w_b = Eigen::Quaterniond(poseRotation(parameters[0])).normalized().toRotationMatrix();
  const Eigen::Vector3d P_b = R_w_b.transpose() * (p_w_ - p_w_b);
  const Eigen::Vector3d P = T_c_b_ * P_b;
  const double inv_z = 1.0 / P.z();
  Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_info_ * (P.head<2>() * inv_z - xy_j_);
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;
  Eigen::Matrix<double, 2, 3> dr_dP;
  dr_dP << inv_z, 0.0, -P.x() * inv_z * inv_z,  //
      0.0, inv_z, -P.y() * inv_z * inv_z;
  dr_dP *= sqrt_info_;
  // P_b = Rᵀ(P_w − p): d/dδp = −Rᵀ; R ← R Exp(δθ) turns P_b into Exp(−δθ) P_b: d/dδθ = [P_b]×.
  Eigen::Matrix<double, 3, 6> dPb;
  dPb.leftCols<3>() = -R_w_b.transpose();
  dPb.rightCols<3>() = skew(P_b);
  Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
  J.leftCols<6>() = dr_dP * T_c_b_.rotationMatrix() * dPb;
  J.col(6).setZero();
  return true;
}

}  // namespace rgbdvio
