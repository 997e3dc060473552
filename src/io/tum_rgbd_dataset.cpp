#include <rgbdvio/io/tum_rgbd_dataset.h>

#include <rgbdvio/error.h>

#include "dataset_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <tuple>

namespace rgbdvio {

using detail::FrameEntry;
using detail::IndexedDatasetReader;
using detail::isFile;
using detail::joinPath;

namespace {

/// TUM list file: "timestamp filename" rows (seconds), filenames relative to the folder.
std::vector<FrameEntry> readTumList(const std::string& dir, const std::string& name) {
  const std::string path = joinPath(dir, name);
  detail::LineReader reader(path);
  std::vector<FrameEntry> out;
  std::string line;
  while (reader.next(&line)) {
    const std::vector<std::string> f = detail::splitFields(line, ' ');
    if (f.size() != 2) {
      throw DataError(reader.where() + ": expected 2 blank-separated fields 'timestamp filename', got '" + line + "'");
    }
    FrameEntry e;
    const double t_s = detail::parseDouble(f[0], reader.where(), "timestamp");
    if (!(std::abs(t_s) < 9.2e9)) {  // nanoseconds must fit in int64_t
      throw DataError(reader.where() + ": timestamp " + f[0] + " s is out of range (at most 9.2e9 s in magnitude)");
    }
    e.t_ns = secondsToNs(t_s);
    e.image_path = joinPath(dir, f[1]);
    e.where = reader.where();
    if (!out.empty() && e.t_ns <= out.back().t_ns) {
      throw DataError(reader.where() + ": timestamp " + f[0] + " is not after the previous one");
    }
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace

std::unique_ptr<DatasetReader> openTumRgbdDataset(const std::string& dir, const DatasetOpenOptions& options) {
  options.validate();
  detail::requireDirectory(dir, "dataset");
  detail::requireFile(joinPath(dir, "rgb.txt"), "TUM RGB-D colour list (rgb.txt)");
  detail::requireFile(joinPath(dir, "depth.txt"), "TUM RGB-D depth list (depth.txt)");

  IndexedDatasetReader::Setup setup;
  setup.format_name = "TUM RGB-D";
  setup.path = dir;
  setup.calibration = detail::loadCalibrationFor("", options);
  // The benchmark's fixed convention: 5000 units per metre (a calibration file may override).
  setup.depth_scale = 5000.0;
  if (setup.calibration && !options.calibration_path.empty()) setup.depth_scale = setup.calibration->depth.depth_scale;
  setup.frames = readTumList(dir, "rgb.txt");
  const std::vector<FrameEntry> depth = readTumList(dir, "depth.txt");

  // Greedy one-to-one association by |Δt| (as associate.py): all pairs within the tolerance,
  // shortest first, each rgb and depth image used once.
  const int64_t tol_ns = secondsToNs(options.tum_max_association_s);
  std::vector<std::tuple<int64_t, size_t, size_t>> pairs;
  size_t lo = 0;
  for (size_t i = 0; i < setup.frames.size(); ++i) {
    const int64_t t = setup.frames[i].t_ns;
    while (lo < depth.size() && depth[lo].t_ns < t - tol_ns) ++lo;
    for (size_t j = lo; j < depth.size() && depth[j].t_ns <= t + tol_ns; ++j) {
      pairs.emplace_back(std::llabs(depth[j].t_ns - t), i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> depth_used(depth.size(), false);
  size_t matched = 0;
  for (const auto& [dt, i, j] : pairs) {
    if (!setup.frames[i].depth_path.empty() || depth_used[j]) continue;
    setup.frames[i].depth_path = depth[j].image_path;
    depth_used[j] = true;
    ++matched;
  }
  setup.notes = std::to_string(matched) + " rgb images paired with depth within " +
                std::to_string(options.tum_max_association_s) + " s, " + std::to_string(setup.frames.size() - matched) +
                " without";

  const std::string accel = joinPath(dir, "accelerometer.txt");
  if (isFile(accel)) {
    setup.imu = detail::openTumAccelerometerStream(accel);
    setup.contents.accel = true;
    setup.notes += "; accelerometer.txt is the Kinect's accelerometer (its own frame, no gyroscope)";
  }
  setup.contents.depth = true;
  if (isFile(joinPath(dir, "groundtruth.txt"))) setup.ground_truth_path = joinPath(dir, "groundtruth.txt");
  return std::make_unique<IndexedDatasetReader>(std::move(setup), options);
}

}  // namespace rgbdvio
