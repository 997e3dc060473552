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
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <map>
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

// ---- definitions ------------------------------------------------------------------------

namespace marginalization_detail {

inline int tangentSizeOf(int ambient) {
  return ambient == kPoseSize ? kPoseTangentSize : ambient;
}

// x ⊟ x₀ for one block, and d(x ⊟ x₀)/dδ (tangent × tangent).
inline void blockDifference(const double* x, const std::vector<double>& x0, int ambient, double* dx,
                            Eigen::MatrixXd* J) {
  const int n = tangentSizeOf(ambient);
  if (ambient == kPoseSize) {
    const Eigen::Quaterniond q0(Eigen::Map<const Eigen::Quaterniond>(x0.data() + 3));
    const Eigen::Quaterniond q(poseRotation(x));
    Eigen::Map<Eigen::Matrix<double, 6, 1>> d(dx);
    d.head<3>() = posePosition(x) - Eigen::Map<const Eigen::Vector3d>(x0.data());
    d.tail<3>() = logQuaternion(q0.conjugate() * q);
    if (J != nullptr) {
      J->setIdentity(6, 6);
      J->bottomRightCorner<3, 3>() = rightJacobianInverseSO3(d.tail<3>());
    }
  } else {
    for (int k = 0; k < n; ++k) dx[k] = x[k] - x0[static_cast<size_t>(k)];
    if (J != nullptr) J->setIdentity(n, n);
  }
}

// The robust loss as Ceres' solver linearizes it (internal/ceres/corrector.cc), so that the
// prior carries the curvature the window solve gave these residuals: with s = |r|², ρ'' ≤ 0
// (every robust loss: Cauchy, Huber, ...) scales r and J by √ρ' only; ρ'' > 0 adds Triggs'
// correction r ← √ρ'/(1 − α) r, J ← √ρ' (I − α r rᵀ/s) J, α = 1 − √(1 + 2 s ρ''/ρ').
// (Applying the correction for ρ'' < 0 instead, with α clamped near 1 past the inlier range,
// scaled outlier residuals by up to 10⁶ and made the prior's cost explode.)
inline void applyLoss(const ceres::LossFunction* loss, Eigen::VectorXd* r, std::vector<Eigen::MatrixXd>* J_blocks) {
  if (loss == nullptr) return;
  const double s = r->squaredNorm();
  double rho[3];
  loss->Evaluate(s, rho);
  const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
  if (s == 0.0 || rho[2] <= 0.0) {
    for (Eigen::MatrixXd& J : *J_blocks) J *= sqrt_rho1;
    *r *= sqrt_rho1;
    return;
  }
  const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(r->size(), r->size()) - (alpha / s) * (*r) * r->transpose();
  for (Eigen::MatrixXd& J : *J_blocks) J = sqrt_rho1 * P * J;
  *r *= sqrt_rho1 / (1.0 - alpha);
}

inline constexpr double kPseudoInverseEps = 1e-8;

// H_mm⁺ of the leading marg_dim block by its eigendecomposition (eigenvalues ≤ eps dropped).
inline Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& Hmm) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hmm + Hmm.transpose()));
  const Eigen::VectorXd inv_vals =
      (es.eigenvalues().array() > kPseudoInverseEps).select(es.eigenvalues().cwiseInverse(), 0.0);
  return es.eigenvectors() * inv_vals.asDiagonal() * es.eigenvectors().transpose();
}

// The Schur complement of the leading marg_dim block, with one dense pseudo-inverse.
inline void eliminateDense(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, int marg_dim, Eigen::MatrixXd* H_star,
                           Eigen::VectorXd* g_star) {
  const int keep_dim = static_cast<int>(H.rows()) - marg_dim;
  const Eigen::MatrixXd Hmm_inv = pseudoInverse(H.topLeftCorner(marg_dim, marg_dim));
  const Eigen::MatrixXd Hkm = H.bottomLeftCorner(keep_dim, marg_dim);
  *H_star = H.bottomRightCorner(keep_dim, keep_dim) - Hkm * Hmm_inv * Hkm.transpose();
  *g_star = g.tail(keep_dim) - Hkm * Hmm_inv * g.head(marg_dim);
}

// The dimensions of the marginalized blocks of tangent size 1 (the landmarks' inverse depths).
inline std::vector<int> scalarDims(const std::vector<const double*>& order, size_t num_marg_blocks,
                                   const std::map<const double*, int>& offset,
                                   const std::map<const double*, int>& ambient) {
  std::vector<int> dims;
  for (size_t k = 0; k < num_marg_blocks; ++k) {
    if (tangentSizeOf(ambient.at(order[k])) == 1) dims.push_back(offset.at(order[k]));
  }
  return dims;
}

