// Continuous-time IMU noise model (white noise densities, bias random walks) and its
// discrete-time equivalents for a sampling interval dt.
#pragma once

#include <rgbdvio/error.h>

#include <cmath>
#include <string>

namespace rgbdvio {

/// Densities of the continuous-time model (as Kalibr and the EuRoC `sensor.yaml` give them):
///   ω_m = ω + b_g + n_g,   ḃ_g = w_g,   n_g ~ N(0, σ_g² δ(t)),   w_g ~ N(0, σ_bg² δ(t))
/// and likewise for the accelerometer. Discrete time with interval dt:
///   std of one white-noise sample  σ_d = σ / √dt,
///   std of one bias step           σ_bd = σ_b √dt.
/// Defaults: the Bosch BMI055 of the Structure Core (datasheet BST-BMI055-DS000: gyro
/// 0.014 °/s/√Hz, accelerometer 150 µg/√Hz); the datasheet gives no bias instability
/// spectrum, so the random walks are typical MEMS values of that class (assumption).
struct ImuNoise {
  double gyro_noise_density = 2.44e-4;   ///< σ_g, rad/s/√Hz   (0.014 °/s/√Hz)
  double accel_noise_density = 1.47e-3;  ///< σ_a, m/s²/√Hz    (150 µg/√Hz)
  double gyro_random_walk = 2.0e-5;      ///< σ_bg, rad/s²/√Hz
  double accel_random_walk = 3.0e-4;     ///< σ_ba, m/s³/√Hz

  double gyroNoiseStd(double dt_s) const { return gyro_noise_density / std::sqrt(dt_s); }
  double accelNoiseStd(double dt_s) const { return accel_noise_density / std::sqrt(dt_s); }
  double gyroBiasStepStd(double dt_s) const { return gyro_random_walk * std::sqrt(dt_s); }
  double accelBiasStepStd(double dt_s) const { return accel_random_walk * std::sqrt(dt_s); }

  void validate() const {
    const auto check = [](double v, const char* name) {
      if (!std::isfinite(v) || v <= 0.0) {
        throw ConfigError(std::string("ImuNoise: ") + name + " must be finite and positive, got " + std::to_string(v));
      }
    };
    check(gyro_noise_density, "gyro_noise_density");
    check(accel_noise_density, "accel_noise_density");
    check(gyro_random_walk, "gyro_random_walk");
    check(accel_random_walk, "accel_random_walk");
  }
};

}  // namespace rgbdvio
