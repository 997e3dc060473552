#include <rgbdvio/error.h>
#include <rgbdvio/io/asl_dataset.h>
#include <rgbdvio/io/dataset_reader.h>

#include "dataset_internal.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

namespace rgbdvio {

void DatasetOpenOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("DatasetOpenOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(tum_max_association_s, "tum_max_association_s");
  positive(bag_max_association_s, "bag_max_association_s");
  positive(bag_reorder_window_s, "bag_reorder_window_s");
  if (bag_reorder_window_s < bag_max_association_s) {
    throw ConfigError("DatasetOpenOptions: bag_reorder_window_s must be at least bag_max_association_s");
  }
  if (bag_color_topic.empty() || bag_imu_topic.empty()) {
    throw ConfigError("DatasetOpenOptions: bag_color_topic and bag_imu_topic must not be empty");
  }
}

Trajectory readEurocGroundTruthCsv(const std::string& path) {
  detail::LineReader reader(path);
  Trajectory out;
  std::string line;
  while (reader.next(&line)) {
    const std::vector<std::string> f = detail::splitFields(line, ',');
    if (f.size() < 11) {
      throw DataError(reader.where() +
                      ": expected at least 11 comma-separated fields "
                      "'t_ns, px, py, pz, qw, qx, qy, qz, vx, vy, vz', got " +
                      std::to_string(f.size()));
    }
    StampedPose s;
    s.t_ns = detail::parseInt64(f[0], reader.where(), "timestamp");
    double v[10];
    for (int i = 0; i < 10; ++i) v[i] = detail::parseDouble(f[static_cast<size_t>(i + 1)], reader.where(), "field");
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw DataError(reader.where() +
                      ": quaternion (qw qx qy qz) is not unit length (|q| = " + std::to_string(q.norm()) + ")");
    }
    s.T_w_b = Transform(q, Eigen::Vector3d(v[0], v[1], v[2]));
    s.v_w_b = Eigen::Vector3d(v[7], v[8], v[9]);
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      throw DataError(reader.where() + ": timestamp " + std::to_string(s.t_ns) + " is not after the previous one (" +
                      std::to_string(out.back().t_ns) + ")");
    }
    out.push_back(s);
  }
  return out;
}

namespace detail {

LineReader::LineReader(const std::string& path) : path_(path), in_(path) {
  if (!in_.good()) throw DataError(path + ": cannot open the file");
}

bool LineReader::next(std::string* line) {
  while (std::getline(in_, *line)) {
    ++line_no_;
    if (!line->empty() && line->back() == '\r') line->pop_back();
    const size_t first = line->find_first_not_of(" \t");
    if (first == std::string::npos || (*line)[first] == '#') continue;
    return true;
  }
  return false;
}

std::vector<std::string> splitFields(const std::string& line, char sep) {
  std::vector<std::string> out;
  const auto trim = [](const std::string& s) {
    const size_t a = s.find_first_not_of(" \t\r");
    if (a == std::string::npos) return std::string();
    const size_t b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
  };
  if (sep == ' ') {
    std::istringstream ss(line);
    std::string tok;
    while (ss >> tok) out.push_back(tok);
    return out;
  }
  size_t start = 0;
  while (true) {
    const size_t pos = line.find(sep, start);
    out.push_back(trim(line.substr(start, pos == std::string::npos ? std::string::npos : pos - start)));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  // A trailing separator (VINS style "a,b,") leaves an empty last field: not a column.
  if (out.size() > 1 && out.back().empty()) out.pop_back();
  return out;
}

int64_t parseInt64(const std::string& s, const std::string& where, const char* what) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    throw DataError(where + ": " + what + " '" + s + "' is not an integer");
  }
  return static_cast<int64_t>(v);
}

double parseDouble(const std::string& s, const std::string& where, const char* what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) {
    throw DataError(where + ": " + what + " '" + s + "' is not a finite number");
  }
  return v;
}

