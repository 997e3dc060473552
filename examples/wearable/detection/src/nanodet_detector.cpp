#include "wroma/nanodet_detector.h"

#include <rgbdvio/error.h>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "dnn_util.h"

namespace wroma {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& expected) {
  throw rgbdvio::ConfigError("NanoDetOptions." + field + ": " + expected);
}

}  // namespace

void NanoDetOptions::validate() const {
  if (model_path.empty()) fail("model_path", "must name an ONNX file");
  if (strides.empty()) fail("strides", "must list at least one stride");
  for (int s : strides) {
    if (s <= 0) fail("strides", "must be positive, got " + std::to_string(s));
  }
  const int max_stride = *std::max_element(strides.begin(), strides.end());
  if (input_width <= 0 || input_height <= 0 || input_width % max_stride != 0 || input_height % max_stride != 0) {
    fail("input_width/input_height", "must be positive multiples of the largest stride " + std::to_string(max_stride) +
                                         ", got " + std::to_string(input_width) + "x" + std::to_string(input_height));
  }
  if (!(score_threshold > 0.0f && score_threshold <= 1.0f)) fail("score_threshold", "must be in (0, 1]");
  if (!(nms_iou > 0.0f && nms_iou <= 1.0f)) fail("nms_iou", "must be in (0, 1]");
  if (max_detections <= 0) fail("max_detections", "must be positive");
  if (reg_max <= 0) fail("reg_max", "must be positive");
  for (float s : stddev) {
    if (!(s > 0.0f)) fail("stddev", "entries must be positive");
  }
  const int num_classes =
      class_names.empty() ? static_cast<int>(cocoClassNames().size()) : static_cast<int>(class_names.size());
  for (int c : class_filter) {
    if (c < 0 || c >= num_classes) {
      fail("class_filter", "class id " + std::to_string(c) + " is outside [0, " + std::to_string(num_classes) + ")");
    }
  }
}

struct NanoDetDetector::Impl {
  struct Level {
    int stride = 0;
    int grid_w = 0;
    int grid_h = 0;
    int cls_output = -1;  ///< index into output_names
    int reg_output = -1;
  };

  cv::dnn::Net net;
  std::vector<std::string> output_names;
  std::vector<Level> levels;
  std::vector<std::string> class_names;
  std::vector<bool> class_allowed;
  cv::Mat resized;
  cv::Mat blob;
  std::vector<cv::Mat> outputs;
  std::vector<float> softmax;

