// Readers for ASL-layout folders: the project's own RGB-D-inertial format (cam0/ + depth0/ +
// imu0/ + calibration.yaml, see docs/datasets.md) and EuRoC MAV (cam0/ + imu0/, no depth).
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <memory>
#include <string>

namespace rgbdvio {

/// The project format. `dir` holds cam0/, depth0/, imu0/ and calibration.yaml.
std::unique_ptr<DatasetReader> openRgbdAslDataset(const std::string& dir, const DatasetOpenOptions& options);

/// EuRoC MAV: `dir` is the sequence folder holding mav0/, or mav0/ itself (cam0/ + imu0/).
/// cam0 only (cam1 is ignored); calibration from cam0/sensor.yaml and imu0/sensor.yaml;
/// ground truth from state_groundtruth_estimate0/data.csv or a groundtruth.tum beside it.
std::unique_ptr<DatasetReader> openEurocDataset(const std::string& dir, const DatasetOpenOptions& options);

/// EuRoC `state_groundtruth_estimate0/data.csv`: t_ns, p xyz, q wxyz, v xyz, b_w xyz, b_a xyz
/// (only the first 11 columns are required). Throws DataError naming the file and line.
Trajectory readEurocGroundTruthCsv(const std::string& path);

}  // namespace rgbdvio
