#include <rgbdvio/imu/imu_sample.h>

#include <sstream>

namespace rgbdvio {

const char* toString(ImuSampleStatus status) {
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

ImuSampleStatus checkImuSample(const ImuSample& sample, const ImuSample* previous, double max_gap_s) {
  if (!sample.gyro.allFinite() || !sample.accel.allFinite()) return ImuSampleStatus::non_finite;
  if (previous == nullptr) return ImuSampleStatus::ok;
  if (sample.t_ns == previous->t_ns) return ImuSampleStatus::duplicate;
  if (sample.t_ns < previous->t_ns) return ImuSampleStatus::out_of_order;
  if (1e-9 * static_cast<double>(sample.t_ns - previous->t_ns) > max_gap_s) {
    return ImuSampleStatus::gap_too_large;
  }
  return ImuSampleStatus::ok;
}

std::string describeImuProblem(ImuSampleStatus status, const ImuSample& sample, const ImuSample* previous) {
  std::ostringstream os;
  os << "IMU sample at t_ns=" << sample.t_ns << ": " << toString(status);
  if (previous != nullptr && status != ImuSampleStatus::non_finite) {
    os << " (previous sample at t_ns=" << previous->t_ns
       << ", dt=" << 1e-9 * static_cast<double>(sample.t_ns - previous->t_ns) << " s)";
  }
  return os.str();
}

}  // namespace rgbdvio
