// wroma::NanoDetDetector: the default real detector, NanoDet (COCO, 80 classes) in ONNX through
// OpenCV's cv::dnn. The network gives, per stride s in {8, 16, 32}, class scores (already
// sigmoid) and a discrete distribution of each box side's distance (GFL): see docs/detection.md.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "wroma/detector.h"
#include "wroma/dnn_backend.h"

namespace wroma {

struct NanoDetOptions {
  /// The ONNX file (models/fetch_nanodet.sh installs it); default defaultModelDir()/nanodet.onnx.
  std::string model_path;
  int input_width = 416;   ///< pixels; must be what the network was exported for
  int input_height = 416;  ///< pixels
  /// Per-class score (the model's sigmoid output) a detection must reach.
  float score_threshold = 0.35f;
  float nms_iou = 0.5f;  ///< IoU above which a lower-scored box of the same class is suppressed
  int max_detections = 20;
  /// Only these class ids (0-based COCO: cup 41, bowl 45); empty = every class.
  std::vector<int> class_filter;
  /// One name per class; empty = cocoClassNames(). Its size is the number of classes.
  std::vector<std::string> class_names;
  std::vector<int> strides = {8, 16, 32};
  int reg_max = 10;  ///< distribution bins per side are 0..reg_max (44 = 4 x 11 channels)
  /// Normalisation (x - mean) / stddev per channel, in the network's channel order. The defaults
  /// are NanoDet's training ones on BGR; the human library's RGB/255 turns the cup photo into a
  /// "toilet" (docs/detection.md), so it is not the default.
  bool swap_rb = false;  ///< true: feed RGB
  std::array<float, 3> mean = {103.53f, 116.28f, 123.675f};
  std::array<float, 3> stddev = {57.375f, 57.12f, 58.395f};
  /// false: stretch the image to the input size (as NanoDet's export was used); true: keep the
  /// aspect ratio and pad the bottom/right with the mean colour.
  bool letterbox = false;
  DnnBackend backend = DnnBackend::kOpenCv;
  DnnTarget target = DnnTarget::kCpu;

  /// Throws rgbdvio::ConfigError naming the first field out of range.
  void validate() const;
};

class NanoDetDetector : public Detector {
 public:
  /// Loads and checks the network: a missing file, or one whose outputs do not match the
  /// options (input size, strides, classes, reg_max), throws rgbdvio::ConfigError.
  explicit NanoDetDetector(NanoDetOptions options = {});
  ~NanoDetDetector() override;
  NanoDetDetector(const NanoDetDetector&) = delete;
  NanoDetDetector& operator=(const NanoDetDetector&) = delete;

  std::vector<Detection> detect(const cv::Mat& bgr, int64_t t_ns) override;
  std::string name() const override { return "nanodet-onnx"; }
  const NanoDetOptions& options() const { return options_; }

 private:
  struct Impl;
  NanoDetOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wroma
