// The equations of HybridPnP's translation step (the paper's eq. 1-3): the elimination of
// the unknown depth in frame j, the covariance of each depth point's residual and its whitening,
// the linear weighted least squares for t at a known rotation, and the residuals of the
// refinement as scalar-templated functors (for ceres::AutoDiffCostFunction; this header does not
// include Ceres). Eigen only; HybridPnP::solveTranslation (init/hybrid_pnp.h) runs them.
#pragma once

#include <rgbdvio/factors/depth_noise_model.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/init/observations.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rgbdvio::hpnp {

// Whitened residual of eq. 3 for one depth point: r = L⁻¹ M (R P_i + t), M = [1 0 −u_j; 0 1 −v_j],
// i.e. r = L⁻¹ (A t − b). L is the Cholesky factor of the residual covariance, fixed at the
// linear solution (see computeWhitening()).
struct DepthPointResidual {
  DepthPointResidual(const Eigen::Vector3d& P_i, const Eigen::Vector2d& xy_j, const Eigen::Matrix2d& W)
      : P_i_(P_i), xy_j_(xy_j), W_(W) {}

  template <typename T>
  bool operator()(const T* q_ji, const T* t_ji, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_ji);
    const Eigen::Matrix<T, 3, 1> P_j = q * P_i_.cast<T>() + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_ji);
    const T r0 = P_j.x() - T(xy_j_.x()) * P_j.z();
    const T r1 = P_j.y() - T(xy_j_.y()) * P_j.z();
    residual[0] = T(W_(0, 0)) * r0 + T(W_(0, 1)) * r1;
    residual[1] = T(W_(1, 0)) * r0 + T(W_(1, 1)) * r1;
    return true;
  }

  Eigen::Vector3d P_i_;
  Eigen::Vector2d xy_j_;
  Eigen::Matrix2d W_;  ///< L⁻¹
};

// Sampson distance of an essential inlier under E = [t]× R, over its σ (normalized units);
// scale-free in t, so these residuals constrain R and the direction of t only.
struct SampsonResidual {
  SampsonResidual(const Eigen::Vector2d& xy_i, const Eigen::Vector2d& xy_j, double inv_sigma)
      : x1_(xy_i.x(), xy_i.y(), 1.0), x2_(xy_j.x(), xy_j.y(), 1.0), inv_sigma_(inv_sigma) {}

  template <typename T>
  bool operator()(const T* q_ji, const T* t_ji, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_ji);
    const Eigen::Matrix<T, 3, 1> t = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_ji);
    const Eigen::Matrix<T, 3, 3> R = q.toRotationMatrix();
    Eigen::Matrix<T, 3, 3> tx;
    tx << T(0), -t(2), t(1), t(2), T(0), -t(0), -t(1), t(0), T(0);
    const Eigen::Matrix<T, 3, 3> E = tx * R;
    const Eigen::Matrix<T, 3, 1> Ex1 = E * x1_.cast<T>();
    const Eigen::Matrix<T, 3, 1> Etx2 = E.transpose() * x2_.cast<T>();
    const T e = x2_.cast<T>().dot(Ex1);
    const T den = Ex1(0) * Ex1(0) + Ex1(1) * Ex1(1) + Etx2(0) * Etx2(0) + Etx2(1) * Etx2(1) + T(1e-300);
    using std::sqrt;  // ceres::sqrt for Jets, by argument-dependent lookup
    residual[0] = T(inv_sigma_) * e / sqrt(den);
    return true;
  }

  Eigen::Vector3d x1_;
  Eigen::Vector3d x2_;
  double inv_sigma_;
};

inline Eigen::Matrix<double, 2, 3> eliminationMatrix(const Eigen::Vector2d& xy_j) {
  Eigen::Matrix<double, 2, 3> M;
  M << 1.0, 0.0, -xy_j.x(), 0.0, 1.0, -xy_j.y();
  return M;
}

