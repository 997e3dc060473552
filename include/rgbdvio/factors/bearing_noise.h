// The noise of a track's bearing when it grows with the image's speed: motion blur smears a
// feature along its motion, and the tracker's error grows along it while the error across
// stays (docs/estimator.md, "Real cameras"). Eigen only, header-only.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace rgbdvio {

/// Σ = σ² I + κ² (u̇_i u̇_iᵀ + u̇_j u̇_jᵀ): the covariance of an observation's bearing error, σ
/// in every direction and κ times the image velocity u̇ of each of its two sights (the anchor's
/// and the observing keyframe's) along that sight's motion. All in normalized-plane units (u̇ in
/// 1/s, κ in s).
inline Eigen::Matrix2d bearingCovariance(double sigma, double kappa_s, const Eigen::Vector2d& velocity_i,
                                         const Eigen::Vector2d& velocity_j) {
  return sigma * sigma * Eigen::Matrix2d::Identity() +
         kappa_s * kappa_s * (velocity_i * velocity_i.transpose() + velocity_j * velocity_j.transpose());
}

/// The eigenvectors u1 (the larger eigenvalue's), u2 of a sight pair's speed term
/// M = u̇_i u̇_iᵀ + u̇_j u̇_jᵀ, and M itself.
struct SpeedEigenbasis {
  Eigen::Matrix2d M;
  Eigen::Vector2d u1, u2;
};

inline SpeedEigenbasis speedEigenbasis(const Eigen::Vector2d& velocity_i, const Eigen::Vector2d& velocity_j) {
  SpeedEigenbasis b;
  b.M = velocity_i * velocity_i.transpose() + velocity_j * velocity_j.transpose();
  // The eigenvectors of a symmetric 2 × 2 in closed form: the angle 2θ = atan2(2b, a − c).
  const double theta = 0.5 * std::atan2(2.0 * b.M(0, 1), b.M(0, 0) - b.M(1, 1));
  b.u1 = Eigen::Vector2d(std::cos(theta), std::sin(theta));
  b.u2 = Eigen::Vector2d(-b.u1.y(), b.u1.x());
  return b;
}

/// The bearing noise in force: bearingCovariance of the measured σ (`model_sigma`) and κ, with
/// no direction's σ below `sigma`, the σ_τ in force (its configured floor included). Where the
/// model stays below that floor in every direction the noise is σ_τ alone, as without κ.
struct BearingNoise {
  double sigma = 0.0;        ///< σ_τ in force, normalized
  double model_sigma = 0.0;  ///< the model's σ across the motion, normalized
  double kappa_s = 0.0;      ///< 0: σ_τ alone

  /// Whether the model exceeds σ_τ in some direction for sights moving at u̇_i, u̇_j.
  bool grows(const Eigen::Vector2d& velocity_i, const Eigen::Vector2d& velocity_j) const {
    if (kappa_s <= 0.0) return false;
    const Eigen::Matrix2d M = velocity_i * velocity_i.transpose() + velocity_j * velocity_j.transpose();
    const double largest = 0.5 * (M.trace() + std::hypot(M(0, 0) - M(1, 1), 2.0 * M(0, 1)));
    return model_sigma * model_sigma + kappa_s * kappa_s * largest > sigma * sigma;
  }

  /// Σ^(-1/2), each eigenvalue of the model's Σ raised to σ_τ² where it is below.
  Eigen::Matrix2d sqrtInformation(const Eigen::Vector2d& velocity_i, const Eigen::Vector2d& velocity_j) const {
    const SpeedEigenbasis b = speedEigenbasis(velocity_i, velocity_j);
    const auto weight = [&](const Eigen::Vector2d& u) {
      return 1.0 / std::sqrt(std::max(sigma * sigma, model_sigma * model_sigma + kappa_s * kappa_s * u.dot(b.M * u)));
    };
    return weight(b.u1) * b.u1 * b.u1.transpose() + weight(b.u2) * b.u2 * b.u2.transpose();
  }
};

/// Σ^(-1/2) of bearingCovariance, the whitening the visual factors apply to their bearing rows.
inline Eigen::Matrix2d bearingSqrtInformation(double sigma, double kappa_s, const Eigen::Vector2d& velocity_i,
                                              const Eigen::Vector2d& velocity_j) {
  return BearingNoise{sigma, sigma, kappa_s}.sqrtInformation(velocity_i, velocity_j);
}

}  // namespace rgbdvio
