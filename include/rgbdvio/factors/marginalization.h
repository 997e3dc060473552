// Marginalization: the residual blocks that touch the states leaving the window are
// linearized, the leaving states eliminated by a Schur complement, and what remains becomes a
// linear prior `or` on the states that stay (paper eq. 4, as in VINS-Mono).
#pragma once

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>

#include <map>
#include <memory>
#include <set>
#include <vector>

namespace rgbdvio {

/// The prior r(x) = r₀ + J (x ⊟ x₀) on the kept blocks, x₀ their values at marginalization.
/// Block kinds are told apart by size: 7 doubles = pose (tangent 6, see state_blocks.h),
/// anything else Euclidean.
struct LinearizedPrior {
  std::vector<double*> blocks;  ///< addresses of the kept parameter blocks
  std::vector<int> ambient_sizes;
  std::vector<int> tangent_offsets;     ///< column of each block in J
  std::vector<std::vector<double>> x0;  ///< linearization point per block
  Eigen::MatrixXd J;                    ///< rank × tangent dimension
  Eigen::VectorXd r0;
  int tangentSize() const { return static_cast<int>(J.cols()); }
};

/// Removes what the prior says along `directions` (columns: tangent vectors over its blocks,
/// at x₀): J ← J (I − N (NᵀN)⁻¹ Nᵀ), r₀ kept. For directions that no measurement observes (the
/// window's position and heading), a prior whose parts were linearized at different states
/// claims information it does not have; without it the prior is flat along them, as the
/// measurements it stands for are.
void projectOutOfPrior(LinearizedPrior* prior, const Eigen::MatrixXd& directions);

class Marginalizer {
 public:
  /// Adds a residual block (not owned; must stay alive until marginalize() returns).
  /// `loss` may be null.
  void addResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                        const std::vector<double*>& parameter_blocks);

  /// Eliminates `marginalized` (block addresses) from the added residual blocks and returns
  /// the prior on every other block they touch. Blocks in `constant` are treated as fixed
  /// (not part of the prior). Returns nullptr when no residual touches a marginalized block.
  std::shared_ptr<LinearizedPrior> marginalize(const std::set<const double*>& marginalized,
                                               const std::set<const double*>& constant = {}) const;

 private:
  struct Residual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    std::vector<double*> blocks;
  };
  std::vector<Residual> residuals_;
};

/// The prior as a Ceres cost over its kept blocks (in LinearizedPrior::blocks order).
class MarginalizationFactor final : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const LinearizedPrior> prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::shared_ptr<const LinearizedPrior> prior_;
};

}  // namespace rgbdvio
