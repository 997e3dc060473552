// Memory layout of the optimizer's parameter blocks, shared by the factors, the manifold and
// the estimator. Eigen-only: no Ceres here.
//
//   pose        7 doubles  [p_w_b (3), q_w_b (x, y, z, w: Eigen's coeffs order)], tangent 6
//               [δp, δθ] with the rotation perturbed on the right: R ← R Exp(δθ)
//   speed_bias  9 doubles  [v_w_b (3), b_a (3), b_g (3)]
//   inverse depth  1 double, the landmark's λ = 1/z in its anchor camera frame
//   time offset    1 double, t_d = IMU clock − camera clock at the same instant (t_imu = t_camera + t_d, VINS' `td`) (seconds)
//
// Factors report Jacobians with respect to the tangent space in the first 6 columns of the
// 7-column pose block (the 7th column zero); PoseManifold::PlusJacobian is [I₆; 0] to match.
// This keeps every factor's Jacobian in the δθ coordinates its derivation uses, with no 4×3
// quaternion chain rule.
#pragma once

#include <rgbdvio/imu/nav_state.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rgbdvio {

inline constexpr int kPoseSize = 7;
inline constexpr int kPoseTangentSize = 6;
inline constexpr int kSpeedBiasSize = 9;

using PoseBlock = Eigen::Matrix<double, kPoseSize, 1>;
using SpeedBiasBlock = Eigen::Matrix<double, kSpeedBiasSize, 1>;

inline Eigen::Map<const Eigen::Vector3d> posePosition(const double* pose) {
  return Eigen::Map<const Eigen::Vector3d>(pose);
}
inline Eigen::Map<const Eigen::Quaterniond> poseRotation(const double* pose) {
  return Eigen::Map<const Eigen::Quaterniond>(pose + 3);
}

inline void packPose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double* pose) {
  Eigen::Map<Eigen::Vector3d>{pose} = p;
  Eigen::Map<Eigen::Quaterniond>{pose + 3} = q.normalized();
}

inline void packState(const NavState& s, double* pose, double* speed_bias) {
  packPose(s.p_w_b, s.q_w_b, pose);
  Eigen::Map<Eigen::Matrix<double, 9, 1>> sb(speed_bias);
  sb << s.v_w_b, s.accel_bias, s.gyro_bias;
}

inline NavState unpackState(const double* pose, const double* speed_bias, int64_t t_ns = 0) {
  NavState s;
  s.t_ns = t_ns;
  s.p_w_b = posePosition(pose);
  s.q_w_b = Eigen::Quaterniond(poseRotation(pose)).normalized();
  s.v_w_b = Eigen::Map<const Eigen::Vector3d>(speed_bias);
  s.accel_bias = Eigen::Map<const Eigen::Vector3d>(speed_bias + 3);
  s.gyro_bias = Eigen::Map<const Eigen::Vector3d>(speed_bias + 6);
  return s;
}

}  // namespace rgbdvio
