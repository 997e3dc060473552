// ceres::Manifold of the 7-double pose block: R³ × SO(3) with a right-perturbed rotation
// (see state_blocks.h for the layout and the Jacobian convention).
#pragma once

#include <ceres/manifold.h>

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

}  // namespace rgbdvio
