// Umeyama alignment of two point sets (least-squares SE(3) or Sim(3)), used to bring an
// estimated trajectory into the ground-truth frame before measuring its error.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace rgbdvio {

/// x_gt = scale * R_gt_est * x_est + p_gt_est. scale is exactly 1 for an SE(3) alignment.
struct Similarity3 {
  Eigen::Matrix3d R_gt_est = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_gt_est = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d operator*(const Eigen::Vector3d& x_est) const { return scale * (R_gt_est * x_est) + p_gt_est; }
};

/// Umeyama (1991): minimizes Σ_i |x_gt_i − (s R x_est_i + p)|² over R ∈ SO(3), p, and s > 0
/// when with_scale (else s = 1). With the centred sets and Σ = (1/n) Σ_i y_gt_i y_est_iᵀ = U D Vᵀ,
/// R = U S Vᵀ with S = diag(1, 1, det(U)det(V)), s = tr(D S) / σ²_est, p = μ_gt − s R μ_est.
/// Throws InputError for sets of different size, fewer than 3 points, non-finite points, or
/// an estimate set with no spread (all points equal), where no alignment is defined.
/// The solution is unique when the points are not collinear (rank Σ ≥ 2).
Similarity3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& x_est, const std::vector<Eigen::Vector3d>& x_gt,
                             bool with_scale);

}  // namespace rgbdvio
