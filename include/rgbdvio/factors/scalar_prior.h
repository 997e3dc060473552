// A Gaussian prior on a scalar block: r = (x − x₀)/σ. The estimator holds the depth camera's
// scale near 1 with it when it estimates that online (EstimatorOptions::estimate_depth_scale),
// so the scale stays defined while the window's motion does not yet say what the IMU's metric
// makes of it. One block (1).
#pragma once

#include <ceres/sized_cost_function.h>

namespace rgbdvio {

class ScalarPrior final : public ceres::SizedCostFunction<1, 1> {
 public:
  ScalarPrior(double x0, double sigma) : x0_(x0), inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = inv_sigma_ * (parameters[0][0] - x0_);
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = inv_sigma_;
    return true;
  }

 private:
  double x0_;
  double inv_sigma_;
};

}  // namespace rgbdvio
