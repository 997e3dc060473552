#include <rgbdvio/io/tum_rgbd_dataset.h>

#include <rgbdvio/error.h>

#include "dataset_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <tuple>

namespace rgbdvio {

using detail::FrameEntry;
using detail::IndexedDatasetReader;
using detail::isFile;
using detail::joinPath;

std::vector<TumListEntry> readTumList(const std::string& dir, const std::string& name) {
  const std::string path = joinPath(dir, name);
  detail::LineReader reader(path);
  std::vector<TumListEntry> out;
  std::string line;
  while (reader.next(&line)) {
    const std::vector<std::string> f = detail::splitFields(line, ' ');
    if (f.size() != 2) {
      throw DataError(reader.where() + ": expected 2 blank-separated fields 'timestamp filename', got '" + line + "'");
    }
    TumListEntry e;
    const double t_s = detail::parseDouble(f[0], reader.where(), "timestamp");
    if (!(std::abs(t_s) < 9.2e9)) {  // nanoseconds must fit in int64_t
      throw DataError(reader.where() + ": timestamp " + f[0] + " s is out of range (at most 9.2e9 s in magnitude)");
    }
    e.t_ns = secondsToNs(t_s);
    e.path = joinPath(dir, f[1]);
    e.where = reader.where();
    if (!out.empty() && e.t_ns <= out.back().t_ns) {
      throw DataError(reader.where() + ": timestamp " + f[0] + " is not after the previous one");
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<std::ptrdiff_t> pairByNearestStamp(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                               int64_t tol_ns) {
  std::vector<std::tuple<int64_t, size_t, size_t>> pairs;
  size_t lo = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    while (lo < b.size() && b[lo] < a[i] - tol_ns) ++lo;
    for (size_t j = lo; j < b.size() && b[j] <= a[i] + tol_ns; ++j) pairs.emplace_back(std::llabs(b[j] - a[i]), i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::ptrdiff_t> partner(a.size(), -1);
  std::vector<bool> b_used(b.size(), false);
  for (const auto& [dt, i, j] : pairs) {
    if (partner[i] >= 0 || b_used[j]) continue;
    partner[i] = static_cast<std::ptrdiff_t>(j);
    b_used[j] = true;
  }
  return partner;
}


std::vector<ImuSample> readTumAccelerometer(const std::string& path) {
  const std::unique_ptr<detail::ImuStream> stream = detail::openTumAccelerometerStream(path);
  std::vector<ImuSample> out;
  while (std::optional<ImuSample> s = stream->next()) out.push_back(*s);
  return out;
}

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
  const auto toFrame = [](const TumListEntry& e) {
    FrameEntry f;
    f.t_ns = e.t_ns;
    f.image_path = e.path;
    f.where = e.where;
    return f;
  };
  const std::vector<TumListEntry> rgb = readTumList(dir, "rgb.txt");
  const std::vector<TumListEntry> depth = readTumList(dir, "depth.txt");
  std::vector<int64_t> rgb_t;
  std::vector<int64_t> depth_t;
  for (const auto& e : rgb) rgb_t.push_back(e.t_ns);
  for (const auto& e : depth) depth_t.push_back(e.t_ns);
  const std::vector<std::ptrdiff_t> partner =
      pairByNearestStamp(rgb_t, depth_t, secondsToNs(options.tum_max_association_s));
  size_t matched = 0;
  for (size_t i = 0; i < rgb.size(); ++i) {
    setup.frames.push_back(toFrame(rgb[i]));
    if (partner[i] < 0) continue;
    setup.frames.back().depth_path = depth[static_cast<size_t>(partner[i])].path;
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
