// Two-view geometry of the relative pose solvers (HybridPnP): the spread of the image points,
// the pure-rotation test and the depths of a midpoint triangulation. Eigen only.
#pragma once

#include <rgbdvio/init/observations.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace rgbdvio::init_detail {

/// Smallest over largest singular value of the centred 2-D points: 0 when they are collinear.
inline double spreadRatio(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 3) return 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (const auto& p : points) S += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  const double lmax = es.eigenvalues()(1);
  if (lmax <= 0.0) return 0.0;
  return std::sqrt(std::max(0.0, es.eigenvalues()(0)) / lmax);
}

/// The rotation that best maps the bearings of frame i onto those of frame j (orthogonal
/// Procrustes over the flagged correspondences) and the median angle left after it, in rad.
/// A median near zero means the two views differ by a pure rotation.
inline double pureRotationResidual(const std::vector<TwoViewCorrespondence>& c, const std::vector<uint8_t>& use,
                                   Eigen::Matrix3d* R_out = nullptr) {
  // R = argmin Σ |b_j − R b_i|² = U diag(1, 1, det(UVᵀ)) Vᵀ with H = Σ b_j b_iᵀ = U S Vᵀ.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  int n = 0;
  for (size_t k = 0; k < c.size(); ++k) {
    if (!use[k]) continue;
    const Eigen::Vector3d bi = Eigen::Vector3d(c[k].xy_i.x(), c[k].xy_i.y(), 1.0).normalized();
    const Eigen::Vector3d bj = Eigen::Vector3d(c[k].xy_j.x(), c[k].xy_j.y(), 1.0).normalized();
    H += bj * bi.transpose();
    ++n;
  }
  if (n < 2) return 0.0;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  std::vector<double> angles;
  angles.reserve(n);
  for (size_t k = 0; k < c.size(); ++k) {
    if (!use[k]) continue;
    const Eigen::Vector3d bi = Eigen::Vector3d(c[k].xy_i.x(), c[k].xy_i.y(), 1.0).normalized();
    const Eigen::Vector3d bj = Eigen::Vector3d(c[k].xy_j.x(), c[k].xy_j.y(), 1.0).normalized();
    angles.push_back(std::atan2((R * bi).cross(bj).norm(), (R * bi).dot(bj)));
  }
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  if (R_out != nullptr) *R_out = R;
  return angles[angles.size() / 2];
}

/// Depths (Z_i, Z_j) of the midpoint triangulation of a correspondence for pose (R, t).
inline Eigen::Vector2d triangulateDepths(const Eigen::Matrix3d& R_ji, const Eigen::Vector3d& t_ji,
                                         const Eigen::Vector2d& xy_i, const Eigen::Vector2d& xy_j) {
  // Z_j p_j = Z_i R p_i + t  →  [R p_i, −p_j] [Z_i; Z_j] = −t in least squares.
  Eigen::Matrix<double, 3, 2> M;
  M.col(0) = R_ji * Eigen::Vector3d(xy_i.x(), xy_i.y(), 1.0);
  M.col(1) = -Eigen::Vector3d(xy_j.x(), xy_j.y(), 1.0);
  const Eigen::Matrix2d N = M.transpose() * M;
  if (std::abs(N.determinant()) < 1e-18) return Eigen::Vector2d::Zero();
  return N.ldlt().solve(-M.transpose() * t_ji);
}

}  // namespace rgbdvio::init_detail
