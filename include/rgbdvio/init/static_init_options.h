// Options of the static start (init/static_init.h), apart from the algorithm so that the
// estimator's options do not compile it: its FromTwoVectors instantiates Eigen's SVD.
#pragma once

#include <rgbdvio/error.h>

#include <cmath>
#include <string>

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

// ---- definitions ------------------------------------------------------------------------

inline void StaticInitOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("StaticInitOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(window_s, "window_s");
  positive(max_gyro_std, "max_gyro_std");
  positive(max_accel_std, "max_accel_std");
  positive(g_norm, "g_norm");
  positive(max_image_translation_m, "max_image_translation_m");
  positive(gyro_bias_std_radps, "gyro_bias_std_radps");
  positive(max_accel_norm_error, "max_accel_norm_error");
}

}  // namespace rgbdvio
