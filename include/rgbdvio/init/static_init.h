// Static start: find a still segment in the IMU stream and initialize the attitude (gravity
// direction) and the gyroscope bias from it, with zero velocity.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/init/init_status.h>
#include <rgbdvio/init/static_init_options.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace rgbdvio {

struct StaticInitResult {
  bool ok = false;
  InitFailure failure = InitFailure::none;
  std::string message;
  int64_t start_ns = 0;  ///< the still segment found (the latest one)
  int64_t end_ns = 0;
  /// State at end_ns in W: attitude from the mean specific force (zero yaw), v = 0, p = 0,
  /// gyro bias = mean rate; the accelerometer bias cannot be told from tilt here and stays 0.
  NavState state;
  Eigen::Vector3d mean_accel = Eigen::Vector3d::Zero();
};

/// Searches `samples` (time order) for the latest window of `window_s` that is still.
StaticInitResult initializeStatic(const std::vector<ImuSample>& samples, const StaticInitOptions& options = {});

// ---- definitions ------------------------------------------------------------------------

inline StaticInitResult initializeStatic(const std::vector<ImuSample>& samples, const StaticInitOptions& o) {
  o.validate();
  StaticInitResult res;
  res.failure = InitFailure::not_static;
  if (samples.size() < 2) {
    res.message = "fewer than 2 IMU samples";
    return res;
  }
  for (size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].t_ns <= samples[k - 1].t_ns) {
      res.failure = InitFailure::invalid_input;
      res.message = "IMU sample " + std::to_string(k) + " is not after the previous one";
      return res;
    }
  }
  const int64_t window_ns = static_cast<int64_t>(o.window_s * 1e9);
  double best_gyro_std = INFINITY;
  double best_accel_std = INFINITY;
  // Windows ending at each sample, latest first; the first still one wins.
  size_t begin = samples.size() - 1;
  for (size_t end = samples.size(); end-- > 0;) {
    while (begin > 0 && samples[end].t_ns - samples[begin].t_ns < window_ns) --begin;
    if (samples[end].t_ns - samples[begin].t_ns < window_ns) break;  // not enough data before `end`
    if (begin > end) begin = end;
    Eigen::Vector3d mg = Eigen::Vector3d::Zero(), ma = Eigen::Vector3d::Zero();
    Eigen::Vector3d sg = Eigen::Vector3d::Zero(), sa = Eigen::Vector3d::Zero();
    const double n = static_cast<double>(end - begin + 1);
    for (size_t k = begin; k <= end; ++k) {
      mg += samples[k].gyro;
      ma += samples[k].accel;
    }
    mg /= n;
    ma /= n;
    for (size_t k = begin; k <= end; ++k) {
      sg += (samples[k].gyro - mg).cwiseAbs2();
      sa += (samples[k].accel - ma).cwiseAbs2();
    }
    const double gyro_std = std::sqrt(sg.maxCoeff() / n);
    const double accel_std = std::sqrt(sa.maxCoeff() / n);
    best_gyro_std = std::min(best_gyro_std, gyro_std);
    best_accel_std = std::min(best_accel_std, accel_std);
    if (gyro_std > o.max_gyro_std || accel_std > o.max_accel_std) {
      if (begin == 0) break;
      continue;
    }
    if (std::abs(ma.norm() - o.g_norm) > o.max_accel_norm_error) {
      res.message = "still segment found but |mean accel| = " + std::to_string(ma.norm()) + " m/s², expected " +
                    std::to_string(o.g_norm);
      return res;
    }
    // Still: the specific force is R_b_w (0, 0, g), so R_w_b maps its direction to +z; yaw 0.
    // A hand at rest still sways by a degree or so over the window: each sample is rotated into
    // the body frame at `end` with the gyro (bias removed) before averaging, so the attitude is
    // that of the state's time rather than the window's mean attitude.
    Eigen::Vector3d ma_end = samples[end].accel;
    Eigen::Matrix3d R_end_k = Eigen::Matrix3d::Identity();
    for (size_t k = end; k-- > begin;) {
      const double dt = 1e-9 * static_cast<double>(samples[k + 1].t_ns - samples[k].t_ns);
      const Eigen::Vector3d w = 0.5 * (samples[k].gyro + samples[k + 1].gyro) - mg;
      R_end_k = R_end_k * expSO3(w * dt).transpose();
      ma_end += R_end_k * samples[k].accel;
    }
    ma_end /= n;
    const Eigen::Matrix3d R1 =
        Eigen::Quaterniond::FromTwoVectors(ma_end.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const double yaw = std::atan2(R1(1, 0), R1(0, 0));
    const Eigen::Matrix3d R_w_b = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R1;
    res.ok = true;
    res.failure = InitFailure::none;
    res.message = "ok";
    res.start_ns = samples[begin].t_ns;
    res.end_ns = samples[end].t_ns;
    res.mean_accel = ma;
    res.state.t_ns = samples[end].t_ns;
    res.state.q_w_b = Eigen::Quaterniond(R_w_b).normalized();
    res.state.gyro_bias = mg;
    return res;
  }
  res.message = "no still window of " + std::to_string(o.window_s) + " s: lowest gyro std " +
                std::to_string(best_gyro_std) + " rad/s (max " + std::to_string(o.max_gyro_std) +
                "), lowest accel std " + std::to_string(best_accel_std) + " m/s² (max " +
                std::to_string(o.max_accel_std) + ")";
  return res;
}

}  // namespace rgbdvio
