// One IMU measurement and the checks that every consumer of an IMU stream applies.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>

namespace rgbdvio {

/// Angular rate (rad/s) and specific force (m/s²) in the body frame B at time t_ns.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();

  double timeSeconds() const { return 1e-9 * static_cast<double>(t_ns); }
};

/// Why a sample was refused; `ok` means it may be integrated.
enum class ImuSampleStatus {
  ok,
  non_finite,     ///< NaN or Inf in the gyro or accelerometer reading
  duplicate,      ///< same timestamp as the previous sample
  out_of_order,   ///< timestamp before the previous sample
  gap_too_large,  ///< time since the previous sample above the configured limit
};

inline const char* toString(ImuSampleStatus status) {
  switch (status) {
    case ImuSampleStatus::ok:
      return "ok";
    case ImuSampleStatus::non_finite:
      return "non-finite value";
    case ImuSampleStatus::duplicate:
      return "duplicate timestamp";
    case ImuSampleStatus::out_of_order:
      return "timestamp goes back";
    case ImuSampleStatus::gap_too_large:
      return "gap too large";
  }
  return "unknown";
}

/// Checks `sample` on its own and against the previous accepted one (nullptr if none).
inline ImuSampleStatus checkImuSample(const ImuSample& sample, const ImuSample* previous, double max_gap_s) {
  if (!sample.gyro.allFinite() || !sample.accel.allFinite()) return ImuSampleStatus::non_finite;
  if (previous == nullptr) return ImuSampleStatus::ok;
  if (sample.t_ns == previous->t_ns) return ImuSampleStatus::duplicate;
  if (sample.t_ns < previous->t_ns) return ImuSampleStatus::out_of_order;
  if (1e-9 * static_cast<double>(sample.t_ns - previous->t_ns) > max_gap_s) {
    return ImuSampleStatus::gap_too_large;
  }
  return ImuSampleStatus::ok;
}

/// A one-line report naming the status and the offending timestamp, for logs and exceptions
/// (compiled: src/imu/imu_sample.cpp, so that this header stays free of <sstream>).
std::string describeImuProblem(ImuSampleStatus status, const ImuSample& sample, const ImuSample* previous);

}  // namespace rgbdvio
