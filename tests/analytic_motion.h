// A smooth analytic body motion whose IMU readings are exact: shared by the tests that need a
// noise-free IMU along a known trajectory (test_init.cpp, the window classes' tests).
#pragma once

#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/nav_state.h>

#include <Eigen/Core>

#include <cmath>

namespace rgbdvio::test {

/// p(t) sinusoidal, R_w_b(t) = R0 Exp(φ(t)) with sinusoidal φ: ω_b = Jr(φ) φ̇ and
/// f_b = R_w_bᵀ (p̈ − g) are exact.
struct AnalyticMotion {
  double amplitude = 1.0;  ///< scales the translation (0 = pure rotation about a fixed point)
  Eigen::Matrix3d R0 = expSO3(Eigen::Vector3d(0.1, -0.05, 0.7));

  Eigen::Vector3d phi(double t) const {
    return {0.15 * std::sin(1.2 * t), 0.2 * std::sin(0.9 * t + 0.5), 0.25 * std::sin(0.7 * t)};
  }
  Eigen::Vector3d phiDot(double t) const {
    return {0.18 * std::cos(1.2 * t), 0.18 * std::cos(0.9 * t + 0.5), 0.175 * std::cos(0.7 * t)};
  }
  Eigen::Matrix3d R(double t) const { return R0 * expSO3(phi(t)); }
  Eigen::Vector3d p(double t) const {
    return amplitude *
           Eigen::Vector3d(0.5 * std::sin(1.0 * t), 0.3 * std::sin(1.4 * t + 0.3), 0.15 * std::sin(0.9 * t + 1.0));
  }
  Eigen::Vector3d v(double t) const {
    return amplitude *
           Eigen::Vector3d(0.5 * std::cos(t), 0.42 * std::cos(1.4 * t + 0.3), 0.135 * std::cos(0.9 * t + 1.0));
  }
  Eigen::Vector3d a(double t) const {
    return amplitude *
           Eigen::Vector3d(-0.5 * std::sin(t), -0.588 * std::sin(1.4 * t + 0.3), -0.1215 * std::sin(0.9 * t + 1.0));
  }
  Eigen::Vector3d omegaBody(double t) const { return rightJacobianSO3(phi(t)) * phiDot(t); }
  Eigen::Vector3d accelBody(double t) const { return R(t).transpose() * (a(t) - gravityVector()); }
};

}  // namespace rgbdvio::test
