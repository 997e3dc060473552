// Rigid-body transform T_a_b = (R_a_b, p_a_b), mapping coordinates in frame b to frame a:
// x_a = R_a_b x_b + p_a_b. Rotation stored as a unit Hamilton quaternion.
#pragma once

#include <rgbdvio/geometry/so3.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rgbdvio {

class Transform {
 public:
  Transform() : q_(Eigen::Quaterniond::Identity()), p_(Eigen::Vector3d::Zero()) {}
  Transform(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) : q_(q.normalized()), p_(p) {}
  Transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) : q_(Eigen::Quaterniond(R).normalized()), p_(p) {}
  /// From a homogeneous 4×4 matrix; its rotation block is re-orthonormalized.
  explicit Transform(const Eigen::Matrix4d& T)
      : Transform(Eigen::Matrix3d(T.block<3, 3>(0, 0)), Eigen::Vector3d(T.block<3, 1>(0, 3))) {}

  static Transform identity() { return Transform(); }

  const Eigen::Quaterniond& rotation() const { return q_; }
  Eigen::Matrix3d rotationMatrix() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return p_; }
  Eigen::Vector3d& translation() { return p_; }
  void setRotation(const Eigen::Quaterniond& q) { q_ = q.normalized(); }

  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.block<3, 3>(0, 0) = rotationMatrix();
    T.block<3, 1>(0, 3) = p_;
    return T;
  }

  /// T_b_a from T_a_b.
  Transform inverse() const {
    const Eigen::Quaterniond qi = q_.conjugate();
    return Transform(qi, -(qi * p_));
  }

  /// Composition: T_a_b * T_b_c = T_a_c.
  Transform operator*(const Transform& o) const { return Transform(q_ * o.q_, q_ * o.p_ + p_); }

  /// Maps a point: T_a_b * x_b = x_a.
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return q_ * x + p_; }

  bool isApprox(const Transform& o, double tol = 1e-9) const {
    return rotationAngle(q_, o.q_) <= tol && (p_ - o.p_).norm() <= tol;
  }

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d p_;
};

/// Interpolation between two poses at s ∈ [0, 1] on SO(3) × R³: slerp of the rotation and a
/// straight line for the position (how trajectories sampled in time are interpolated).
inline Transform interpolate(const Transform& a, const Transform& b, double s) {
  const Eigen::Quaterniond dq = a.rotation().conjugate() * b.rotation();
  const Eigen::Quaterniond q = a.rotation() * expQuaternion(s * logQuaternion(dq));
  return Transform(q, (1.0 - s) * a.translation() + s * b.translation());
}

/// V(φ), the left Jacobian of SO(3), which maps the translational part of a twist through
/// the SE(3) exponential.
inline Eigen::Matrix3d se3V(const Eigen::Vector3d& phi) {
  return leftJacobianSO3(phi);
}

/// Exp: se(3) → SE(3) with the twist ordered (ρ, φ): translation part first.
inline Transform expSE3(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  return Transform(expQuaternion(phi), se3V(phi) * rho);
}

/// Log: SE(3) → se(3), the inverse of expSE3().
inline Eigen::Matrix<double, 6, 1> logSE3(const Transform& T) {
  const Eigen::Vector3d phi = logQuaternion(T.rotation());
  Eigen::Matrix<double, 6, 1> xi;
  xi.head<3>() = se3V(phi).inverse() * T.translation();
  xi.tail<3>() = phi;
  return xi;
}

}  // namespace rgbdvio
