// A soft prior on the four directions a visual-inertial window cannot observe, position and
// heading (yaw about gravity) of one keyframe:
//   r = [(p − p₀)/σ_p ; ψ(R R₀ᵀ)/σ_ψ],   ψ = closestYawAngle (so3.h), defined for any attitude.
// The estimator holds the window's gauge with it while map points tie the window to an earlier
// visit (map reuse): a tie then moves the window by what the map shows beyond the expected
// drift, instead of all the way to one noisy view of the map. One block, the pose (7).
#pragma once

#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>

#include <ceres/sized_cost_function.h>

#include <cmath>

namespace rgbdvio {

class HeadingPositionPrior final : public ceres::SizedCostFunction<4, 7> {
 public:
  HeadingPositionPrior(const Transform& T_w_b0, double sigma_position_m, double sigma_heading_rad);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d p0_;
  Eigen::Matrix3d R0_;
  double inv_sigma_p_;
  double inv_sigma_psi_;
};

// ---- definitions ------------------------------------------------------------------------

inline HeadingPositionPrior::HeadingPositionPrior(const Transform& T_w_b0, double sigma_position_m,
                                                  double sigma_heading_rad)
    : p0_(T_w_b0.translation()),
      R0_(T_w_b0.rotationMatrix()),
      inv_sigma_p_(1.0 / sigma_position_m),
      inv_sigma_psi_(1.0 / sigma_heading_rad) {}

inline bool HeadingPositionPrior::Evaluate(double const* const* parameters, double* residuals,
                                           double** jacobians) const {
  const Eigen::Vector3d p(posePosition(parameters[0]));
  const Eigen::Matrix3d R = Eigen::Quaterniond(poseRotation(parameters[0])).normalized().toRotationMatrix();
  const Eigen::Matrix3d M = R * R0_.transpose();
  const double a = M(1, 0) - M(0, 1);
  const double b = M(0, 0) + M(1, 1);
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r.head<3>() = inv_sigma_p_ * (p - p0_);
  r(3) = inv_sigma_psi_ * std::atan2(a, b);
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;
  Eigen::Map<Eigen::Matrix<double, 4, 7, Eigen::RowMajor>> J(jacobians[0]);
  J.setZero();
  J.block<3, 3>(0, 0) = inv_sigma_p_ * Eigen::Matrix3d::Identity();
  // R ← R Exp(δθ) moves M by dM = R [e_k]× R₀ᵀ δθ_k; ψ = atan2(a, b) by (b da − a db)/(a² + b²).
  const double n = a * a + b * b;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix3d dM = R * skew(Eigen::Vector3d::Unit(k)) * R0_.transpose();
    const double da = dM(1, 0) - dM(0, 1);
    const double db = dM(0, 0) + dM(1, 1);
    J(3, 3 + k) = inv_sigma_psi_ * (b * da - a * db) / n;
  }
  return true;
}

}  // namespace rgbdvio
