// SO(3) on Eigen: exponential and logarithm maps, right Jacobians, skew matrices and the
// small-angle quaternion update used by the estimator. Rotation vectors are in radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace rgbdvio {

/// Below this angle (rad) the maps switch to their Taylor series: the closed forms divide by
/// θ² or θ³ and lose all precision near zero.
inline constexpr double kSmallAngle = 1e-5;

/// [v]×, so that skew(a) * b == a.cross(b).
template <typename Derived>
inline Eigen::Matrix<typename Derived::Scalar, 3, 3> skew(const Eigen::MatrixBase<Derived>& v) {
  using T = typename Derived::Scalar;
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -v(2), v(1),  //
      v(2), T(0), -v(0),   //
      -v(1), v(0), T(0);
  return m;
}

/// The vector of a skew-symmetric matrix (inverse of skew()).
inline Eigen::Vector3d unskew(const Eigen::Matrix3d& m) {
  return {m(2, 1), m(0, 2), m(1, 0)};
}

/// Exp: so(3) → SO(3) as a unit quaternion, exact for every angle.
inline Eigen::Quaterniond expQuaternion(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const double half = 0.5 * theta;
  // sin(θ/2)/θ → 1/2 − θ²/48 near zero.
  const double k = theta < kSmallAngle ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;
  return Eigen::Quaterniond(std::cos(half), k * phi.x(), k * phi.y(), k * phi.z());
}

/// Exp: so(3) → SO(3) (Rodrigues' formula).
inline Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta2 < kSmallAngle * kSmallAngle) {
    return Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
  }
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() + (std::sin(theta) / theta) * W + ((1.0 - std::cos(theta)) / theta2) * W * W;
}

/// Log: SO(3) → so(3) from a unit quaternion; the returned angle lies in [0, π].
inline Eigen::Vector3d logQuaternion(const Eigen::Quaterniond& q_in) {
  // q and −q are the same rotation; choose w ≥ 0 so that the angle is at most π.
  const Eigen::Quaterniond q = q_in.w() < 0.0 ? Eigen::Quaterniond(-q_in.coeffs()) : q_in;
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < kSmallAngle) {
    // θ = 2 atan2(s, w) ≈ 2 s / w (1 − s²/(3w²)).
    const double w = q.w();
    return (2.0 / w) * (1.0 - s * s / (3.0 * w * w)) * v;
  }
  // atan2 keeps full precision near θ = π where acos(w) would not.
  return (2.0 * std::atan2(s, q.w()) / s) * v;
}

/// Log: SO(3) → so(3) from a rotation matrix; accurate near 0 and near π.
inline Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  return logQuaternion(Eigen::Quaterniond(R).normalized());
}

/// Right Jacobian Jr(φ): Exp(φ + δ) ≈ Exp(φ) Exp(Jr(φ) δ).
inline Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta2 < kSmallAngle * kSmallAngle) {
    return Eigen::Matrix3d::Identity() - 0.5 * W + (1.0 / 6.0) * W * W;
  }
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() - ((1.0 - std::cos(theta)) / theta2) * W +
         ((theta - std::sin(theta)) / (theta2 * theta)) * W * W;
}

/// Inverse of the right Jacobian: Log(Exp(φ) Exp(δ)) ≈ φ + Jr⁻¹(φ) δ.
inline Eigen::Matrix3d rightJacobianInverseSO3(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta2 < kSmallAngle * kSmallAngle) {
    return Eigen::Matrix3d::Identity() + 0.5 * W + (1.0 / 12.0) * W * W;
  }
  const double theta = std::sqrt(theta2);
  const double coeff = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() + 0.5 * W + coeff * W * W;
}

/// Left Jacobian Jl(φ) = Jr(−φ): Exp(φ + δ) ≈ Exp(Jl(φ) δ) Exp(φ).
inline Eigen::Matrix3d leftJacobianSO3(const Eigen::Vector3d& phi) {
  return rightJacobianSO3(-phi);
}

/// The first-order quaternion of a small rotation, [1, θ/2] (not normalized), as the
/// optimizer's manifold plus uses it; use expQuaternion() where exactness matters.
template <typename Derived>
inline Eigen::Quaternion<typename Derived::Scalar> smallAngleQuaternion(const Eigen::MatrixBase<Derived>& theta) {
  using T = typename Derived::Scalar;
  const Eigen::Matrix<T, 3, 1> half = theta / T(2);
  return Eigen::Quaternion<T>(T(1), half.x(), half.y(), half.z());
}

/// The quaternion with w ≥ 0 and unit norm, so that comparisons and logs are well defined.
inline Eigen::Quaterniond canonicalQuaternion(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  return n.w() < 0.0 ? Eigen::Quaterniond(-n.coeffs()) : n;
}

/// Left and right quaternion-product matrices: (p ⊗ q).coeffs() in (w, x, y, z) order equals
/// quaternionLeft(p) * [q.w, q.vec] and quaternionRight(q) * [p.w, p.vec].
inline Eigen::Matrix4d quaternionLeft(const Eigen::Quaterniond& p) {
  Eigen::Matrix4d m;
  m(0, 0) = p.w();
  m.block<1, 3>(0, 1) = -p.vec().transpose();
  m.block<3, 1>(1, 0) = p.vec();
  m.block<3, 3>(1, 1) = p.w() * Eigen::Matrix3d::Identity() + skew(p.vec());
  return m;
}

inline Eigen::Matrix4d quaternionRight(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d m;
  m(0, 0) = q.w();
  m.block<1, 3>(0, 1) = -q.vec().transpose();
  m.block<3, 1>(1, 0) = q.vec();
  m.block<3, 3>(1, 1) = q.w() * Eigen::Matrix3d::Identity() - skew(q.vec());
  return m;
}

/// Geodesic distance between two rotations, in radians.
inline double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return logQuaternion(a.conjugate() * b).norm();
}

/// The angle ψ of the rotation about the z axis closest to R (Frobenius norm):
/// ψ = atan2(R₁₀ − R₀₁, R₀₀ + R₁₁), the heading part of R for every attitude. (The heading of
/// one body axis, atan2(x_y, x_x), is undefined when that axis is vertical, and near there it
/// turns small tilts into large yaw angles.)
inline double closestYawAngle(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0) - R(0, 1), R(0, 0) + R(1, 1)); }

}  // namespace rgbdvio
