// Reader for the TUM RGB-D benchmark layout: rgb.txt, depth.txt (uint16, 5000 units per
// metre), accelerometer.txt (Kinect accelerometer, m/s², no gyroscope) and groundtruth.txt.
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <memory>
#include <string>

namespace rgbdvio {

/// Frames are the rgb.txt images, each paired with the nearest unused depth image within
/// options.tum_max_association_s (greedy by |Δt|, as the benchmark's associate.py); an rgb
/// image without a partner comes without depth. IMU events carry the accelerometer and a NaN
/// gyroscope (DatasetContents::gyro is false): TUM recorded no angular rate.
std::unique_ptr<DatasetReader> openTumRgbdDataset(const std::string& dir, const DatasetOpenOptions& options);

}  // namespace rgbdvio
