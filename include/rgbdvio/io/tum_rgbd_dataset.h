// Reader for the TUM RGB-D benchmark layout: rgb.txt, depth.txt (uint16, 5000 units per
// metre), accelerometer.txt (Kinect accelerometer, m/s², no gyroscope) and groundtruth.txt.
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rgbdvio {

/// Frames are the rgb.txt images, each paired with the nearest unused depth image within
/// options.tum_max_association_s (greedy by |Δt|, as the benchmark's associate.py); an rgb
/// image without a partner comes without depth. IMU events carry the accelerometer and a NaN
/// gyroscope (DatasetContents::gyro is false): TUM recorded no angular rate.
/// One row of a TUM list file (rgb.txt, depth.txt): the stamp and the image's path.
struct TumListEntry {
  int64_t t_ns = 0;
  std::string path;   ///< joined with the list's folder
  std::string where;  ///< "file:line", for messages
};

/// Reads `dir`/`name` ("timestamp filename" rows, seconds, '#' comments). Throws DataError
/// naming the file and line for a malformed row or a stamp not after the previous one.
std::vector<TumListEntry> readTumList(const std::string& dir, const std::string& name);

/// For each stamp of `a`, the index into `b` of its partner, or −1: all pairs within
/// `tolerance_ns`, shortest |Δt| first, each element of either list used once (the TUM
/// benchmark's associate.py). Both lists must be sorted.
std::vector<std::ptrdiff_t> pairByNearestStamp(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                               int64_t tolerance_ns);

/// The whole accelerometer.txt (t_s ax ay az, m/s²) as samples whose gyroscope is NaN.
/// Throws DataError naming the file and line on a malformed row.
std::vector<ImuSample> readTumAccelerometer(const std::string& path);

std::unique_ptr<DatasetReader> openTumRgbdDataset(const std::string& dir, const DatasetOpenOptions& options);

}  // namespace rgbdvio
