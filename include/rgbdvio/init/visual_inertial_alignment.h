// Visual-inertial alignment (paper V.A, after VINS-Mono/VINS-RGBD): gyroscope bias from the SfM
// rotations, velocities and gravity by linear least squares with the metric scale of the depth
// (scale estimated only as a health check), gravity refined on the sphere |g| = g_norm, and the
// keyframe states in a gravity-aligned world frame.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/init/init_status.h>

#include <Eigen/Core>

#include <cmath>
#include <string>
#include <vector>

namespace rgbdvio {

struct VisualInertialAlignmentOptions {
  double g_norm = 9.81;
  int gyro_bias_iterations = 2;  ///< solve, repropagate, solve again (first order each time)
  double max_gyro_bias = 0.2;    ///< rad/s; larger means the rotations do not match the gyro
  /// RMS over the intervals of |Log(ΔR̃(b_g)ᵀ R_bkᵀ R_bk+1)| after the bias, in degrees: the
  /// visual rotations must agree with the gyroscope.
  double max_rotation_residual_deg = 1.0;
  double max_gravity_norm_error = 1.0;  ///< m/s², of the free (unconstrained) gravity estimate
  /// |s − 1| of the free scale estimate. The check fails only when s is also more than
  /// three of its standard deviations from 1: with depth the scale is known, and the check is
  /// of the IMU's consistency with it, which a window of little acceleration (a camera turning
  /// in place) cannot test; its free scale is then noise, not a failure.
  double max_scale_error = 0.1;
  /// The scale check solves for a correction of the extrinsic's translation too: a lever arm
  /// a few centimetres off (a real rig's hand-eye calibration) makes a turning camera's free
  /// scale collapse towards 0 while the depth's scale is right.
  bool free_lever_arm_in_check = true;
  /// The scale check needs the camera to move: below this mean translation between keyframes
  /// (m) the structure's translations are mostly their own noise, and the least-squares scale
  /// of noisy regressors is pulled towards 0 however right the depth's scale is (a camera
  /// turning in place). The check is then skipped.
  double min_scale_check_translation_m = 0.02;
  /// The calibration's uncertainty the scale check allows for, 1σ: the camera–IMU rotation
  /// (degrees, about each axis) and the camera–IMU time offset (s). Over keyframes a few tenths
  /// of a second apart the preintegrated Δp holds ½ g T² (0.2–1.2 m), so a rotation error ε of
  /// the extrinsic turns it by ε·½ g T² (4–20 mm at 1°), the size of the camera's motion between
  /// keyframes; a time offset δ moves each camera pose along its velocity and turns it by ω δ.
  /// Both bias the free scale, not its noise (exact data, keyframes 0.4 s apart: 10 ms moves s
  /// by 0.028, 1° by 0.070; VisualInertialAlignment.ScaleCheckAllowsForTheCalibrationsRotation-
  /// AndTimeOffset). Their effect on s, first order through the check's own least squares, is
  /// added in quadrature to its noise standard deviation; 0 and 0 test against the noise alone.
  double scale_check_rotation_std_deg = 1.0;
  double scale_check_time_offset_std_s = 0.01;
  int gravity_refine_iterations = 4;  ///< tangent-space iterations on the sphere
  /// Largest standard deviation of the refined gravity's direction (the larger axis of its
  /// two-dimensional covariance, least squares scaled by the residual's variance per degree of
  /// freedom), degrees; above it the window does not observe gravity and the alignment fails
  /// with gravity_not_observable. A short window whose positions are noisy (a camera turning
  /// in place, keyframes 40 ms apart, the structure's positions a few millimetres off) fits a
  /// gravity tens of degrees off with a small residual; the window that follows a few
  /// keyframes later observes it to a fraction of a degree. A tilt error δ reads as an
  /// acceleration error g·δ: 2° is 0.34 m/s², four times the largest bias of a BMI055-class
  /// accelerometer, which the window can then no longer tell from its bias.
  double max_gravity_tilt_std_deg = 2.0;
  /// RMS of the position/velocity equations after the refinement (m and m/s alike).
  double max_residual_rms = 0.05;
  void validate() const;
};

struct VisualInertialAlignmentResult {
  bool ok = false;
  InitFailure failure = InitFailure::none;
  std::string message;

