// Sensor calibration files: the VINS-style OpenCV YAML (VINS-Mono/Fusion/RGBD, DUI-VIO, the
// VCU-RVI Structure Core file) and EuRoC's per-sensor `sensor.yaml`.
#pragma once

#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/imu_noise.h>

#include <string>

namespace rgbdvio {

/// What an RGB-D depth stream promises: units on disk and the valid range.
struct DepthSensorParams {
  double depth_scale = 1000.0;  ///< uint16 units per metre (1000: mm; TUM: 5000)
  double min_depth_m = 0.3;     ///< closer readings are invalid
  double max_depth_m = 5.0;     ///< farther readings are invalid
  double near_depth_m = 3.0;    ///< the paper's near/far split for inverse depths
  void validate() const;
};

/// Everything the estimator needs to know about the sensor rig.
struct SensorCalibration {
  PinholeCamera camera;
  Transform T_b_c;  ///< camera → IMU body
  ImuNoise imu_noise;
  DepthSensorParams depth;
  double g_norm = 9.81;  ///< magnitude of gravity, m/s²
  double td_s = 0.0;     ///< time offset (VINS `td`): t_imu = t_camera + td_s, seconds
  /// Rolling-shutter readout time (VINS `rolling_shutter_tr`, with `rolling_shutter: 1`): row v
  /// is exposed t_r (v / height − 1/2) after the middle row. 0: a global shutter.
  double rolling_shutter_tr_s = 0.0;
  /// When the depth image is captured relative to the colour frame it is paired with
  /// (`depth_td`, seconds; negative: earlier).
  double depth_td_s = 0.0;
  /// Multiplies the accelerometer values of the dataset's files to give m/s²: 1, or −g for
  /// files in g units with inverted sign (`imu_accel_unit: inverted_g`, `imu_accel_g_unit`).
  double accel_scale = 1.0;
  std::string source;  ///< the file it was read from
};

/// Reads a VINS-style OpenCV YAML. Required: image_width, image_height,
/// projection_parameters {fx, fy, cx, cy}, extrinsicRotation (3×3) and extrinsicTranslation
/// (3×1) giving T_b_c, acc_n, gyr_n, acc_w, gyr_w (taken as continuous-time densities, as the
/// VINS family uses them). Optional with the defaults above: distortion_parameters,
/// depth_scale, min_depth_range, max_depth_range, valid_depth_range, g_norm, td,
/// rolling_shutter (0/1) with rolling_shutter_tr, depth_td,
/// imu_accel_unit ("m/s^2" or "inverted_g") with imu_accel_g_unit (default 9.8).
/// Throws ConfigError naming the file and the field on anything missing or malformed.
SensorCalibration loadVinsConfig(const std::string& path);

/// EuRoC `camN/sensor.yaml`: intrinsics, radial-tangential distortion, resolution and T_BS.
struct EurocCameraCalibration {
  PinholeCamera camera;
  Transform T_b_c;
  double rate_hz = 0.0;
};
EurocCameraCalibration loadEurocCameraYaml(const std::string& path);

/// EuRoC `imu0/sensor.yaml`: noise densities, random walks and rate.
struct EurocImuCalibration {
  ImuNoise noise;
  Transform T_b_s;
  double rate_hz = 0.0;
};
EurocImuCalibration loadEurocImuYaml(const std::string& path);

}  // namespace rgbdvio
