// Streaming access to a recorded (or simulated) RGB-D-inertial sequence: IMU samples and
// camera frames interleaved in timestamp order, loaded one at a time.
#pragma once

#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/rgbd_frame.h>
#include <rgbdvio/io/trajectory_io.h>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace rgbdvio {

/// One item of the stream. Only the member named by `kind` is meaningful.
struct SensorEvent {
  enum class Kind { imu, frame };
  Kind kind = Kind::imu;
  ImuSample imu;
  RgbdFrame frame;
};

/// What to do with an image the index lists but that is absent or cannot be decoded.
enum class BadImagePolicy {
  error,  ///< throw DataError naming the file (default: a silent hole would bias results)
  skip,   ///< drop that frame (colour) or its depth (depth), count it and keep a warning
};

struct DatasetOpenOptions {
  BadImagePolicy bad_image_policy = BadImagePolicy::error;
  /// Read depth images (false: frames come without depth even where the dataset has them).
  bool load_depth = true;
  /// Stop the IMU stream at the last frame's stamp. EuRoC clips and bags often carry minutes
  /// of IMU beyond the last image, which no estimator can use.
  bool trim_imu_after_last_frame = true;
  /// A VINS-style YAML (loadVinsConfig) that replaces whatever calibration the dataset carries.
  /// Needed for TUM RGB-D and ROS bags, which carry none.
  std::string calibration_path;
  /// TUM RGB-D: largest |t_rgb − t_depth| for an rgb/depth pair (associate.py uses 0.02 s).
  double tum_max_association_s = 0.02;
  /// ROS bag topics (VCU-RVI names by default).
  std::string bag_color_topic = "/cam0/color";
  std::string bag_depth_topic = "/cam0/depth";
  std::string bag_imu_topic = "/imu";
  /// ROS bag: largest |t_color − t_depth| (header stamps) for a colour/depth pair.
  double bag_max_association_s = 0.005;
  /// ROS bag: messages are reordered by header stamp inside this window of record time.
  double bag_reorder_window_s = 0.2;
  /// ROS bag: the accelerometer is in units of g with inverted sign (VCU-RVI's Structure Core
  /// driver); multiply by −9.8 as the authors' configs do.
  bool bag_accel_in_inverted_g = false;
  /// Most warnings kept in DatasetReader::warnings() (the counters keep counting beyond).
  size_t max_warnings = 50;

  void validate() const;  ///< throws ConfigError naming the field
};

/// Which sensors the stream carries (TUM RGB-D has an accelerometer but no gyroscope).
struct DatasetContents {
  bool gyro = false;
  bool accel = false;
  bool depth = false;
  bool colour = false;  ///< 3-channel images (false: grey)
};

class DatasetReader {
 public:
  virtual ~DatasetReader() = default;

  /// The next event: IMU samples and frames in timestamp order, IMU first on equal stamps.
  /// Returns false at the end. Throws DataError naming the file (and line, message or stamp)
  /// on corrupt input unless the policy says skip.
  virtual bool next(SensorEvent* event) = 0;

  /// nullptr when the dataset carries no calibration and none was given in the options.
  virtual const SensorCalibration* calibration() const = 0;
  /// The ground-truth body trajectory in W, if the dataset has one (read from disk on call).
  virtual std::optional<Trajectory> groundTruth() const = 0;
  /// One line: format, path, frame count, what it contains.
  virtual std::string description() const = 0;
  virtual DatasetContents contents() const = 0;

  /// Frames the dataset lists (before any skipping), for progress bars.
  virtual size_t frameCount() const = 0;
  /// Frames returned by next() so far.
  size_t framesRead() const { return frames_read_; }
  size_t imuSamplesRead() const { return imu_read_; }
  /// Frames dropped under BadImagePolicy::skip, and depth images dropped (frame kept).
  size_t skippedFrames() const { return skipped_frames_; }
  size_t skippedDepth() const { return skipped_depth_; }
  /// Human-readable notes on skipped files and other oddities (at most max_warnings).
  const std::vector<std::string>& warnings() const { return warnings_; }

 protected:
  explicit DatasetReader(size_t max_warnings) : max_warnings_(max_warnings) {}
  void warn(const std::string& message) {
    if (warnings_.size() < max_warnings_) warnings_.push_back(message);
  }
  size_t frames_read_ = 0;
  size_t imu_read_ = 0;
  size_t skipped_frames_ = 0;
  size_t skipped_depth_ = 0;

 private:
  size_t max_warnings_;
  std::vector<std::string> warnings_;
};

}  // namespace rgbdvio