// Σ_k = Z_j² σ_n² I + σ_z(Z_i)² g gᵀ + Z_i² σ_n² G Gᵀ with g = M R p̃_i (∂r/∂Z_i) and
// G = M R [e1 e2] (∂r/∂(u_i, v_i) / Z_i); Z_j² σ_n² is ∂r/∂(u_j, v_j) = −Z_j I.
// Returns L⁻¹ with L Lᵀ = Σ_k.
inline Eigen::Matrix2d computeWhitening(const TwoViewCorrespondence& c, const Eigen::Matrix3d& R,
                                        const Eigen::Vector3d& t, double sigma_n, double sigma_rot,
                                        const DepthNoiseModel& depth_noise) {
  const Eigen::Vector3d p_i(c.xy_i.x(), c.xy_i.y(), 1.0);
  const double Z_i = c.depth_i_m;
  const Eigen::Matrix<double, 2, 3> M = eliminationMatrix(c.xy_j);
  const double Z_j = std::max(1e-3, (R * (Z_i * p_i) + t).z());
  const Eigen::Vector2d g = M * R * p_i;
  const Eigen::Matrix2d G = M * R.leftCols<2>();
  const double sz = depth_noise.sigmaDepth(Z_i);
  // ∂r/∂δθ for R ← R Exp(δθ): −M R [P_i]×; the rotation is not exact, and its error moves far
  // points more than near ones.
  const Eigen::Matrix<double, 2, 3> Gr = -M * R * skew(Eigen::Vector3d(Z_i * p_i));
  const Eigen::Matrix2d S = Z_j * Z_j * sigma_n * sigma_n * Eigen::Matrix2d::Identity() + sz * sz * g * g.transpose() +
                            Z_i * Z_i * sigma_n * sigma_n * G * G.transpose() +
                            sigma_rot * sigma_rot * Gr * Gr.transpose();
  const Eigen::Matrix2d L = S.llt().matrixL();
  return L.inverse();
}

/// The linear, weighted least squares of eq. 3 over the correspondences `idx` (with depth in
/// frame i): Σ A_kᵀ W_k A_k t = Σ A_kᵀ W_k b_k, b_k = −A_k R P_i, with the weights W_k of
/// computeWhitening() at the translation `t_weights`. False (t untouched) when the system is
/// rank deficient (all depth points project to one pixel).
inline bool linearTranslation(const std::vector<TwoViewCorrespondence>& c, const std::vector<int>& idx,
                              const Eigen::Matrix3d& R, const Eigen::Vector3d t_weights, double sigma_n,
                              double sigma_rot, const DepthNoiseModel& depth_noise, Eigen::Vector3d* t) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (size_t m = 0; m < idx.size(); ++m) {
    const TwoViewCorrespondence& ck = c[idx[m]];
    const Eigen::Vector3d P_i = ck.depth_i_m * Eigen::Vector3d(ck.xy_i.x(), ck.xy_i.y(), 1.0);
    const Eigen::Matrix<double, 2, 3> A = eliminationMatrix(ck.xy_j);
    const Eigen::Vector2d b = -A * (R * P_i);  // [(u_j R3 − R1) P_i; (v_j R3 − R2) P_i]
    const Eigen::Matrix2d W = computeWhitening(ck, R, t_weights, sigma_n, sigma_rot, depth_noise);
    const Eigen::Matrix<double, 2, 3> WA = W * A;
    H += WA.transpose() * WA;
    g += WA.transpose() * (W * b);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(H);
  if (!(es.eigenvalues()(0) > 1e-12 * es.eigenvalues()(2))) return false;
  *t = H.ldlt().solve(g);
  return true;
}

/// The whitened residual L⁻¹ M (R P_i + t) of one depth point at the pose (R, t).
inline Eigen::Vector2d whitenedResidual(const TwoViewCorrespondence& ck, const Eigen::Matrix3d& R,
                                        const Eigen::Vector3d& t, double sigma_n, double sigma_rot,
                                        const DepthNoiseModel& depth_noise) {
  const Eigen::Vector3d P_i = ck.depth_i_m * Eigen::Vector3d(ck.xy_i.x(), ck.xy_i.y(), 1.0);
  return computeWhitening(ck, R, t, sigma_n, sigma_rot, depth_noise) * (eliminationMatrix(ck.xy_j) * (R * P_i + t));
}

}  // namespace rgbdvio::hpnp
