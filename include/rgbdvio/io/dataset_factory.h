// Opens any supported dataset from a path, detecting its format from the folder's contents.
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <memory>
#include <string>

namespace rgbdvio {

enum class DatasetFormat { rgbd_asl, euroc, tum_rgbd, rosbag };

const char* toString(DatasetFormat format);

/// Project format: cam0/ + depth0/ + imu0/. EuRoC: mav0/, or cam0/ + imu0/ without depth0/.
/// TUM RGB-D: rgb.txt + depth.txt. A file ending in .bag: ROS1 bag. Throws DataError when the
/// path is missing or matches none of these (the message lists what was looked for).
DatasetFormat detectDatasetFormat(const std::string& path);

/// detectDatasetFormat + the matching reader. Throws ConfigError on invalid options.
std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetOpenOptions& options = {});

}  // namespace rgbdvio