// The same Schur complement in two steps, when the marginalized scalars do not couple with each
// other (no residual holds two inverse depths, so their block of H_mm is diagonal): each scalar
// by its own pivot, a rank-one update of the rows it touches, then the remaining marginalized
// dimensions (the keyframe's pose and speed-bias, 15) by a small pseudo-inverse. Equal to the
// dense elimination wherever H_mm is invertible, and a fraction of its cost: H_mm is mostly
// the diagonal of a hundred inverse depths. False (nothing done) when the scalars do couple.
inline bool eliminateScalarsThenRest(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, int marg_dim,
                                     const std::vector<int>& scalar_dims, Eigen::MatrixXd* H_star,
                                     Eigen::VectorXd* g_star) {
  if (scalar_dims.size() < 2) return false;
  for (size_t a = 0; a < scalar_dims.size(); ++a) {
    for (size_t b = a + 1; b < scalar_dims.size(); ++b) {
      if (H(scalar_dims[a], scalar_dims[b]) != 0.0) return false;
    }
  }
  const int dim = static_cast<int>(H.rows());
  std::vector<char> is_scalar(static_cast<size_t>(dim), 0);
  for (const int d : scalar_dims) is_scalar[static_cast<size_t>(d)] = 1;
  // The other dimensions, marginalized ones first: rest[i] is row i of the reduced problem.
  std::vector<int> rest;
  for (int d = 0; d < dim; ++d) {
    if (!is_scalar[static_cast<size_t>(d)]) rest.push_back(d);
  }
  const int n = static_cast<int>(rest.size());
  const int rest_marg = marg_dim - static_cast<int>(scalar_dims.size());
  Eigen::MatrixXd Hr(n, n);
  Eigen::VectorXd gr(n);
  for (int i = 0; i < n; ++i) {
    gr(i) = g(rest[i]);
    for (int j = 0; j < n; ++j) Hr(i, j) = H(rest[i], rest[j]);
  }
  std::vector<int> touched;
  for (const int s : scalar_dims) {
    const double pivot = H(s, s);
    if (!(pivot > kPseudoInverseEps)) continue;  // no information: its eigenvalue is dropped
    touched.clear();
    for (int i = 0; i < n; ++i) {
      if (H(rest[i], s) != 0.0) touched.push_back(i);
    }
    for (const int i : touched) {
      const double hi = H(rest[i], s) / pivot;
      gr(i) -= hi * g(s);
      for (const int j : touched) Hr(i, j) -= hi * H(rest[j], s);
    }
  }
  if (rest_marg == 0) {
    *H_star = Hr;
    *g_star = gr;
    return true;
  }
  eliminateDense(Hr, gr, rest_marg, H_star, g_star);
  return true;
}

}  // namespace marginalization_detail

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

