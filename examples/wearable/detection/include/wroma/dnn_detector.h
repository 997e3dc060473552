// wroma::DnnDetector: any other detector a user has (ONNX, TensorFlow, Caffe, Darknet, ... as
// cv::dnn::readNet reads them) whose output is SSD-style: rows of
// [image_id, class_id, score, x_min, y_min, x_max, y_max], 7 floats each, with the corners
// normalised to [0, 1] (a DetectionOutput layer, TF Object Detection API graphs, MobileNet-SSD).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "wroma/detector.h"
#include "wroma/dnn_backend.h"

namespace wroma {

struct DnnDetectorOptions {
  std::string model_path;   ///< weights or the whole model (.onnx, .pb, .caffemodel, .weights, ...)
  std::string config_path;  ///< text description when the framework has one (.pbtxt, .prototxt, .cfg)
  int input_width = 300;
  int input_height = 300;
  /// Network input = (pixel - mean) * scale per channel (cv::dnn::blobFromImage's convention).
  double scale = 1.0 / 127.5;
  std::array<double, 3> mean = {127.5, 127.5, 127.5};
  bool swap_rb = true;  ///< feed RGB
  float score_threshold = 0.5f;
  float nms_iou = 0.5f;  ///< class-aware NMS after the model's own (harmless when it did one)
  int max_detections = 20;
  /// Reported class_id = the model's id - class_id_offset (1 for Caffe/TF SSDs with a background
  /// class 0 or 1-based COCO ids); rows below 0 are dropped.
  int class_id_offset = 0;
  std::vector<std::string> class_names;  ///< indexed by the reported class_id; may be empty
  std::vector<int> class_filter;         ///< reported class ids to keep; empty = all
  DnnBackend backend = DnnBackend::kOpenCv;
  DnnTarget target = DnnTarget::kCpu;

  /// Throws rgbdvio::ConfigError naming the first field out of range.
  void validate() const;
};

/// Options from a YAML or JSON file (cv::FileStorage), so a model is swapped without a rebuild:
///   model_path: /models/ssd_mobilenet.pb        # relative paths are relative to the file
///   config_path: /models/ssd_mobilenet.pbtxt
///   input_width: 300, input_height: 300, scale: 0.007843, mean: [127.5, 127.5, 127.5]
///   swap_rb: 1, score_threshold: 0.5, nms_iou: 0.5, max_detections: 20, class_id_offset: 0
///   class_names: [background, person, ...], class_filter: [47, 51]   (TF OD API: cup, bowl)
/// Absent keys keep their defaults; an unknown key or a value of the wrong type throws
/// rgbdvio::ConfigError naming the file and the key; the result is validate()d.
DnnDetectorOptions readDnnDetectorOptions(const std::string& path);

class DnnDetector : public Detector {
 public:
  /// Loads the network and runs it once: a missing file, an input size it rejects or an output
  /// that is not rows of 7 throws rgbdvio::ConfigError.
  explicit DnnDetector(DnnDetectorOptions options);
  ~DnnDetector() override;
  DnnDetector(const DnnDetector&) = delete;
  DnnDetector& operator=(const DnnDetector&) = delete;

  std::vector<Detection> detect(const cv::Mat& bgr, int64_t t_ns) override;
  std::string name() const override { return "dnn-ssd"; }

 private:
  struct Impl;
  DnnDetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wroma
