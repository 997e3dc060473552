// A Gaussian prior on the accelerometer bias of a speed-and-biases block (v, b_a, b_g):
// r = (b_a − b_a0)/σ. The estimator puts it on each session's first keyframe: in a young
// window that turns more than it moves, b_a trades with gravity and the velocities almost
// freely, and the sensor's turn-on bias bounds it. One block (9).
#pragma once

#include <rgbdvio/factors/state_blocks.h>

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

namespace rgbdvio {

class AccelBiasPrior final : public ceres::SizedCostFunction<3, kSpeedBiasSize> {
 public:
  AccelBiasPrior(const Eigen::Vector3d& accel_bias, double sigma) : b0_(accel_bias), inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = inv_sigma_ * (Eigen::Map<const Eigen::Vector3d>(parameters[0] + 3) - b0_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, kSpeedBiasSize, Eigen::RowMajor>> J(jacobians[0]);
      J.setZero();
      J.block<3, 3>(0, 3).diagonal().setConstant(inv_sigma_);
    }
    return true;
  }

 private:
  Eigen::Vector3d b0_;
  double inv_sigma_;
};

}  // namespace rgbdvio
