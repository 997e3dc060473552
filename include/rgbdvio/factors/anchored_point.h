// A landmark parameterized by its inverse depth λ in the anchor camera i, carried into an
// observing camera j: P_cj = T_c_b T_bj_w T_w_bi T_b_c (x̄_i / λ), with its Jacobians.
// Shared by the reprojection factor and the depth edge.
#pragma once

#include <rgbdvio/factors/state_blocks.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rgbdvio {

/// One feature seen in anchor keyframe i and observing keyframe j: undistorted normalized
/// coordinates and their image velocities (for the time-offset correction), and for each of
/// the two frames the time offset t_d that placed its state (state time = stamp + t_d then).
/// The offsets differ once t_d is estimated online: each frame's state sits at the time the
/// estimate of its day gave, and only the change since then may move its observation.
struct AnchoredObservation {
  Eigen::Vector2d xy_i = Eigen::Vector2d::Zero();
  Eigen::Vector2d xy_j = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_i = Eigen::Vector2d::Zero();  ///< normalized units per second
  Eigen::Vector2d velocity_j = Eigen::Vector2d::Zero();
  double td_reference_i_s = 0.0;
  double td_reference_j_s = 0.0;

  /// Observations moved to the state time for offset t_d: x̄ = x − (t_d − t_d,ref) · ẋ.
  Eigen::Vector3d rayI(double td) const {
    const Eigen::Vector2d xy = xy_i - (td - td_reference_i_s) * velocity_i;
    return {xy.x(), xy.y(), 1.0};
  }
  Eigen::Vector3d rayJ(double td) const {
    const Eigen::Vector2d xy = xy_j - (td - td_reference_j_s) * velocity_j;
    return {xy.x(), xy.y(), 1.0};
  }
};

/// The chain P_cj = R_c_b (R_jᵀ (R_i (R_b_c P_ci + p_b_c) + p_i − p_j) − p_b_c), P_ci = x̄_i / λ,
/// with the rotations and the intermediate points its Jacobians need.
struct AnchoredChain {
  Eigen::Matrix3d R_i, R_j, R_bc;
  Eigen::Vector3d ray_i;  ///< x̄_i at the offset t_d, homogeneous
  Eigen::Vector3d p_ci, p_bi, p_bj, p_cj;
  Eigen::Vector3d dray_i_dtd;  ///< d x̄_i / d t_d = (−ẋ_i, 0)
  double inverse_depth = 1.0;
};

/// The chain for pose blocks pose_i, pose_j and T_b_c in the layout of state_blocks.h.
AnchoredChain anchoredChain(const double* pose_i, const double* pose_j, const double* extrinsic, double inverse_depth,
                            const AnchoredObservation& obs, double td);

/// The Jacobians of an R-row residual r(P_cj) (+ a direct t_d term) with respect to the blocks
/// {pose_i, pose_j, λ, t_d, T_b_c}, written in Ceres' row-major layout: R×7 for the pose blocks
/// (right-perturbed rotations, 7th column zero), R×1 for λ and t_d. Null entries are skipped.
/// dr_dP is multiplied through the chain from the left (dr_dP R_c_b first), so no 3×6 Jacobian
/// of P_cj is formed: for R = 1 or 2 that is about half the arithmetic.
template <int R>
void writeChainJacobians(const AnchoredChain& c, const Eigen::Matrix<double, R, 3>& dr_dP,
                         const Eigen::Matrix<double, R, 1>& dr_dtd_direct, double** jacobians) {
  using RowsBy3 = Eigen::Matrix<double, R, 3>;
  using PoseJacobian = Eigen::Map<Eigen::Matrix<double, R, 7, Eigen::RowMajor>>;
  // Row k of X [p]× is (X_k × p)ᵀ.
  const auto timesSkew = [](const RowsBy3& X, const Eigen::Vector3d& p) {
    RowsBy3 out;
    for (int k = 0; k < R; ++k) out.row(k) = X.row(k).cross(p.transpose());
    return out;
  };
  const RowsBy3 A = dr_dP * c.R_bc.transpose();  // d r / d P_bj
  const RowsBy3 B = A * c.R_j.transpose();       // d r / d P_w
  const RowsBy3 C = B * c.R_i;                   // d r / d P_bi
  const RowsBy3 E = C * c.R_bc;                  // d r / d P_ci
  if (jacobians[0] != nullptr) {
    PoseJacobian J(jacobians[0]);
    J.template leftCols<3>() = B;
    J.template middleCols<3>(3) = -timesSkew(C, c.p_bi);
    J.col(6).setZero();
  }
  if (jacobians[1] != nullptr) {
    PoseJacobian J(jacobians[1]);
    J.template leftCols<3>() = -B;
    J.template middleCols<3>(3) = timesSkew(A, c.p_bj);
    J.col(6).setZero();
  }
  const double inv_lambda = 1.0 / c.inverse_depth;
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, R, 1>>{jacobians[2]} = -(E * c.ray_i) * (inv_lambda * inv_lambda);
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, R, 1>>{jacobians[3]} = (E * c.dray_i_dtd) * inv_lambda + dr_dtd_direct;
  }
  if (jacobians[4] != nullptr) {
    // p_b_c enters twice, R_b_c three times: carrying P_ci into body i (R_b_c Exp(δθ) P_ci moves
    // P_bi by −R_b_c [P_ci]× δθ) and taking body j to camera j (Exp(−δθ) R_c_b turns P_cj by
    // [P_cj]× δθ).
    PoseJacobian J(jacobians[4]);
    J.template leftCols<3>() = C - A;
    J.template middleCols<3>(3) = timesSkew(dr_dP, c.p_cj) - timesSkew(E, c.p_ci);
    J.col(6).setZero();
  }
}

// ---- definitions ------------------------------------------------------------------------

inline AnchoredChain anchoredChain(const double* pose_i, const double* pose_j, const double* extrinsic,
                                   double inverse_depth, const AnchoredObservation& obs, double td) {
  AnchoredChain c;
  c.R_i = Eigen::Quaterniond(poseRotation(pose_i)).normalized().toRotationMatrix();
  c.R_j = Eigen::Quaterniond(poseRotation(pose_j)).normalized().toRotationMatrix();
  c.R_bc = Eigen::Quaterniond(poseRotation(extrinsic)).normalized().toRotationMatrix();
  const Eigen::Vector3d p_bc(posePosition(extrinsic));
  c.inverse_depth = inverse_depth;
  c.ray_i = obs.rayI(td);
  c.dray_i_dtd = Eigen::Vector3d(-obs.velocity_i.x(), -obs.velocity_i.y(), 0.0);
  c.p_ci = c.ray_i / inverse_depth;
  c.p_bi = c.R_bc * c.p_ci + p_bc;
  const Eigen::Vector3d p_w = c.R_i * c.p_bi + Eigen::Vector3d(posePosition(pose_i));
  c.p_bj = c.R_j.transpose() * (p_w - Eigen::Vector3d(posePosition(pose_j)));
  c.p_cj = c.R_bc.transpose() * (c.p_bj - p_bc);
  return c;
}

}  // namespace rgbdvio
