// Helpers the cv::dnn detectors share: network set-up, options checks, class-aware NMS.
#pragma once

#include <opencv2/dnn.hpp>

#include <string>
#include <vector>

#include "wroma/detector.h"
#include "wroma/dnn_backend.h"

namespace wroma::detail {

/// Reads `model_path` (and `config_path` if not empty) with cv::dnn::readNet, which picks the
/// framework from the extensions (.onnx, .pb/.pbtxt, .caffemodel/.prototxt, ...), and applies the
/// backend and target. Throws rgbdvio::ConfigError naming the file when it is absent or unreadable.
cv::dnn::Net loadNet(const std::string& what, const std::string& model_path, const std::string& config_path,
                     DnnBackend backend, DnnTarget target);

/// One candidate box before suppression.
struct Candidate {
  int class_id;
  float score;
  cv::Rect2f box;
};

/// Non-maximum suppression per class (boxes of different classes never suppress each other),
/// then the `max_detections` best overall, best first, labelled from `class_names`.
std::vector<Detection> classAwareNms(const std::vector<Candidate>& candidates, float score_threshold, float nms_iou,
                                     int max_detections, const std::vector<std::string>& class_names);

/// Throws rgbdvio::InputError unless `bgr` is a non-empty 8-bit 3-channel image.
void checkBgrImage(const cv::Mat& bgr, const std::string& who);

}  // namespace wroma::detail
