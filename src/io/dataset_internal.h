// Pieces shared by the folder-based dataset readers (ASL/project, EuRoC, TUM RGB-D): a line
// reader that knows its file and line, lazy IMU streams, the frame index and the merge of
// both into one timestamp-ordered stream. Internal to the library.
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rgbdvio::detail {

/// Reads data lines of a text file, skipping blank lines and '#' comments, and says where
/// it is ("path:line") for error messages.
class LineReader {
 public:
  explicit LineReader(const std::string& path);  ///< throws DataError if it cannot be opened
  bool next(std::string* line);                  ///< false at the end of the file
  std::string where() const { return path_ + ":" + std::to_string(line_no_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ifstream in_;
  size_t line_no_ = 0;
};

/// Splits on `sep` (',' for ASL csv, ' ' for TUM, where runs of blanks count as one), trimming
/// blanks and '\r' around each field.
std::vector<std::string> splitFields(const std::string& line, char sep);
/// Whole-string integer / finite real, or throws DataError(`where`: `what` ...).
int64_t parseInt64(const std::string& s, const std::string& where, const char* what);
double parseDouble(const std::string& s, const std::string& where, const char* what);

/// A source of IMU samples read one at a time.
class ImuStream {
 public:
  virtual ~ImuStream() = default;
  virtual std::optional<ImuSample> next() = 0;
};

/// EuRoC `imu0/data.csv` (t_ns, w xyz, a xyz), parsed row by row, timestamps strictly increasing.
std::unique_ptr<ImuStream> openEurocImuStream(const std::string& path);
/// TUM `accelerometer.txt` (t_s ax ay az): the gyroscope is NaN.
std::unique_ptr<ImuStream> openTumAccelerometerStream(const std::string& path);

/// One frame of the index: where its files are and where it was listed.
struct FrameEntry {
  int64_t t_ns = 0;
  std::string image_path;
  std::string depth_path;  ///< empty: no depth for this frame
  std::string where;       ///< "index file:line" for messages
};

/// ASL `camN/data.csv` (t_ns, filename) → (t_ns, data_dir/filename, where) rows, checked for
/// shape and strictly increasing stamps.
std::vector<FrameEntry> readAslFrameIndex(const std::string& csv_path, const std::string& data_dir);

/// The common merge: frames from an index (images decoded on demand), IMU from a stream.
class IndexedDatasetReader : public DatasetReader {
 public:
  struct Setup {
    std::string format_name;
    std::string path;
    std::vector<FrameEntry> frames;
    std::unique_ptr<ImuStream> imu;  ///< may be null (no IMU)
    std::optional<SensorCalibration> calibration;
    double depth_scale = 1000.0;  ///< uint16 units per metre
    DatasetContents contents;
    std::string ground_truth_path;  ///< empty: none
    bool ground_truth_is_euroc_csv = false;
    std::string notes;  ///< appended to description()
  };
  IndexedDatasetReader(Setup setup, const DatasetOpenOptions& options);

  bool next(SensorEvent* event) override;
  const SensorCalibration* calibration() const override { return setup_.calibration ? &*setup_.calibration : nullptr; }
  std::optional<Trajectory> groundTruth() const override;
  std::string description() const override;
  DatasetContents contents() const override { return setup_.contents; }
  size_t frameCount() const override { return frame_count_; }

 private:
  /// Drops index entries whose files are missing (skip policy) or throws (error policy).
  void checkFilesExist();
  /// false: the frame was skipped under the skip policy.
  bool loadFrame(const FrameEntry& entry, RgbdFrame* frame);
  /// Throws or, under the skip policy, records a warning and returns false.
  bool reject(const std::string& message, bool depth);

  Setup setup_;
  DatasetOpenOptions options_;
  size_t frame_count_ = 0;
  size_t next_frame_ = 0;
  std::optional<ImuSample> imu_peek_;
  bool imu_done_ = false;
  int expected_width_ = 0;
  int expected_height_ = 0;
};

/// Decodes a colour/grey image: CV_8UC1 or CV_8UC3 (4-channel PNGs lose alpha). Returns an
/// error message instead of throwing (empty on success).
std::string decodeColourImage(const std::string& path, cv::Mat* image);
/// Decodes a 16-bit single-channel depth PNG into metres (0 stays 0 = invalid).
std::string decodeDepthImage(const std::string& path, double depth_scale, cv::Mat* depth_m);

/// Calibration: options.calibration_path if set, else `default_path` if it exists, else none.
std::optional<SensorCalibration> loadCalibrationFor(const std::string& default_path, const DatasetOpenOptions& options);

bool isDirectory(const std::string& path);
bool isFile(const std::string& path);
std::string joinPath(const std::string& a, const std::string& b);
/// DataError "<path>: <what> not found" when the folder/file is absent.
void requireDirectory(const std::string& path, const std::string& what);
void requireFile(const std::string& path, const std::string& what);

}  // namespace rgbdvio::detail
