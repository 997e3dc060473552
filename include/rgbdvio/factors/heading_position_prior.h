// A soft prior on the four directions a visual-inertial window cannot observe, position and
// heading (yaw about gravity) of one keyframe:
//   r = [(p − p₀)/σ_p ; ψ(R R₀ᵀ)/σ_ψ],   ψ = closestYawAngle (so3.h), defined for any attitude.
// The estimator holds the window's gauge with it while map points tie the window to an earlier
// visit (map reuse): a tie then moves the window by what the map shows beyond the expected
// drift, instead of all the way to one noisy view of the map. One block, the pose (7).
#pragma once

#include <rgbdvio/geometry/transform.h>

#include <ceres/sized_cost_function.h>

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

}  // namespace rgbdvio
