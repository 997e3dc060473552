#include <rgbdvio/io/dataset_factory.h>

#include <rgbdvio/error.h>
#include <rgbdvio/io/asl_dataset.h>
#include <rgbdvio/io/rosbag_dataset.h>
#include <rgbdvio/io/tum_rgbd_dataset.h>

#include "dataset_internal.h"

#include <filesystem>

namespace rgbdvio {

const char* toString(DatasetFormat format) {
  switch (format) {
    case DatasetFormat::rgbd_asl:
      return "rgbdvio ASL RGB-D";
    case DatasetFormat::euroc:
      return "EuRoC ASL";
    case DatasetFormat::tum_rgbd:
      return "TUM RGB-D";
    case DatasetFormat::rosbag:
      return "ROS1 bag";
  }
  return "unknown";
}

DatasetFormat detectDatasetFormat(const std::string& path) {
  using detail::isDirectory;
  using detail::isFile;
  using detail::joinPath;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError(path + ": dataset path does not exist");
  if (isFile(path)) {
    if (std::filesystem::path(path).extension() == ".bag") return DatasetFormat::rosbag;
    throw DataError(path + ": is a file but not a .bag; expected a dataset folder or a ROS1 .bag file");
  }
  const bool cam0 = isDirectory(joinPath(path, "cam0"));
  const bool imu0 = isDirectory(joinPath(path, "imu0"));
  if (cam0 && imu0 && isDirectory(joinPath(path, "depth0"))) return DatasetFormat::rgbd_asl;
  if (isDirectory(joinPath(path, "mav0")) || (cam0 && imu0)) return DatasetFormat::euroc;
  if (isFile(joinPath(path, "rgb.txt")) && isFile(joinPath(path, "depth.txt"))) return DatasetFormat::tum_rgbd;
  throw DataError(path +
                  ": unknown dataset layout; expected cam0/ + depth0/ + imu0/ (rgbdvio), mav0/ or cam0/ + imu0/ "
                  "(EuRoC), rgb.txt + depth.txt (TUM RGB-D), or a .bag file");
}

std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetOpenOptions& options) {
  options.validate();
  switch (detectDatasetFormat(path)) {
    case DatasetFormat::rgbd_asl:
      return openRgbdAslDataset(path, options);
    case DatasetFormat::euroc:
      return openEurocDataset(path, options);
    case DatasetFormat::tum_rgbd:
      return openTumRgbdDataset(path, options);
    case DatasetFormat::rosbag:
      return openRosbagDataset(path, options);
  }
  throw DataError(path + ": unknown dataset format");
}

}  // namespace rgbdvio
