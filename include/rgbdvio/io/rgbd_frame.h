// One RGB-D camera frame as it enters the front end: the colour (or grey) image and the
// depth image aligned to it, with the capture time on the camera clock. The estimator places the
// frame at IMU time t_ns + t_d, the camera-IMU time offset in force (the VINS `td`: t_imu =
// t_camera + t_d; from SensorCalibration::td_s through EstimatorOptions::td_s, estimated online
// with EstimatorOptions::estimate_td).
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>

namespace rgbdvio {

struct RgbdFrame {
  int64_t t_ns = 0;  ///< capture time, camera clock, nanoseconds
  /// CV_8UC1 (grey) or CV_8UC3 (BGR), the camera's full resolution.
  cv::Mat image;
  /// CV_32FC1 depth in metres aligned pixel-for-pixel to `image`; 0 or NaN = no measurement.
  /// Empty when the frame has no depth (monocular input or a depth outage).
  cv::Mat depth;

  bool hasDepth() const { return !depth.empty(); }
};

}  // namespace rgbdvio