  /// Per keyframe, in W (z up, gravity −z; the first body frame has zero yaw and sits at the origin).
  std::vector<NavState> states;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_c0 = Eigen::Vector3d::Zero();  ///< refined gravity in camera-0 coordinates
  Transform T_w_c0;                                      ///< maps the SfM frame (camera 0) into W
  double free_scale = 0.0;                               ///< scale estimated freely (health check; the state uses 1)
  double free_gravity_norm = 0.0;                        ///< |g| estimated freely
  double free_scale_std = 0.0;  ///< standard deviation of free_scale (least squares, residual-scaled)
  /// Standard deviation of free_scale that the calibration's uncertainty adds
  /// (scale_check_rotation_std_deg, scale_check_time_offset_std_s), first order.
  double free_scale_calibration_std = 0.0;
  double residual_rms = 0.0;
  double rotation_residual_deg = 0.0;  ///< RMS after the gyro bias
  /// Standard deviation of the refined gravity's direction (see max_gravity_tilt_std_deg), deg.
  double gravity_tilt_std_deg = 0.0;
};

/// Aligns keyframe camera poses T_c0_c[k] (metric, from the SfM) with the IMU.
/// `preintegrations[k]` spans keyframe k to k+1 (size = poses − 1); they are repropagated in
/// place with the estimated gyro bias. `t_ns[k]` (optional, may be empty) stamps the states.
/// Throws InputError on inconsistent sizes.
VisualInertialAlignmentResult alignVisualInertial(const std::vector<Transform>& T_c0_c,
                                                  std::vector<Preintegration>& preintegrations, const Transform& T_b_c,
                                                  const std::vector<int64_t>& t_ns = {},
                                                  const VisualInertialAlignmentOptions& options = {});

/// Step 1 alone: the gyro bias that makes the preintegrated rotations match the visual ones,
/// min Σ |Log(ΔR̃(b_g)ᵀ R_bkᵀ R_bk+1)|², by Gauss-Newton with dR_dBg (then repropagation).
Eigen::Vector3d estimateGyroBias(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                 std::vector<Preintegration>& preintegrations, int iterations);

/// R_w_c0 with R_w_c0 g_c0 ∥ −z and zero yaw for R_w_c0 R_c0_b0 (the first body frame's heading).
Eigen::Matrix3d gravityAlignedRotation(const Eigen::Vector3d& g_c0, const Eigen::Matrix3d& R_c0_b0);

// ---- inline definitions -----------------------------------------------------------------

inline void VisualInertialAlignmentOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("VisualInertialAlignmentOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(g_norm, "g_norm");
  positive(max_gyro_bias, "max_gyro_bias");
  positive(max_gravity_norm_error, "max_gravity_norm_error");
  positive(max_scale_error, "max_scale_error");
  if (!(scale_check_rotation_std_deg >= 0.0) || !std::isfinite(scale_check_rotation_std_deg)) {
    throw ConfigError("VisualInertialAlignmentOptions: scale_check_rotation_std_deg must be finite and >= 0, got " +
                      std::to_string(scale_check_rotation_std_deg));
  }
  if (!(scale_check_time_offset_std_s >= 0.0) || !std::isfinite(scale_check_time_offset_std_s)) {
    throw ConfigError("VisualInertialAlignmentOptions: scale_check_time_offset_std_s must be finite and >= 0, got " +
                      std::to_string(scale_check_time_offset_std_s));
  }
  if (!(min_scale_check_translation_m >= 0.0) || !std::isfinite(min_scale_check_translation_m)) {
    throw ConfigError("VisualInertialAlignmentOptions: min_scale_check_translation_m must be finite and >= 0, got " +
                      std::to_string(min_scale_check_translation_m));
  }
  positive(max_residual_rms, "max_residual_rms");
  positive(max_gravity_tilt_std_deg, "max_gravity_tilt_std_deg");
  positive(max_rotation_residual_deg, "max_rotation_residual_deg");
  if (gyro_bias_iterations < 1) throw ConfigError("VisualInertialAlignmentOptions: gyro_bias_iterations must be >= 1");
  if (gravity_refine_iterations < 1) {
    throw ConfigError("VisualInertialAlignmentOptions: gravity_refine_iterations must be >= 1");
  }
}

}  // namespace rgbdvio
