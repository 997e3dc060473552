// Static start: find a still segment in the IMU stream and initialize the attitude (gravity
// direction) and the gyroscope bias from it, with zero velocity.
#pragma once

#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/init/init_status.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace rgbdvio {

struct StaticInitOptions {
  double window_s = 1.0;        ///< length of the still segment required
  double max_gyro_std = 0.02;   ///< rad/s, per axis, within the window
  double max_accel_std = 0.08;  ///< m/s², per axis, within the window
  double g_norm = 9.81;
  double max_accel_norm_error = 0.5;  ///< | |mean accel| − g_norm |, m/s²
  /// The IMU cannot tell rest from motion at a constant velocity; the images can
  /// (init/image_stillness.h). The camera's translation fitted to the tracks over the still
  /// segment must stay below this, and the gyro bias is the raw gyro's turn beyond the images'.
  /// Read by the estimator (initializeStatic sees only the IMU).
  double max_image_translation_m = 0.01;
  double gyro_bias_std_radps = 0.01;  ///< the fit's prior: how far the raw gyro may be off, per axis
  void validate() const;
};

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

}  // namespace rgbdvio
