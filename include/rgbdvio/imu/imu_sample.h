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

const char* toString(ImuSampleStatus status);

/// Checks `sample` on its own and against the previous accepted one (nullptr if none).
ImuSampleStatus checkImuSample(const ImuSample& sample, const ImuSample* previous, double max_gap_s);

/// A one-line report naming the status and the offending timestamp, for logs and exceptions.
std::string describeImuProblem(ImuSampleStatus status, const ImuSample& sample, const ImuSample* previous);

}  // namespace rgbdvio
