// wroma::Detector: image in; class, score and bounding box out (paper section III). One
// interface for the real cv::dnn detector, the replay of recorded detections and the
// simulator's projected target, so the device loop does not care which one runs.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace wroma {

struct Detection {
  int class_id = -1;    ///< 0-based COCO index (cup = 41, bowl = 45) or the model's own
  std::string label;    ///< human-readable class name ("bowl")
  float score = 0.0f;   ///< confidence in [0, 1]
  cv::Rect2f box;       ///< pixels in the input image
};

class Detector {
 public:
  virtual ~Detector() = default;
  /// Detections in `bgr` (8-bit, 3 channels) taken at `t_ns`, best first.
  virtual std::vector<Detection> detect(const cv::Mat& bgr, int64_t t_ns) = 0;
  /// Short name for logs ("nanodet-onnx", "replay", "simulated").
  virtual std::string name() const = 0;
};

}  // namespace wroma