namespace {

class EurocImuStream : public ImuStream {
 public:
  explicit EurocImuStream(const std::string& path) : reader_(path) {}
  std::optional<ImuSample> next() override {
    std::string line;
    if (!reader_.next(&line)) return std::nullopt;
    const std::vector<std::string> f = splitFields(line, ',');
    if (f.size() != 7) {
      throw DataError(reader_.where() + ": expected 7 comma-separated fields 't_ns, wx, wy, wz, ax, ay, az', got " +
                      std::to_string(f.size()));
    }
    ImuSample s;
    s.t_ns = parseInt64(f[0], reader_.where(), "timestamp");
    double v[6];
    for (int i = 0; i < 6; ++i) v[i] = parseDouble(f[static_cast<size_t>(i + 1)], reader_.where(), "IMU field");
    s.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
    s.accel = Eigen::Vector3d(v[3], v[4], v[5]);
    if (last_ && s.t_ns <= *last_) {
      throw DataError(reader_.where() + ": timestamp " + std::to_string(s.t_ns) + " is not after the previous one (" +
                      std::to_string(*last_) + ")");
    }
    last_ = s.t_ns;
    return s;
  }

 private:
  LineReader reader_;
  std::optional<int64_t> last_;
};

class TumAccelerometerStream : public ImuStream {
 public:
  explicit TumAccelerometerStream(const std::string& path) : reader_(path) {}
  std::optional<ImuSample> next() override {
    std::string line;
    if (!reader_.next(&line)) return std::nullopt;
    const std::vector<std::string> f = splitFields(line, ' ');
    if (f.size() != 4) {
      throw DataError(reader_.where() + ": expected 4 blank-separated fields 'timestamp ax ay az', got " +
                      std::to_string(f.size()));
    }
    ImuSample s;
    const double t_s = parseDouble(f[0], reader_.where(), "timestamp");
    if (!(std::abs(t_s) < 9.2e9)) {  // nanoseconds must fit in int64_t
      throw DataError(reader_.where() + ": timestamp " + f[0] + " s is out of range (at most 9.2e9 s in magnitude)");
    }
    s.t_ns = secondsToNs(t_s);
    s.gyro = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    s.accel = Eigen::Vector3d(parseDouble(f[1], reader_.where(), "ax"), parseDouble(f[2], reader_.where(), "ay"),
                              parseDouble(f[3], reader_.where(), "az"));
    if (last_ && s.t_ns <= *last_) {
      throw DataError(reader_.where() + ": timestamp " + f[0] + " is not after the previous one");
    }
    last_ = s.t_ns;
    return s;
  }

 private:
  LineReader reader_;
  std::optional<int64_t> last_;
};

}  // namespace

std::unique_ptr<ImuStream> openEurocImuStream(const std::string& path) {
  return std::make_unique<EurocImuStream>(path);
}

std::unique_ptr<ImuStream> openTumAccelerometerStream(const std::string& path) {
  return std::make_unique<TumAccelerometerStream>(path);
}

std::vector<FrameEntry> readAslFrameIndex(const std::string& csv_path, const std::string& data_dir) {
  LineReader reader(csv_path);
  std::vector<FrameEntry> out;
  std::string line;
  while (reader.next(&line)) {
    const std::vector<std::string> f = splitFields(line, ',');
    if (f.size() != 2 || f[1].empty()) {
      throw DataError(reader.where() + ": expected 2 comma-separated fields 'timestamp [ns],filename', got '" + line +
                      "'");
    }
    FrameEntry e;
    e.t_ns = parseInt64(f[0], reader.where(), "timestamp");
    e.image_path = joinPath(data_dir, f[1]);
    e.where = reader.where();
    if (!out.empty() && e.t_ns <= out.back().t_ns) {
      throw DataError(reader.where() + ": timestamp " + std::to_string(e.t_ns) + " is not after the previous one (" +
                      std::to_string(out.back().t_ns) + ")");
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::string decodeColourImage(const std::string& path, cv::Mat* image) {
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) return path + ": cannot decode the image (missing, truncated or not an image file)";
  if (m.depth() != CV_8U) {
    return path + ": colour images must be 8-bit, got " + std::to_string(8 * static_cast<int>(m.elemSize1())) + "-bit";
  }
  if (m.channels() == 4) {
    cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  } else if (m.channels() != 1 && m.channels() != 3) {
    return path + ": expected 1 or 3 channels, got " + std::to_string(m.channels());
  }
  *image = m;
  return {};
}

std::string decodeDepthImage(const std::string& path, double depth_scale, cv::Mat* depth_m) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) return path + ": cannot decode the depth image (missing, truncated or not an image file)";
  if (m.type() != CV_16UC1) {
    return path + ": depth must be a 16-bit single-channel PNG, got " +
           std::to_string(8 * static_cast<int>(m.elemSize1())) + "-bit with " + std::to_string(m.channels()) +
           " channel(s)";
  }
  m.convertTo(*depth_m, CV_32F, 1.0 / depth_scale);
  return {};
}

