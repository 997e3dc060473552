// A Gaussian prior on a whole pose block:
//   r = [(p − p₀)/σ_p ; Log(R₀ᵀ R)/σ_θ].
// The estimator puts it on the camera-IMU extrinsic when it calibrates that online
// (EstimatorOptions::estimate_extrinsic): the calibration file's value, trusted to σ_p and σ_θ,
// so the extrinsic stays defined while the window's motion does not yet excite all of it.
// One block, the pose (7).
#pragma once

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

}  // namespace rgbdvio
