// Marginalization: the residual blocks that touch the states leaving the window are
// linearized, the leaving states eliminated by a Schur complement, and what remains becomes a
// linear prior `or` on the states that stay (paper eq. 4, as in VINS-Mono).
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/so3.h>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>

#include <memory>
#include <set>
#include <string>
#include <utility>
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

/// Collects the residual blocks around the states that leave the window and eliminates them.
///
/// Ownership. The marginalizer does not own what the first addResidualBlock() is given: in a
/// sliding window the costs that touch the leaving states are the ones the window's
/// ceres::Problem already holds (and owns), evaluated once more here at the solution; a copy
/// would duplicate every cost's state, and owning them would delete them under the problem.
/// Those costs, their losses and the parameter blocks must stay alive until marginalize()
/// returns. A cost built only for the marginalization is handed over with the second
/// overload, which keeps it (and its loss) alive as long as the marginalizer.
class Marginalizer {
 public:
  /// Adds a residual block (not owned; must stay alive until marginalize() returns).
  /// `loss` may be null.
  void addResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                        const std::vector<double*>& parameter_blocks);
  /// Adds a residual block whose cost and loss (may be null) the marginalizer owns. Throws
  /// InputError for a null cost or when the blocks do not match the cost's block count.
  void addResidualBlock(std::unique_ptr<const ceres::CostFunction> cost,
                        std::unique_ptr<const ceres::LossFunction> loss, const std::vector<double*>& parameter_blocks);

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
  // Costs and losses handed over by the owning addResidualBlock(); shared, so that a copy of
  // the marginalizer keeps them alive too.
  std::vector<std::shared_ptr<const ceres::CostFunction>> owned_costs_;
  std::vector<std::shared_ptr<const ceres::LossFunction>> owned_losses_;
};

/// The prior as a Ceres cost over its kept blocks (in LinearizedPrior::blocks order).
class MarginalizationFactor final : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const LinearizedPrior> prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::shared_ptr<const LinearizedPrior> prior_;
};

// ---- inline definitions -----------------------------------------------------------------

inline void Marginalizer::addResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                           const std::vector<double*>& parameter_blocks) {
  residuals_.push_back({cost, loss, parameter_blocks});
}

inline void Marginalizer::addResidualBlock(std::unique_ptr<const ceres::CostFunction> cost,
                                           std::unique_ptr<const ceres::LossFunction> loss,
                                           const std::vector<double*>& parameter_blocks) {
  if (cost == nullptr) throw InputError("Marginalizer::addResidualBlock: the cost is null");
  if (cost->parameter_block_sizes().size() != parameter_blocks.size()) {
    throw InputError("Marginalizer::addResidualBlock: " + std::to_string(parameter_blocks.size()) +
                     " parameter blocks for a cost of " + std::to_string(cost->parameter_block_sizes().size()));
  }
  residuals_.push_back({cost.get(), loss.get(), parameter_blocks});
  owned_costs_.emplace_back(std::move(cost));
  if (residuals_.back().loss != nullptr) owned_losses_.emplace_back(std::move(loss));
}

}  // namespace rgbdvio
