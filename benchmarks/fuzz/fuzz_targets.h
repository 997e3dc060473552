// What each fuzz target does with one input, shared by the libFuzzer entry points
// (benchmarks/fuzz/fuzz_<target>.cpp) and the regression test that replays saved inputs
// (tests/test_fuzz_regressions.cpp). Every parser call may return or throw rgbdvio::Error;
// the call's outcome is recorded (nullopt: returned, else the Error's message). Any other
// exception escapes, and a crash is a crash.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/io/asl_dataset.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/fault_injection.h>
#include <rgbdvio/io/imu_csv.h>
#include <rgbdvio/io/trajectory_io.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace rgbdvio::fuzz {

/// nullopt: the call returned; otherwise the message of the rgbdvio::Error it threw.
using Outcome = std::optional<std::string>;
using Outcomes = std::vector<Outcome>;

template <typename Fn>
void attempt(Outcomes* outcomes, Fn&& fn) {
  try {
    fn();
    outcomes->push_back(std::nullopt);
  } catch (const rgbdvio::Error& e) {
    outcomes->push_back(std::string(e.what()));
  }
}

/// Writes exactly `size` bytes to `path` (replacing it), creating its parent folders.
inline void writeBytes(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

inline void writeBytes(const std::filesystem::path& path, const std::string& text) {
  writeBytes(path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

// ---- single-file targets: `path` holds the input bytes -------------------------------------

/// Read as detected (TUM, VINS csv or EuRoC csv), by each explicit reader and as EuRoC ground truth.
inline Outcomes runTrajectory(const std::string& path) {
  Outcomes o;
  attempt(&o, [&] {
    TrajectoryFormat format = TrajectoryFormat::tum;
    readTrajectory(path, &format);
  });
  attempt(&o, [&] { readTumTrajectory(path); });
  attempt(&o, [&] { readVinsCsvTrajectory(path); });
  attempt(&o, [&] { readEurocGroundTruthCsv(path); });
  return o;
}

inline Outcomes runVinsConfig(const std::string& path) {
  Outcomes o;
  attempt(&o, [&] { loadVinsConfig(path); });
  return o;
}

/// Read as a EuRoC camera sensor.yaml and as an IMU sensor.yaml.
inline Outcomes runEurocYaml(const std::string& path) {
  Outcomes o;
  attempt(&o, [&] { loadEurocCameraYaml(path); });
  attempt(&o, [&] { loadEurocImuYaml(path); });
  return o;
}

inline Outcomes runImuCsv(const std::string& path) {
  Outcomes o;
  attempt(&o, [&] { readEurocImuCsv(path); });
  return o;
}

/// Loaded, validated and printed, as the programs do.
inline Outcomes runEstimatorOptions(const std::string& path) {
  Outcomes o;
  attempt(&o, [&] {
    EstimatorOptions options;
    loadEstimatorOptions(path, &options);
    options.validate();
    describeEstimatorOptions(options);
  });
  return o;
}

/// The bytes are the spec itself (no file).
inline Outcomes runFaultPlan(const std::string& spec) {
  Outcomes o;
  attempt(&o, [&] { parseFaultPlan(spec).describe(); });
  return o;
}

// ---- dataset folders -------------------------------------------------------------------------
//
// The first input byte picks the folder layout, 'A' project ASL RGB-D, 'E' EuRoC, 'T' TUM
// RGB-D (lower case: the same under BadImagePolicy::skip; any other byte: its value modulo 3,
// bit 7 for the policy); a newline right after it is dropped. The rest is split at lines
// "----" into the layout's text files, in this order (a file not reached is absent):
//   A: cam0/data.csv, depth0/data.csv, imu0/data.csv, groundtruth.tum
//   E: mav0/cam0/data.csv, mav0/imu0/data.csv, mav0/state_groundtruth_estimate0/data.csv
//   T: rgb.txt, depth.txt, accelerometer.txt, groundtruth.txt
// Image names the index files can use: 0.png (8x6 colour), 1.png (8x6 grey), 2.png (4x3
// colour) and bad.png (a truncated PNG) in cam0/data and rgb/; 0.png (8x6 16-bit), 1.png
// (8x6 8-bit) and 2.png (4x3 16-bit) in depth0/data and depth/. The ASL layout has a valid
// calibration.yaml for 8x6 images.

struct DatasetLayout {
  const char* folder;
  std::vector<const char*> text_files;
  const char* colour_dir;
  const char* depth_dir;  ///< nullptr: the layout has no depth images
};

inline const std::array<DatasetLayout, 3>& datasetLayouts() {
  static const std::array<DatasetLayout, 3> l = {
      DatasetLayout{
          "asl", {"cam0/data.csv", "depth0/data.csv", "imu0/data.csv", "groundtruth.tum"}, "cam0/data", "depth0/data"},
      DatasetLayout{"euroc",
                    {"mav0/cam0/data.csv", "mav0/imu0/data.csv", "mav0/state_groundtruth_estimate0/data.csv"},
                    "mav0/cam0/data",
                    nullptr},
      DatasetLayout{"tum", {"rgb.txt", "depth.txt", "accelerometer.txt", "groundtruth.txt"}, "rgb", "depth"},
  };
  return l;
}

inline constexpr const char* kDatasetCalibration =
    "%YAML:1.0\n"
    "image_width: 8\nimage_height: 6\n"
    "projection_parameters:\n  fx: 10.0\n  fy: 10.0\n  cx: 4.0\n  cy: 3.0\n"
    "extrinsicRotation: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
    "extrinsicTranslation: !!opencv-matrix\n  rows: 3\n  cols: 1\n  dt: d\n  data: [0, 0, 0]\n"
    "acc_n: 0.1\ngyr_n: 0.01\nacc_w: 0.001\ngyr_w: 0.0001\n"
    "depth_scale: 1000.0\n";

/// Makes the three layout folders under `base` with their images and calibration.
inline void prepareDatasetFolders(const std::filesystem::path& base) {
  namespace fs = std::filesystem;
  for (const DatasetLayout& layout : datasetLayouts()) {
    const fs::path root = base / layout.folder;
    const fs::path colour = root / layout.colour_dir;
    fs::create_directories(colour);
    cv::imwrite((colour / "0.png").string(), cv::Mat(6, 8, CV_8UC3, cv::Scalar(10, 80, 200)));
    cv::imwrite((colour / "1.png").string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(90)));
    cv::imwrite((colour / "2.png").string(), cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
    std::vector<uchar> png;
    cv::imencode(".png", cv::Mat(6, 8, CV_8UC3, cv::Scalar(5, 6, 7)), png);
    png.resize(png.size() / 2);
    writeBytes(colour / "bad.png", png.data(), png.size());
    if (layout.depth_dir != nullptr) {
      const fs::path depth = root / layout.depth_dir;
      fs::create_directories(depth);
      cv::imwrite((depth / "0.png").string(), cv::Mat(6, 8, CV_16UC1, cv::Scalar(1500)));
      cv::imwrite((depth / "1.png").string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(15)));
      cv::imwrite((depth / "2.png").string(), cv::Mat(3, 4, CV_16UC1, cv::Scalar(900)));
    }
    for (const char* f : layout.text_files) fs::create_directories((root / f).parent_path());
  }
  writeBytes(base / datasetLayouts()[0].folder / "calibration.yaml", kDatasetCalibration);
}

/// Splits at lines "----"; each part keeps its last newline.
inline std::vector<std::string> splitDatasetParts(const std::string& text) {
  static const std::string kSep = "\n----\n";
  std::vector<std::string> parts;
  size_t start = 0;
  if (text.rfind("----\n", 0) == 0) {  // an empty first file
    parts.emplace_back();
    start = 5;
  }
  while (true) {
    const size_t pos = text.find(kSep, start);
    if (pos == std::string::npos) {
      parts.push_back(text.substr(start));
      return parts;
    }
    parts.push_back(text.substr(start, pos - start + 1));
    start = pos + kSep.size();
  }
}

/// Writes the input's text files into the chosen layout under `base` (prepared by
/// prepareDatasetFolders), opens it with openDataset and reads every event and the ground truth.
inline Outcomes runDataset(const std::filesystem::path& base, const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  Outcomes o;
  if (size == 0) return o;
  const uint8_t selector = data[0];
  size_t layout_index = static_cast<size_t>(selector % 3);
  bool skip_policy = (selector & 0x80) != 0;
  switch (selector) {
    case 'A':
    case 'a':
      layout_index = 0;
      skip_policy = selector == 'a';
      break;
    case 'E':
    case 'e':
      layout_index = 1;
      skip_policy = selector == 'e';
      break;
    case 'T':
    case 't':
      layout_index = 2;
      skip_policy = selector == 't';
      break;
    default:
      break;
  }
  const size_t offset = size > 1 && data[1] == '\n' ? 2 : 1;
  const std::vector<std::string> parts =
      splitDatasetParts(std::string(reinterpret_cast<const char*>(data) + offset, size - offset));

  const DatasetLayout& layout = datasetLayouts()[layout_index];
  const fs::path root = base / layout.folder;
  for (size_t i = 0; i < layout.text_files.size(); ++i) {
    const fs::path file = root / layout.text_files[i];
    std::error_code ec;
    fs::remove(file, ec);
    if (i < parts.size()) writeBytes(file, parts[i]);
  }

  DatasetOpenOptions options;
  options.bad_image_policy = skip_policy ? BadImagePolicy::skip : BadImagePolicy::error;
  std::unique_ptr<DatasetReader> reader;
  attempt(&o, [&] { reader = openDataset(root.string(), options); });
  if (!reader) return o;
  attempt(&o, [&] {
    reader->description();
    SensorEvent event;
    // Bounded: a fuzz input's index holds far fewer events than this.
    for (int n = 0; n < 100000 && reader->next(&event); ++n) {
    }
  });
  attempt(&o, [&] { reader->groundTruth(); });
  return o;
}

}  // namespace rgbdvio::fuzz
