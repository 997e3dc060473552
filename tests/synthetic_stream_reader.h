// A DatasetReader of a made-up stream for reader tests: IMU at 200 Hz and 64×48 frames at 30 Hz
// (random texture, depth 2 m) for `seconds`, from t = 1 s; it can count its reads.
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <opencv2/core.hpp>

namespace rgbdvio::test {

class SyntheticStreamReader : public DatasetReader {
 public:
  /// reads: incremented on every event returned (nullptr: not counted).
  explicit SyntheticStreamReader(double seconds, int* reads = nullptr)
      : DatasetReader(10), end_ns_(t0_ + static_cast<int64_t>(seconds * 1e9)), reads_(reads) {
    calibration_.camera = PinholeCamera(64, 48, 50.0, 50.0, 32.0, 24.0);
    calibration_.T_b_c = Transform(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())),
                                   Eigen::Vector3d(0.01, 0.02, 0.03));
  }
  bool next(SensorEvent* ev) override {
    if (next_imu_ > end_ns_ && next_frame_ > end_ns_) return false;
    if (reads_ != nullptr) ++*reads_;
    if (next_imu_ <= next_frame_) {
      ev->kind = SensorEvent::Kind::imu;
      ev->imu = ImuSample{next_imu_, Eigen::Vector3d(0.0, 0.0, 0.1), Eigen::Vector3d(0.0, 0.0, 9.81)};
      next_imu_ += 5'000'000;
      return true;
    }
    ev->kind = SensorEvent::Kind::frame;
    ev->frame.t_ns = next_frame_;
    ev->frame.image = cv::Mat(48, 64, CV_8UC1);
    cv::randu(ev->frame.image, 0, 255);
    ev->frame.depth = cv::Mat(48, 64, CV_32FC1, cv::Scalar(2.0f));
    next_frame_ += 33'333'333;
    return true;
  }
  const SensorCalibration* calibration() const override { return &calibration_; }
  std::optional<Trajectory> groundTruth() const override { return std::nullopt; }
  std::string description() const override { return "synthetic"; }
  DatasetContents contents() const override { return {true, true, true, false}; }
  size_t frameCount() const override { return 0; }

 private:
  const int64_t t0_ = 1'000'000'000;
  int64_t end_ns_;
  int* reads_;
  int64_t next_imu_ = t0_;
  int64_t next_frame_ = t0_;
  SensorCalibration calibration_;
};

}  // namespace rgbdvio::test
