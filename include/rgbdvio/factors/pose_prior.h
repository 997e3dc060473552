// A Gaussian prior on a whole pose block:
//   r = [(p − p₀)/σ_p ; Log(R₀ᵀ R)/σ_θ].
// The estimator puts it on the camera-IMU extrinsic when it calibrates that online
// (EstimatorOptions::estimate_extrinsic): the calibration file's value, trusted to σ_p and σ_θ,
// so the extrinsic stays defined while the window's motion does not yet excite all of it.
// One block, the pose (7).
#pragma once

#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>

#include <ceres/sized_cost_function.h>

namespace rgbdvio {

class PosePrior final : public ceres::SizedCostFunction<6, 7> {
 public:
  PosePrior(const Transform& T0, double sigma_position_m, double sigma_rotation_rad);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d p0_;
  Eigen::Quaterniond q0_;
  double inv_sigma_p_;
  double inv_sigma_theta_;
};

// ---- definitions ------------------------------------------------------------------------

inline PosePrior::PosePrior(const Transform& T0, double sigma_position_m, double sigma_rotation_rad)
    : p0_(T0.translation()),
      q0_(T0.rotation()),
      inv_sigma_p_(1.0 / sigma_position_m),
      inv_sigma_theta_(1.0 / sigma_rotation_rad) {}

inline bool PosePrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Vector3d p(posePosition(parameters[0]));
  const Eigen::Quaterniond q = Eigen::Quaterniond(poseRotation(parameters[0])).normalized();
  const Eigen::Vector3d phi = logQuaternion(q0_.conjugate() * q);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = inv_sigma_p_ * (p - p0_);
  r.tail<3>() = inv_sigma_theta_ * phi;
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
  J.setZero();
  J.block<3, 3>(0, 0) = inv_sigma_p_ * Eigen::Matrix3d::Identity();
  // R ← R Exp(δθ): Log(R₀ᵀ R Exp(δθ)) ≈ φ + J_r⁻¹(φ) δθ.
  J.block<3, 3>(3, 3) = inv_sigma_theta_ * rightJacobianInverseSO3(phi);
  return true;
}

}  // namespace rgbdvio
