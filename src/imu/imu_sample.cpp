#include <rgbdvio/imu/imu_sample.h>

#include <sstream>

namespace rgbdvio {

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
