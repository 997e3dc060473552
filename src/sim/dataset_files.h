// Files both dataset writers lay down (the simulator's sequence writer and the real-recording
// converter): folders, text outputs, and the EuRoC state ground truth at the IMU rate. Internal
// to the simulator library.
#pragma once

#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/imu_synthesizer.h>
#include <rgbdvio/sim/se3_spline.h>

#include <filesystem>
#include <fstream>

namespace rgbdvio::sim::detail {

/// Creates `p` and its parents; throws DataError naming it when that fails.
void makeDir(const std::filesystem::path& p);

/// A text file for writing, 9 significant digits; throws DataError naming it.
std::ofstream openOut(const std::filesystem::path& p);

/// `csv_path` (state_groundtruth_estimate0/data.csv): the spline's pose and velocity at every
/// sample of `imu` with its true biases. Returns the same poses, with velocities, as a
/// trajectory. Throws DataError when the file cannot be written.
Trajectory writeStateGroundTruth(const std::filesystem::path& csv_path, const Se3Spline& spline_w_b,
                                 const SynthesizedImu& imu);

}  // namespace rgbdvio::sim::detail
