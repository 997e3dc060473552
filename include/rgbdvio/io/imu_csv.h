// IMU streams in the EuRoC/ASL csv layout: `t_ns, wx, wy, wz, ax, ay, az` (rad/s, m/s²).
#pragma once

#include <rgbdvio/imu/imu_sample.h>

#include <string>
#include <vector>

namespace rgbdvio {

/// Reads a whole EuRoC `imu0/data.csv` (header lines starting with '#'). Throws DataError
/// naming the file and line for a short row, a non-number or a timestamp not after the last.
std::vector<ImuSample> readEurocImuCsv(const std::string& path);

/// Writes the same layout with a header line.
void writeEurocImuCsv(const std::string& path, const std::vector<ImuSample>& samples);

}  // namespace rgbdvio
