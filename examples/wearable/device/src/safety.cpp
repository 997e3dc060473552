#include <wroma/safety.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>

namespace wroma {

using rgbdvio::EstimatorStatus;

const char* toString(SafetyReason r) {
  switch (r) {
    case SafetyReason::ok:
      return "ok";
    case SafetyReason::initializing:
      return "initializing";
    case SafetyReason::lost:
      return "lost";
    case SafetyReason::imu_only:
      return "imu_only";
    case SafetyReason::pose_uncertain:
      return "pose_uncertain";
  }
  return "?";
}

void SafetyOptions::validate() const {
  if (!(imu_only_grace_s >= 0.0) || !std::isfinite(imu_only_grace_s)) {
    throw rgbdvio::ConfigError("SafetyOptions.imu_only_grace_s: expected a finite value >= 0");
  }
  if (!(max_pose_sigma_m > 0.0)) throw rgbdvio::ConfigError("SafetyOptions.max_pose_sigma_m: expected > 0");
  if (resume_after_frames < 1) throw rgbdvio::ConfigError("SafetyOptions.resume_after_frames: expected >= 1");
}

SafetyMonitor::SafetyMonitor(const SafetyOptions& options) : options_(options) {
  options_.validate();
  state_.message = "starting, move the device slowly";
}

SafetyState SafetyMonitor::update(int64_t t_ns, EstimatorStatus status, double pose_sigma_m) {
  SafetyReason reason = SafetyReason::ok;
  if (status == EstimatorStatus::imu_only) {
    if (imu_only_since_ns_ < 0) imu_only_since_ns_ = t_ns;
  } else {
    imu_only_since_ns_ = -1;
  }
  if (status == EstimatorStatus::initializing) {
    reason = SafetyReason::initializing;
  } else if (status == EstimatorStatus::lost) {
    reason = SafetyReason::lost;
  } else if (status == EstimatorStatus::imu_only && (t_ns - imu_only_since_ns_) * 1e-9 > options_.imu_only_grace_s) {
    reason = SafetyReason::imu_only;
  } else if (std::isfinite(pose_sigma_m) ? pose_sigma_m > options_.max_pose_sigma_m : std::isinf(pose_sigma_m)) {
    reason = SafetyReason::pose_uncertain;
  }

  const bool was_allowed = state_.guidance_allowed;
  bool allowed;
  if (reason != SafetyReason::ok) {
    good_frames_ = 0;
    allowed = false;
  } else {
    ++good_frames_;
    // Resume only after a few good frames so one lucky frame does not restart guidance.
    allowed = was_allowed || good_frames_ >= options_.resume_after_frames;
  }
  state_.guidance_allowed = allowed;
  state_.reason = allowed ? SafetyReason::ok : (reason == SafetyReason::ok ? state_.reason : reason);
  state_.changed = allowed != was_allowed;
  if (allowed) {
    state_.message.clear();
  } else if (state_.reason == SafetyReason::initializing) {
    state_.message = "starting, move the device slowly";
  } else {
    state_.message = "tracking lost, scan slowly";
  }
  return state_;
}

void PoseUncertaintyOptions::validate() const {
  if (!(sigma_ok_m >= 0.0) || !(growth_degraded_m_per_s >= 0.0) || !(imu_only_accel_sigma_m_per_s2 >= 0.0)) {
    throw rgbdvio::ConfigError(
        "PoseUncertaintyOptions: sigma_ok_m, growth_degraded_m_per_s and "
        "imu_only_accel_sigma_m_per_s2 must be >= 0");
  }
}

PoseUncertaintyModel::PoseUncertaintyModel(const PoseUncertaintyOptions& options) : options_(options) {
  options_.validate();
}

double PoseUncertaintyModel::update(int64_t t_ns, EstimatorStatus status) {
  const double dt_s = last_t_ns_ < 0 ? 0.0 : std::max<int64_t>(0, t_ns - last_t_ns_) * 1e-9;
  last_t_ns_ = t_ns;
  if (status != EstimatorStatus::imu_only) imu_only_since_ns_ = -1;
  switch (status) {
    case EstimatorStatus::ok:
      sigma_ = options_.sigma_ok_m;
      break;
    case EstimatorStatus::degraded_vio:
      sigma_ = (std::isfinite(sigma_) ? sigma_ : options_.sigma_ok_m) + options_.growth_degraded_m_per_s * dt_s;
      break;
    case EstimatorStatus::imu_only: {
      if (imu_only_since_ns_ < 0) {
        imu_only_since_ns_ = t_ns;
        sigma_at_imu_only_start_ = std::isfinite(sigma_) ? sigma_ : options_.sigma_ok_m;
      }
      const double t = (t_ns - imu_only_since_ns_) * 1e-9;
      sigma_ = sigma_at_imu_only_start_ + 0.5 * options_.imu_only_accel_sigma_m_per_s2 * t * t;
      break;
    }
    case EstimatorStatus::initializing:
    case EstimatorStatus::lost:
      sigma_ = std::numeric_limits<double>::infinity();
      break;
  }
  return sigma_;
}

}  // namespace wroma
