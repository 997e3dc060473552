// IMU preintegration factor ur_j between consecutive keyframes i and j (15-d residual of
// Preintegration::residual(), whitened by its covariance), with analytic Jacobians.
#pragma once

#include <rgbdvio/imu/preintegration.h>

#include <ceres/sized_cost_function.h>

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

}  // namespace rgbdvio
