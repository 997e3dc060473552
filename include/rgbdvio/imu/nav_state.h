// Navigation state of the IMU body: pose in W, velocity in W, and the IMU biases.
#pragma once

#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>

namespace rgbdvio {

/// Gravity in W for the design's convention (z up, gravity along −z).
inline Eigen::Vector3d gravityVector(double g_norm = 9.81) {
  return {0.0, 0.0, -g_norm};
}

struct NavState {
  int64_t t_ns = 0;
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_w_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();

  Transform T_w_b() const { return Transform(q_w_b, p_w_b); }
};

}  // namespace rgbdvio