std::optional<SensorCalibration> loadCalibrationFor(const std::string& default_path,
                                                    const DatasetOpenOptions& options) {
  if (!options.calibration_path.empty()) return loadVinsConfig(options.calibration_path);
  if (!default_path.empty() && isFile(default_path)) return loadVinsConfig(default_path);
  return std::nullopt;
}

bool isDirectory(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec);
}

bool isFile(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string joinPath(const std::string& a, const std::string& b) {
  return (std::filesystem::path(a) / std::filesystem::path(b)).string();
}

void requireDirectory(const std::string& path, const std::string& what) {
  if (!isDirectory(path)) throw DataError(path + ": " + what + " folder not found");
}

void requireFile(const std::string& path, const std::string& what) {
  if (!isFile(path)) throw DataError(path + ": " + what + " file not found");
}

// ---- IndexedDatasetReader -------------------------------------------------------------

IndexedDatasetReader::IndexedDatasetReader(Setup setup, const DatasetOpenOptions& options)
    : DatasetReader(options.max_warnings), setup_(std::move(setup)), options_(options) {
  frame_count_ = setup_.frames.size();
  if (setup_.calibration) {
    expected_width_ = setup_.calibration->camera.width();
    expected_height_ = setup_.calibration->camera.height();
  }
  if (!options_.load_depth) {
    for (FrameEntry& f : setup_.frames) f.depth_path.clear();
    setup_.contents.depth = false;
  }
  checkFilesExist();
  if (!setup_.imu) imu_done_ = true;
  // Grey or colour, from the first image's header (the decode error, if any, comes at next()).
  if (!setup_.frames.empty()) {
    const cv::Mat first = cv::imread(setup_.frames.front().image_path, cv::IMREAD_UNCHANGED);
    if (!first.empty()) setup_.contents.colour = first.channels() >= 3;
  }
}

bool IndexedDatasetReader::reject(const std::string& message, bool depth) {
  if (options_.bad_image_policy == BadImagePolicy::error) throw DataError(message);
  if (depth) {
    ++skipped_depth_;
    warn("depth dropped: " + message);
  } else {
    ++skipped_frames_;
    warn("frame skipped: " + message);
  }
  return false;
}

void IndexedDatasetReader::checkFilesExist() {
  std::vector<FrameEntry> kept;
  kept.reserve(setup_.frames.size());
  for (FrameEntry& f : setup_.frames) {
    if (!isFile(f.image_path) &&
        !reject(f.where + ": image file " + f.image_path + " listed here does not exist", false)) {
      continue;
    }
    if (!f.depth_path.empty() && !isFile(f.depth_path) &&
        !reject(f.where + ": depth file " + f.depth_path + " listed for this frame does not exist", true)) {
      f.depth_path.clear();
    }
    kept.push_back(std::move(f));
  }
  setup_.frames = std::move(kept);
}

bool IndexedDatasetReader::loadFrame(const FrameEntry& entry, RgbdFrame* frame) {
  frame->t_ns = entry.t_ns;
  frame->image.release();
  frame->depth.release();
  std::string err = decodeColourImage(entry.image_path, &frame->image);
  if (err.empty() && expected_width_ > 0 &&
      (frame->image.cols != expected_width_ || frame->image.rows != expected_height_)) {
    err = entry.image_path + ": image is " + std::to_string(frame->image.cols) + "x" +
          std::to_string(frame->image.rows) + ", expected " + std::to_string(expected_width_) + "x" +
          std::to_string(expected_height_) + (setup_.calibration ? " (the calibration)" : " (the first frame)");
  }
  if (!err.empty()) return reject(err, false);
  if (expected_width_ == 0) {
    expected_width_ = frame->image.cols;
    expected_height_ = frame->image.rows;
  }
  if (entry.depth_path.empty()) return true;
  err = decodeDepthImage(entry.depth_path, setup_.depth_scale, &frame->depth);
  if (err.empty() && frame->depth.size() != frame->image.size()) {
    err = entry.depth_path + ": depth is " + std::to_string(frame->depth.cols) + "x" +
          std::to_string(frame->depth.rows) + ", the colour image " + std::to_string(frame->image.cols) + "x" +
          std::to_string(frame->image.rows) + " (depth must be aligned to the colour image)";
  }
  if (!err.empty()) {
    frame->depth.release();
    reject(err, true);
  }
  return true;
}

bool IndexedDatasetReader::next(SensorEvent* event) {
  while (true) {
    if (!imu_done_ && !imu_peek_) {
      imu_peek_ = setup_.imu->next();
      if (!imu_peek_) {
        imu_done_ = true;
      } else if (options_.trim_imu_after_last_frame && !setup_.frames.empty() &&
                 imu_peek_->t_ns > setup_.frames.back().t_ns) {
        imu_peek_.reset();
        imu_done_ = true;
      }
    }
    const bool have_frame = next_frame_ < setup_.frames.size();
    if (imu_peek_ && (!have_frame || imu_peek_->t_ns <= setup_.frames[next_frame_].t_ns)) {
      event->kind = SensorEvent::Kind::imu;
      event->imu = *imu_peek_;
      // Files in g units with inverted sign (VCU-RVI's driver; calibration `imu_accel_unit`).
      if (setup_.calibration) event->imu.accel *= setup_.calibration->accel_scale;
      imu_peek_.reset();
      ++imu_read_;
      return true;
    }
    if (!have_frame) return false;
    const FrameEntry& entry = setup_.frames[next_frame_++];
    if (loadFrame(entry, &event->frame)) {
      event->kind = SensorEvent::Kind::frame;
      ++frames_read_;
      return true;
    }
  }
}

std::optional<Trajectory> IndexedDatasetReader::groundTruth() const {
  if (setup_.ground_truth_path.empty()) return std::nullopt;
  if (setup_.ground_truth_is_euroc_csv) return readEurocGroundTruthCsv(setup_.ground_truth_path);
  return readTumTrajectory(setup_.ground_truth_path);
}

std::string IndexedDatasetReader::description() const {
  std::string s = setup_.format_name + " " + setup_.path + ": " + std::to_string(frame_count_) + " frames";
  s += setup_.contents.colour ? " (colour" : " (grey";
  s += setup_.contents.depth ? " + depth)" : ", no depth)";
  if (setup_.contents.gyro && setup_.contents.accel) {
    s += ", IMU";
  } else if (setup_.contents.accel) {
    s += ", accelerometer only (gyro NaN)";
  } else {
    s += ", no IMU";
  }
  s += setup_.calibration ? ", calibration " + setup_.calibration->source : ", no calibration";
  s += setup_.ground_truth_path.empty() ? ", no ground truth" : ", ground truth " + setup_.ground_truth_path;
  if (!setup_.notes.empty()) s += "; " + setup_.notes;
  return s;
}

}  // namespace detail
}  // namespace rgbdvio
