#include <rgbdvio/io/asl_dataset.h>

#include <rgbdvio/error.h>

#include "dataset_internal.h"

#include <map>

namespace rgbdvio {

using detail::FrameEntry;
using detail::IndexedDatasetReader;
using detail::isDirectory;
using detail::isFile;
using detail::joinPath;

namespace {

std::string firstExisting(const std::vector<std::string>& candidates) {
  for (const std::string& c : candidates) {
    if (isFile(c)) return c;
  }
  return {};
}

}  // namespace

std::unique_ptr<DatasetReader> openRgbdAslDataset(const std::string& dir, const DatasetOpenOptions& options) {
  options.validate();
  detail::requireDirectory(dir, "dataset");
  const std::string cam_csv = joinPath(dir, "cam0/data.csv");
  const std::string depth_csv = joinPath(dir, "depth0/data.csv");
  const std::string imu_csv = joinPath(dir, "imu0/data.csv");
  detail::requireFile(cam_csv, "colour image index (cam0/data.csv)");
  detail::requireFile(depth_csv, "depth image index (depth0/data.csv)");
  detail::requireFile(imu_csv, "IMU (imu0/data.csv)");

  IndexedDatasetReader::Setup setup;
  setup.format_name = "rgbdvio ASL RGB-D";
  setup.path = dir;
  setup.calibration = detail::loadCalibrationFor(joinPath(dir, "calibration.yaml"), options);
  if (!setup.calibration) {
    throw DataError(joinPath(dir, "calibration.yaml") +
                    ": calibration file not found (it gives depth_scale and the camera; or set calibration_path)");
  }
  setup.depth_scale = setup.calibration->depth.depth_scale;
  setup.frames = detail::readAslFrameIndex(cam_csv, joinPath(dir, "cam0/data"));

  // Depth rows are matched to colour rows by identical stamps; a colour stamp without a depth
  // row is a depth outage, a depth stamp without a colour row is reported and ignored.
  const std::vector<FrameEntry> depth_rows = detail::readAslFrameIndex(depth_csv, joinPath(dir, "depth0/data"));
  std::map<int64_t, size_t> frame_of_stamp;
  for (size_t i = 0; i < setup.frames.size(); ++i) frame_of_stamp[setup.frames[i].t_ns] = i;
  size_t orphans = 0;
  for (const FrameEntry& d : depth_rows) {
    const auto it = frame_of_stamp.find(d.t_ns);
    if (it == frame_of_stamp.end()) {
      ++orphans;
    } else {
      setup.frames[it->second].depth_path = d.image_path;
    }
  }
  const size_t outages = setup.frames.size() - (depth_rows.size() - orphans);
  setup.notes = std::to_string(outages) + " frames without depth";
  if (orphans > 0) setup.notes += ", " + std::to_string(orphans) + " depth rows without a cam0 row (ignored)";

  setup.imu = detail::openEurocImuStream(imu_csv);
  setup.contents.gyro = setup.contents.accel = true;
  setup.contents.depth = true;
  setup.ground_truth_path = firstExisting({joinPath(dir, "groundtruth.tum")});
  if (setup.ground_truth_path.empty()) {
    setup.ground_truth_path = firstExisting({joinPath(dir, "state_groundtruth_estimate0/data.csv")});
    setup.ground_truth_is_euroc_csv = !setup.ground_truth_path.empty();
  }
  return std::make_unique<IndexedDatasetReader>(std::move(setup), options);
}

std::unique_ptr<DatasetReader> openEurocDataset(const std::string& dir, const DatasetOpenOptions& options) {
  options.validate();
  detail::requireDirectory(dir, "dataset");
  const std::string root = isDirectory(joinPath(dir, "mav0")) ? joinPath(dir, "mav0") : dir;
  const std::string cam_csv = joinPath(root, "cam0/data.csv");
  const std::string imu_csv = joinPath(root, "imu0/data.csv");
  detail::requireFile(cam_csv, "image index (cam0/data.csv)");
  detail::requireFile(imu_csv, "IMU (imu0/data.csv)");

  IndexedDatasetReader::Setup setup;
  setup.format_name = "EuRoC ASL";
  setup.path = dir;
  if (!options.calibration_path.empty()) {
    setup.calibration = loadVinsConfig(options.calibration_path);
  } else if (isFile(joinPath(root, "cam0/sensor.yaml")) && isFile(joinPath(root, "imu0/sensor.yaml"))) {
    const EurocCameraCalibration cam = loadEurocCameraYaml(joinPath(root, "cam0/sensor.yaml"));
    const EurocImuCalibration imu = loadEurocImuYaml(joinPath(root, "imu0/sensor.yaml"));
    SensorCalibration calib;
    calib.camera = cam.camera;
    // Both T_BS are given in EuRoC's body frame; the estimator's body is the IMU.
    calib.T_b_c = imu.T_b_s.inverse() * cam.T_b_c;
    calib.imu_noise = imu.noise;
    calib.source = joinPath(root, "cam0/sensor.yaml") + " + " + joinPath(root, "imu0/sensor.yaml");
    setup.calibration = calib;
  }
  setup.frames = detail::readAslFrameIndex(cam_csv, joinPath(root, "cam0/data"));
  setup.imu = detail::openEurocImuStream(imu_csv);
  setup.contents.gyro = setup.contents.accel = true;
  setup.contents.depth = false;
  setup.notes = "cam0 only (cam1 ignored)";
  setup.ground_truth_path = firstExisting({joinPath(root, "state_groundtruth_estimate0/data.csv")});
  setup.ground_truth_is_euroc_csv = !setup.ground_truth_path.empty();
  if (setup.ground_truth_path.empty()) {
    setup.ground_truth_path = firstExisting({joinPath(dir, "groundtruth.tum"), joinPath(root, "groundtruth.tum")});
  }
  return std::make_unique<IndexedDatasetReader>(std::move(setup), options);
}

}  // namespace rgbdvio
