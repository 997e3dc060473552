// ceres::Manifold of the 7-double pose block: R³ × SO(3) with a right-perturbed rotation
// (see state_blocks.h for the layout and the Jacobian convention).
#pragma once

#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>

#include <ceres/manifold.h>

#include <Eigen/Core>

namespace rgbdvio {

class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  /// x ⊞ δ = [p + δp, q ⊗ Exp(δθ)].
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  /// [I₆; 0]: the factors already differentiate with respect to δ (see state_blocks.h).
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool RightMultiplyByPlusJacobian(const double* x, int num_rows, const double* ambient_matrix,
                                   double* tangent_matrix) const override;
  /// y ⊟ x = [p_y − p_x, Log(q_xᵀ q_y)].
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// The 7-double pose block with its position held: tangent δθ only, x ⊞ δθ = [p, q ⊗ Exp(δθ)],
/// the position copied bit for bit. For the camera-IMU extrinsic when only its rotation is
/// calibrated online (EstimatorOptions::estimate_extrinsic_rotation). The factors' Jacobians
/// are PoseManifold's (columns δp, δθ, 0); this one keeps the δθ columns.
class RotationOnlyPoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  /// [0₃; I₃; 0]: the δθ columns of the factors' pose Jacobians.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool RightMultiplyByPlusJacobian(const double* x, int num_rows, const double* ambient_matrix,
                                   double* tangent_matrix) const override;
  /// y ⊟ x = Log(q_xᵀ q_y) (the positions are equal on this manifold).
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// ---- definitions ------------------------------------------------------------------------

inline bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Vector3d> dp(delta);
  const Eigen::Map<const Eigen::Vector3d> dtheta(delta + 3);
  packPose(posePosition(x) + dp, Eigen::Quaterniond(poseRotation(x)) * expQuaternion(dtheta), x_plus_delta);
  return true;
}

inline bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topRows<6>().setIdentity();
  return true;
}

inline bool PoseManifold::RightMultiplyByPlusJacobian(const double* /*x*/, int num_rows, const double* ambient_matrix,
                                                      double* tangent_matrix) const {
  // Row-major (num_rows × 7) · [I₆; 0] = the first six columns.
  for (int r = 0; r < num_rows; ++r) {
    for (int c = 0; c < 6; ++c) tangent_matrix[r * 6 + c] = ambient_matrix[r * 7 + c];
  }
  return true;
}

inline bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::Matrix<double, 6, 1>> d(y_minus_x);
  d.head<3>() = posePosition(y) - posePosition(x);
  d.tail<3>() = logQuaternion(Eigen::Quaterniond(poseRotation(x)).conjugate() * Eigen::Quaterniond(poseRotation(y)));
  return true;
}

inline bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.leftCols<6>().setIdentity();
  return true;
}

inline bool RotationOnlyPoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Vector3d> dtheta(delta);
  const Eigen::Quaterniond q = Eigen::Quaterniond(poseRotation(x)) * expQuaternion(dtheta);
  packPose(posePosition(x), q, x_plus_delta);
  return true;
}

inline bool RotationOnlyPoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 3, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.middleRows<3>(3).setIdentity();
  return true;
}

inline bool RotationOnlyPoseManifold::RightMultiplyByPlusJacobian(const double* /*x*/, int num_rows,
                                                                  const double* ambient_matrix,
                                                                  double* tangent_matrix) const {
  // Row-major (num_rows × 7) · [0₃; I₃; 0] = columns 3, 4, 5.
  for (int r = 0; r < num_rows; ++r) {
    for (int c = 0; c < 3; ++c) tangent_matrix[r * 3 + c] = ambient_matrix[r * 7 + 3 + c];
  }
  return true;
}

inline bool RotationOnlyPoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::Vector3d>{y_minus_x} =
      logQuaternion(Eigen::Quaterniond(poseRotation(x)).conjugate() * Eigen::Quaterniond(poseRotation(y)));
  return true;
}

inline bool RotationOnlyPoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.middleCols<3>(3).setIdentity();
  return true;
}

}  // namespace rgbdvio
