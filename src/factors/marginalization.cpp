// The marginalizer's elimination (factors/marginalization.h). Compiled once here: the dense
// eigen and QR decompositions it needs are the heaviest code of the window, and every file that
// includes the header would otherwise compile them again.
#include <rgbdvio/factors/marginalization.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <map>

namespace rgbdvio {

namespace {

int tangentSizeOf(int ambient) {
  return ambient == kPoseSize ? kPoseTangentSize : ambient;
}

// x ⊟ x₀ for one block, and d(x ⊟ x₀)/dδ (tangent × tangent).
void blockDifference(const double* x, const std::vector<double>& x0, int ambient, double* dx, Eigen::MatrixXd* J) {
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
void applyLoss(const ceres::LossFunction* loss, Eigen::VectorXd* r, std::vector<Eigen::MatrixXd>* J_blocks) {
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

constexpr double kPseudoInverseEps = 1e-8;

// H_mm⁺ of the leading marg_dim block by its eigendecomposition (eigenvalues ≤ eps dropped).
Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& Hmm) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hmm + Hmm.transpose()));
  const Eigen::VectorXd inv_vals =
      (es.eigenvalues().array() > kPseudoInverseEps).select(es.eigenvalues().cwiseInverse(), 0.0);
  return es.eigenvectors() * inv_vals.asDiagonal() * es.eigenvectors().transpose();
}

// The Schur complement of the leading marg_dim block, with one dense pseudo-inverse.
void eliminateDense(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, int marg_dim, Eigen::MatrixXd* H_star,
                    Eigen::VectorXd* g_star) {
  const int keep_dim = static_cast<int>(H.rows()) - marg_dim;
  const Eigen::MatrixXd Hmm_inv = pseudoInverse(H.topLeftCorner(marg_dim, marg_dim));
  const Eigen::MatrixXd Hkm = H.bottomLeftCorner(keep_dim, marg_dim);
  *H_star = H.bottomRightCorner(keep_dim, keep_dim) - Hkm * Hmm_inv * Hkm.transpose();
  *g_star = g.tail(keep_dim) - Hkm * Hmm_inv * g.head(marg_dim);
}

// The dimensions of the marginalized blocks of tangent size 1 (the landmarks' inverse depths).
std::vector<int> scalarDims(const std::vector<const double*>& order, size_t num_marg_blocks,
                            const std::map<const double*, int>& offset, const std::map<const double*, int>& ambient) {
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
bool eliminateScalarsThenRest(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, int marg_dim,
                              const std::vector<int>& scalar_dims, Eigen::MatrixXd* H_star, Eigen::VectorXd* g_star) {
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

}  // namespace

std::shared_ptr<LinearizedPrior> Marginalizer::marginalize(const std::set<const double*>& marginalized,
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
    dim += tangentSizeOf(ambient[order[k]]);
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
      jac_tangent.emplace_back(jac[k].leftCols(tangentSizeOf(sizes[k])));
      block_offset.push_back(it->second);
    }
    applyLoss(res->loss, &r, &jac_tangent);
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
  if (!eliminateScalarsThenRest(H, g, marg_dim, scalarDims(order, num_marg_blocks, offset, ambient), &H_star,
                                &g_star)) {
    eliminateDense(H, g, marg_dim, &H_star, &g_star);
  }

  // H* = Jᵀ J with J = √S Vᵀ (positive eigenvalues only), r₀ = √S⁻¹ Vᵀ g*, so that
  // ½|r₀ + J dx|² = ½ dxᵀ H* dx + g*ᵀ dx + const.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (H_star + H_star.transpose()));
  const Eigen::VectorXd vals = es.eigenvalues();
  const double eps = kPseudoInverseEps;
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
    col += tangentSizeOf(a);
  }
  return prior;
}

void projectOutOfPrior(LinearizedPrior* prior, const Eigen::MatrixXd& directions) {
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

MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const LinearizedPrior> prior) : prior_(std::move(prior)) {
  for (int a : prior_->ambient_sizes) mutable_parameter_block_sizes()->push_back(a);
  set_num_residuals(static_cast<int>(prior_->r0.size()));
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const LinearizedPrior& p = *prior_;
  const int n = p.tangentSize();
  Eigen::VectorXd dx(n);
  std::vector<Eigen::MatrixXd> dJ(p.blocks.size());
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    blockDifference(parameters[k], p.x0[k], p.ambient_sizes[k], dx.data() + p.tangent_offsets[k],
                    jacobians != nullptr ? &dJ[k] : nullptr);
  }
  const int m = static_cast<int>(p.r0.size());
  Eigen::Map<Eigen::VectorXd>{residuals, m} = p.r0 + p.J * dx;
  if (jacobians == nullptr) return true;
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const int a = p.ambient_sizes[k];
    const int t = tangentSizeOf(a);
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[k], m, a);
    J.setZero();
    J.leftCols(t) = p.J.middleCols(p.tangent_offsets[k], t) * dJ[k];
  }
  return true;
}

}  // namespace rgbdvio