  /// Fills `blob` (1x3xHxW float) from `bgr`; returns the image-from-input scale factors.
  cv::Point2f preprocess(const cv::Mat& bgr, const NanoDetOptions& o) {
    const int w = o.input_width;
    const int h = o.input_height;
    cv::Point2f scale(static_cast<float>(bgr.cols) / w, static_cast<float>(bgr.rows) / h);
    if (o.letterbox) {
      const float s = std::min(static_cast<float>(w) / bgr.cols, static_cast<float>(h) / bgr.rows);
      const int rw = std::max(1, static_cast<int>(std::lround(bgr.cols * s)));
      const int rh = std::max(1, static_cast<int>(std::lround(bgr.rows * s)));
      // Pad with the mean colour: it normalises to zero, like the padding the network saw.
      cv::Scalar fill =
          o.swap_rb ? cv::Scalar(o.mean[2], o.mean[1], o.mean[0]) : cv::Scalar(o.mean[0], o.mean[1], o.mean[2]);
      resized.create(h, w, CV_8UC3);
      resized.setTo(fill);
      cv::resize(bgr, resized(cv::Rect(0, 0, rw, rh)), cv::Size(rw, rh), 0, 0, cv::INTER_LINEAR);
      scale = cv::Point2f(1.0f / s, 1.0f / s);
    } else if (bgr.cols != w || bgr.rows != h) {
      cv::resize(bgr, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    } else {
      bgr.copyTo(resized);
    }
    const int dims[] = {1, 3, h, w};
    blob.create(4, dims, CV_32F);
    std::vector<cv::Mat> planes(3);
    for (int c = 0; c < 3; ++c) planes[c] = cv::Mat(h, w, CV_32F, blob.ptr<float>(0, c));
    // Network channel c reads image channel c, or 2 - c when swapping to RGB.
    std::vector<cv::Mat> channels;
    cv::split(resized, channels);
    for (int c = 0; c < 3; ++c) {
      const cv::Mat& src = channels[o.swap_rb ? 2 - c : c];
      src.convertTo(planes[c], CV_32F, 1.0 / o.stddev[c], -o.mean[c] / o.stddev[c]);
    }
    return scale;
  }

  /// Expected value of each side's distribution, in grid units: sum_i softmax(logits)_i * i.
  void sideDistances(const float* logits, int reg_max, float out[4]) {
    const int bins = reg_max + 1;
    softmax.resize(bins);
    for (int side = 0; side < 4; ++side) {
      const float* l = logits + side * bins;
      const float top = *std::max_element(l, l + bins);
      float sum = 0.0f;
      for (int i = 0; i < bins; ++i) sum += (softmax[i] = std::exp(l[i] - top));
      float expected = 0.0f;
      for (int i = 0; i < bins; ++i) expected += softmax[i] * static_cast<float>(i);
      out[side] = expected / sum;
    }
  }
};

NanoDetDetector::NanoDetDetector(NanoDetOptions options) : options_(std::move(options)), impl_(new Impl) {
  if (options_.model_path.empty()) options_.model_path = defaultModelDir() + "/nanodet.onnx";
  options_.validate();
  Impl& m = *impl_;
  m.class_names = options_.class_names.empty() ? cocoClassNames() : options_.class_names;
  const int num_classes = static_cast<int>(m.class_names.size());
  m.class_allowed.assign(num_classes, options_.class_filter.empty());
  for (int c : options_.class_filter) m.class_allowed[c] = true;

  m.net = detail::loadNet("NanoDetDetector", options_.model_path, "", options_.backend, options_.target);
  m.output_names = m.net.getUnconnectedOutLayersNames();

  // A forward pass on a neutral image checks that the network accepts this input size and
  // gives, per stride, a [1, cells, classes] score and a [1, cells, 4 (reg_max + 1)] output.
  const std::string what = "NanoDetDetector: '" + options_.model_path + "' ";
  try {
    m.preprocess(cv::Mat(options_.input_height, options_.input_width, CV_8UC3, cv::Scalar::all(114)), options_);
    m.net.setInput(m.blob);
    m.net.forward(m.outputs, m.output_names);
  } catch (const cv::Exception& e) {
    throw rgbdvio::ConfigError(
        what + "does not run on a " + std::to_string(options_.input_width) + "x" +
        std::to_string(options_.input_height) +
        " input (NanoDetOptions.input_width/input_height must be the exported size): " + e.what());
  }
  const int reg_channels = 4 * (options_.reg_max + 1);
  for (int stride : options_.strides) {
    Impl::Level level;
    level.stride = stride;
    level.grid_w = options_.input_width / stride;
    level.grid_h = options_.input_height / stride;
    const int cells = level.grid_w * level.grid_h;
    for (int k = 0; k < static_cast<int>(m.outputs.size()); ++k) {
      const cv::Mat& out = m.outputs[k];
      if (out.dims != 3 || out.size[0] != 1 || out.size[1] != cells) continue;
      if (out.size[2] == num_classes) level.cls_output = k;
      if (out.size[2] == reg_channels) level.reg_output = k;
    }
    if (level.cls_output < 0 || level.reg_output < 0) {
      std::string shapes;
      for (const cv::Mat& out : m.outputs) {
        shapes += " [";
        for (int d = 0; d < out.dims; ++d) shapes += (d ? "," : "") + std::to_string(out.size[d]);
        shapes += "]";
      }
      throw rgbdvio::ConfigError(what + "has no [1," + std::to_string(cells) + "," + std::to_string(num_classes) +
                                 "] score and [1," + std::to_string(cells) + "," + std::to_string(reg_channels) +
                                 "] box output for stride " + std::to_string(stride) + " at input " +
                                 std::to_string(options_.input_width) + "x" + std::to_string(options_.input_height) +
                                 "; its outputs are" + shapes);
    }
    m.levels.push_back(level);
  }
}

NanoDetDetector::~NanoDetDetector() = default;

std::vector<Detection> NanoDetDetector::detect(const cv::Mat& bgr, int64_t /*t_ns*/) {
  detail::checkBgrImage(bgr, "NanoDetDetector::detect");
  Impl& m = *impl_;
  const cv::Point2f scale = m.preprocess(bgr, options_);
  m.net.setInput(m.blob);
  m.net.forward(m.outputs, m.output_names);

  const int num_classes = static_cast<int>(m.class_names.size());
  const int bins = options_.reg_max + 1;
  const float in_w = static_cast<float>(options_.input_width);
  const float in_h = static_cast<float>(options_.input_height);
  std::vector<detail::Candidate> candidates;
  for (const Impl::Level& level : m.levels) {
    const float* scores = m.outputs[level.cls_output].ptr<float>();
    const float* regs = m.outputs[level.reg_output].ptr<float>();
    const int cells = level.grid_w * level.grid_h;
    for (int cell = 0; cell < cells; ++cell) {
      const float* s = scores + static_cast<size_t>(cell) * num_classes;
      bool any = false;
      for (int c = 0; c < num_classes && !any; ++c) any = m.class_allowed[c] && s[c] >= options_.score_threshold;
      if (!any) continue;
      // GFL decoding: the cell centre ((x + 0.5) s, (y + 0.5) s) minus/plus the expected
      // distances (left, top, right, bottom) times the stride, clipped to the input.
      float d[4];
      m.sideDistances(regs + static_cast<size_t>(cell) * 4 * bins, options_.reg_max, d);
      const float stride = static_cast<float>(level.stride);
      const float cx = (static_cast<float>(cell % level.grid_w) + 0.5f) * stride;
      const float cy = (static_cast<float>(cell / level.grid_w) + 0.5f) * stride;
      const float x0 = std::clamp(cx - d[0] * stride, 0.0f, in_w);
      const float y0 = std::clamp(cy - d[1] * stride, 0.0f, in_h);
      const float x1 = std::clamp(cx + d[2] * stride, 0.0f, in_w);
      const float y1 = std::clamp(cy + d[3] * stride, 0.0f, in_h);
      cv::Rect2f box(x0 * scale.x, y0 * scale.y, (x1 - x0) * scale.x, (y1 - y0) * scale.y);
      box &= cv::Rect2f(0.0f, 0.0f, static_cast<float>(bgr.cols), static_cast<float>(bgr.rows));
      for (int c = 0; c < num_classes; ++c) {
        if (m.class_allowed[c] && s[c] >= options_.score_threshold) candidates.push_back({c, s[c], box});
      }
    }
  }
  return detail::classAwareNms(candidates, options_.score_threshold, options_.nms_iou, options_.max_detections,
                               m.class_names);
}

}  // namespace wroma
