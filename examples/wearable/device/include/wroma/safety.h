// Safety gate between the estimator and the user (issue: never guide on a pose that cannot be
// trusted). Directional commands pause while the estimator is initializing, lost, IMU-only
// for longer than a short grace time, or its pose uncertainty is above a threshold; the user
// hears "tracking lost, scan slowly" instead.
#pragma once

#include <rgbdvio/estimator/estimator.h>

#include <cstdint>
#include <limits>
#include <string>

namespace wroma {

struct SafetyOptions {
  /// IMU-only propagation drifts within a second or two; tolerate short vision outages only.
  double imu_only_grace_s = 0.5;
  /// Above this pose standard deviation (metres) the pose is not trusted.
  double max_pose_sigma_m = 0.25;
  /// Frames of good tracking needed after a pause before guidance resumes (hysteresis).
  int resume_after_frames = 3;
  void validate() const;  ///< throws rgbdvio::ConfigError naming the field
};

enum class SafetyReason { ok, initializing, lost, imu_only, pose_uncertain };
const char* toString(SafetyReason reason);

struct SafetyState {
  bool guidance_allowed = false;
  SafetyReason reason = SafetyReason::initializing;
  bool changed = false;  ///< guidance_allowed differs from the previous update
  /// What to tell the user while paused ("tracking lost, scan slowly"); empty when allowed.
  std::string message;
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const SafetyOptions& options = {});
  /// One estimator result. `pose_sigma_m`: the pose's position standard deviation, or NaN
  /// when unknown (the estimator status alone then decides).
  SafetyState update(int64_t t_ns, rgbdvio::EstimatorStatus status,
                     double pose_sigma_m = std::numeric_limits<double>::quiet_NaN());
  const SafetyState& state() const { return state_; }

 private:
  SafetyOptions options_;
  SafetyState state_;
  int64_t imu_only_since_ns_ = -1;
  int good_frames_ = 0;
};

/// A position-uncertainty stand-in for estimators that report a status but no covariance
/// (rgbdvio::Estimator): σ returns to `sigma_ok_m` when tracking with vision and depth, grows
/// linearly at `growth_degraded_m_per_s` in monocular VIO and quadratically (an integrated
/// accelerometer error, σ = ½·a·t²) in IMU-only propagation; unknown (infinite) when
/// initializing or lost.
struct PoseUncertaintyOptions {
  double sigma_ok_m = 0.02;
  double growth_degraded_m_per_s = 0.02;
  double imu_only_accel_sigma_m_per_s2 = 0.1;
  void validate() const;
};

class PoseUncertaintyModel {
 public:
  explicit PoseUncertaintyModel(const PoseUncertaintyOptions& options = {});
  double update(int64_t t_ns, rgbdvio::EstimatorStatus status);
  double sigma() const { return sigma_; }

 private:
  PoseUncertaintyOptions options_;
  double sigma_ = std::numeric_limits<double>::infinity();
  int64_t last_t_ns_ = -1;
  int64_t imu_only_since_ns_ = -1;
  double sigma_at_imu_only_start_ = 0.0;
};

}  // namespace wroma