inline std::shared_ptr<LinearizedPrior> Marginalizer::marginalize(const std::set<const double*>& marginalized,
                                                                  const std::set<const double*>& constant) const {
  // Blocks involved: those of residuals touching a marginalized block; marginalized first,
  // each group in order of first appearance (never by address: the prior's layout, and with it
  // every rounding, must not change with where the allocator put the blocks).
  std::vector<const Residual*> used;
  std::map<const double*, int> ambient;
  std::vector<const double*> appearance;
  for (const Residual& res : residuals_) {
    const bool touches =
        std::any_of(res.blocks.begin(), res.blocks.end(), [&](double* b) { return marginalized.count(b) > 0; });
    if (!touches) continue;
    used.push_back(&res);
    for (size_t k = 0; k < res.blocks.size(); ++k) {
      if (ambient.emplace(res.blocks[k], res.cost->parameter_block_sizes()[k]).second) {
        appearance.push_back(res.blocks[k]);
      }
    }
  }
  if (used.empty()) return nullptr;

  std::vector<const double*> order;
  for (const double* b : appearance) {
    if (marginalized.count(b) > 0) order.push_back(b);
  }
  const size_t num_marg_blocks = order.size();
  for (const double* b : appearance) {
    if (marginalized.count(b) == 0 && constant.count(b) == 0) order.push_back(b);
  }
  std::map<const double*, int> offset;
  int dim = 0;
  int marg_dim = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    offset[order[k]] = dim;
    dim += marginalization_detail::tangentSizeOf(ambient[order[k]]);
    if (k + 1 == num_marg_blocks) marg_dim = dim;
  }

  // H = Σ JᵀJ, b = Σ Jᵀr over the tangent spaces (pose Jacobians: first 6 of 7 columns),
  // accumulated block by block: a residual touches 2–4 blocks of a problem of hundreds of
  // dimensions, so a dense m × dim Jacobian per residual would cost O(m·dim²) for zeros.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  std::vector<Eigen::MatrixXd> jac_tangent;
  std::vector<int> block_offset;
  for (const Residual* res : used) {
    const int m = res->cost->num_residuals();
    const std::vector<int32_t>& sizes = res->cost->parameter_block_sizes();
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(sizes.size());
    std::vector<double*> jac_ptrs(sizes.size());
    std::vector<const double*> params(res->blocks.begin(), res->blocks.end());
    for (size_t k = 0; k < sizes.size(); ++k) {
      jac[k].resize(m, sizes[k]);
      jac_ptrs[k] = jac[k].data();
    }
    Eigen::VectorXd r(m);
    if (!res->cost->Evaluate(params.data(), r.data(), jac_ptrs.data())) continue;
    jac_tangent.clear();
    block_offset.clear();
    for (size_t k = 0; k < sizes.size(); ++k) {
      const auto it = offset.find(res->blocks[k]);
      if (it == offset.end()) continue;  // constant block
      jac_tangent.emplace_back(jac[k].leftCols(marginalization_detail::tangentSizeOf(sizes[k])));
      block_offset.push_back(it->second);
    }
    marginalization_detail::applyLoss(res->loss, &r, &jac_tangent);
    for (size_t a = 0; a < jac_tangent.size(); ++a) {
      const Eigen::MatrixXd& Ja = jac_tangent[a];
      g.segment(block_offset[a], Ja.cols()).noalias() += Ja.transpose() * r;
      for (size_t b = a; b < jac_tangent.size(); ++b) {
        const Eigen::MatrixXd& Jb = jac_tangent[b];
        const Eigen::MatrixXd M = Ja.transpose() * Jb;
        H.block(block_offset[a], block_offset[b], M.rows(), M.cols()) += M;
        if (b != a) H.block(block_offset[b], block_offset[a], M.cols(), M.rows()) += M.transpose();
      }
    }
  }

  // Schur complement: H* = H_kk − H_km H_mm⁺ H_mk, g* = g_k − H_km H_mm⁺ g_m.
  const int keep_dim = dim - marg_dim;
  Eigen::MatrixXd H_star;
  Eigen::VectorXd g_star;
  if (!marginalization_detail::eliminateScalarsThenRest(
          H, g, marg_dim, marginalization_detail::scalarDims(order, num_marg_blocks, offset, ambient), &H_star,
          &g_star)) {
    marginalization_detail::eliminateDense(H, g, marg_dim, &H_star, &g_star);
  }

  // H* = Jᵀ J with J = √S Vᵀ (positive eigenvalues only), r₀ = √S⁻¹ Vᵀ g*, so that
  // ½|r₀ + J dx|² = ½ dxᵀ H* dx + g*ᵀ dx + const.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (H_star + H_star.transpose()));
  const Eigen::VectorXd vals = es.eigenvalues();
  const double eps = marginalization_detail::kPseudoInverseEps;
  int rank = 0;
  for (int k = 0; k < vals.size(); ++k) rank += vals(k) > eps ? 1 : 0;
  auto prior = std::make_shared<LinearizedPrior>();
  prior->J.resize(rank, keep_dim);
  prior->r0.resize(rank);
  int row = 0;
  for (int k = 0; k < vals.size(); ++k) {
    if (vals(k) <= eps) continue;
    const double s = std::sqrt(vals(k));
    prior->J.row(row) = s * es.eigenvectors().col(k).transpose();
    prior->r0(row) = es.eigenvectors().col(k).dot(g_star) / s;
    ++row;
  }
  int col = 0;
  for (size_t k = num_marg_blocks; k < order.size(); ++k) {
    double* b = const_cast<double*>(order[k]);
    const int a = ambient[order[k]];
    prior->blocks.push_back(b);
    prior->ambient_sizes.push_back(a);
    prior->tangent_offsets.push_back(col);
    prior->x0.emplace_back(b, b + a);
    col += marginalization_detail::tangentSizeOf(a);
  }
  return prior;
}

inline void projectOutOfPrior(LinearizedPrior* prior, const Eigen::MatrixXd& directions) {
  if (directions.rows() != prior->tangentSize()) {
    throw InputError("projectOutOfPrior: directions have " + std::to_string(directions.rows()) +
                     " rows, the prior's tangent space " + std::to_string(prior->tangentSize()));
  }
  if (directions.cols() == 0) return;
  // Orthonormal basis of the span (columns that are zero or dependent drop out).
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(directions);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(directions.rows(), qr.rank());
  prior->J -= (prior->J * Q) * Q.transpose();
}

inline MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const LinearizedPrior> prior)
    : prior_(std::move(prior)) {
  for (int a : prior_->ambient_sizes) mutable_parameter_block_sizes()->push_back(a);
  set_num_residuals(static_cast<int>(prior_->r0.size()));
}

inline bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  const LinearizedPrior& p = *prior_;
  const int n = p.tangentSize();
  Eigen::VectorXd dx(n);
  std::vector<Eigen::MatrixXd> dJ(p.blocks.size());
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    marginalization_detail::blockDifference(parameters[k], p.x0[k], p.ambient_sizes[k],
                                            dx.data() + p.tangent_offsets[k], jacobians != nullptr ? &dJ[k] : nullptr);
  }
  const int m = static_cast<int>(p.r0.size());
  Eigen::Map<Eigen::VectorXd>{residuals, m} = p.r0 + p.J * dx;
  if (jacobians == nullptr) return true;
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const int a = p.ambient_sizes[k];
    const int t = marginalization_detail::tangentSizeOf(a);
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[k], m, a);
    J.setZero();
    J.leftCols(t) = p.J.middleCols(p.tangent_offsets[k], t) * dJ[k];
  }
  return true;
}

}  // namespace rgbdvio
