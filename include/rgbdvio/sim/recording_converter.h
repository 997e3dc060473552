// Real RGB-D recordings with motion capture (the TUM RGB-D layout) into the project's dataset
// format: the real colour and depth, undistorted with the camera's published model, and an IMU
// synthesized from a smoothing spline of the mocap trajectory, in a world whose gravity comes
// from the recording's own accelerometer.
#pragma once

#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/sim/gravity.h>
#include <rgbdvio/sim/imu_synthesizer.h>
#include <rgbdvio/sim/se3_spline.h>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace rgbdvio::sim {

/// The colour camera of a recording as its publisher calibrated it, and its depth's units.
struct RecordingCamera {
  std::string name;
  int width = 640;
  int height = 480;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  /// OpenCV's (k1, k2, p1, p2, k3) of the raw images.
  std::array<double, 5> distortion{};
  double depth_scale = 5000.0;  ///< uint16 units per metre
  double min_depth_m = 0.5;     ///< closer readings are dropped (Kinect v1: none below ~0.5 m)
  double max_depth_m = 5.0;
  /// The colour sensor's rolling-shutter readout (calibration.yaml's rolling_shutter_tr) and
  /// when the depth is captured relative to the colour (depth_td, negative: earlier).
  double rolling_shutter_tr_s = 0.0;
  double depth_td_s = 0.0;
  void validate() const;  ///< throws ConfigError naming the field
};

/// Names of the built-in cameras: tum_fr1, tum_fr2, tum_fr3 (the TUM RGB-D benchmark's
/// published colour calibrations of its three sensors). tum_fr1's readout of 30 ms is measured
/// here (docs/datasets.md, "Real recordings"); the others' are not, and are left at 0.
std::vector<std::string> recordingCameraNames();
/// Throws ConfigError naming the known presets for an unknown name.
RecordingCamera recordingCameraPreset(const std::string& name);
/// An OpenCV YAML with image_width, image_height, fx, fy, cx, cy, optional k1 k2 p1 p2 k3,
/// depth_scale, min_depth_m, max_depth_m, rolling_shutter_tr, depth_td (docs/datasets.md).
/// Throws ConfigError.
RecordingCamera loadRecordingCamera(const std::string& path);
/// The preset a TUM folder's name implies ("..._freiburg1_..." → tum_fr1), or "".
std::string presetForRecordingFolder(const std::string& dir);

struct RecordingConversionOptions {
  RecordingCamera camera;
  uint64_t seed = 1;  ///< seed of the IMU's noise and biases
  /// The synthesized IMU (rate, BMI055-class densities, initial bias spread, |g|).
  ImuSynthesisOptions imu;
  /// Largest |t_colour − t_depth| of a pair; a colour frame without one is a depth outage.
  double depth_association_s = 0.02;
  /// Candidate knot intervals of the mocap spline; chooseKnotInterval picks one.
  std::vector<double> knot_intervals_s = {0.01, 0.015, 0.02, 0.03, 0.05, 0.08};
  /// The capture's noise, which the spline fit whitens with.
  double mocap_position_sigma_m = 1e-3;
  double mocap_rotation_sigma_rad = 2e-3;
  /// Without accelerometer.txt: gravity in the mocap frame (the TUM mocap's z is up).
  Eigen::Vector3d gravity_dir_mocap = Eigen::Vector3d(0.0, 0.0, -1.0);
  /// Use gravity_dir_mocap even when the recording has an accelerometer.
  bool gravity_given = false;
  /// The IMU starts this long before the first colour frame (where the mocap reaches).
  double imu_lead_s = 1.0;
  /// Convert only the first S seconds of colour frames (0: all).
  double duration_s = 0.0;
  int png_compression = 1;
  void validate() const;  ///< throws ConfigError naming the field
};

/// What the converter found and estimated; metadata.yaml holds all of it.
struct RecordingConversionReport {
  size_t colour_frames_listed = 0;
  size_t depth_frames_listed = 0;
  size_t frames_written = 0;
  size_t frames_outside_ground_truth = 0;  ///< colour frames the mocap does not cover (dropped)
  size_t frames_without_depth = 0;         ///< written without a depth partner (depth outages)
  size_t imu_samples = 0;
  /// Median of t_depth − t_colour over the pairs (stamps as recorded).
  double median_depth_stamp_offset_s = 0.0;
  /// σ of the colour stamps' jitter, from their second differences.
  double colour_stamp_jitter_rms_s = 0.0;
  double colour_frame_period_s = 0.0;
  KnotIntervalChoice knots;
  Se3SplineFitReport spline_fit;
  bool gravity_from_accelerometer = false;
  AccelerometerGravityFit gravity_fit;  ///< when gravity_from_accelerometer
  /// The accelerometer's stamps are this late: t_true = t_stamp + offset (fitted with gravity).
  double accelerometer_time_offset_s = 0.0;
  Eigen::Vector3d gravity_dir_mocap = Eigen::Vector3d::Zero();  ///< unit
  PinholeCamera undistorted_camera;                             ///< the camera of the written images
};

/// Converts the TUM-layout recording in `dir` (rgb.txt, depth.txt, groundtruth.txt, optional
/// accelerometer.txt) into `out_dir`: cam0/, depth0/ (paired to colour, written under the
/// colour stamp), imu0/data.csv (synthesized), groundtruth.tum (the mocap's own samples of
/// the camera, in the gravity-aligned W), state_groundtruth_estimate0/data.csv (the spline's
/// state with the synthesized biases at the IMU rate), calibration.yaml (the undistorted
/// camera, T_b_c = identity: the synthesized IMU sits in the colour camera's optical frame)
/// and metadata.yaml. Progress on `progress` (nullptr: none). Throws DataError for missing or
/// malformed files, ConfigError for bad options.
RecordingConversionReport convertTumRecording(const std::string& dir, const std::string& out_dir,
                                              const RecordingConversionOptions& options,
                                              std::ostream* progress = nullptr);

}  // namespace rgbdvio::sim
