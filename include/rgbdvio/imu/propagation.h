// Propagation of a navigation state with raw IMU samples: the mid-point rule the estimator
// uses for its IMU-rate output and for dead reckoning across a loss. Header-only.
#pragma once

#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>

namespace rgbdvio {

/// `s` moved to time `t_ns`: the reading held over an interval whose next sample is unknown.
inline ImuSample heldSample(const ImuSample& s, int64_t t_ns) {
  ImuSample h = s;
  h.t_ns = t_ns;
  return h;
}

/// One mid-point step of `x` with its own biases from sample `a` to sample `b`, in a world
/// with gravity `g`. The step starts at the later of a's and x's times, so a state placed
/// between two samples moves only over the rest of the interval.
inline void propagateMidpoint(const ImuSample& a, const ImuSample& b, const Eigen::Vector3d& g, NavState* x) {
  const double dt = 1e-9 * static_cast<double>(b.t_ns - std::max(a.t_ns, x->t_ns));
  const Eigen::Vector3d w = 0.5 * (a.gyro + b.gyro) - x->gyro_bias;
  const Eigen::Quaterniond q1 = (x->q_w_b * expQuaternion(w * dt)).normalized();
  const Eigen::Vector3d acc = 0.5 * (x->q_w_b * (a.accel - x->accel_bias) + q1 * (b.accel - x->accel_bias)) + g;
  x->p_w_b += x->v_w_b * dt + 0.5 * acc * dt * dt;
  x->v_w_b += acc * dt;
  x->q_w_b = q1;
  x->t_ns = b.t_ns;
}

/// Seconds from the later of `from` and `x`'s time to `to`: the length of the step
/// propagateMidpoint(from, to, g, x) would take.
inline double midpointStepSeconds(const ImuSample& from, const ImuSample& to, const NavState& x) {
  return 1e-9 * static_cast<double>(to.t_ns - std::max(from.t_ns, x.t_ns));
}

}  // namespace rgbdvio
