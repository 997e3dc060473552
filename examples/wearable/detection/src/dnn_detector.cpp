#include "wroma/dnn_detector.h"

#include <rgbdvio/error.h>

#include <opencv2/core/persistence.hpp>
#include <opencv2/dnn.hpp>

#include <algorithm>

#include "dnn_util.h"

namespace wroma {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& expected) {
  throw rgbdvio::ConfigError("DnnDetectorOptions." + field + ": " + expected);
}

constexpr int kSsdRow = 7;  // image_id, class_id, score, x_min, y_min, x_max, y_max

}  // namespace

void DnnDetectorOptions::validate() const {
  if (model_path.empty()) fail("model_path", "must name a model file");
  if (input_width <= 0 || input_height <= 0) fail("input_width/input_height", "must be positive");
  if (!(scale > 0.0)) fail("scale", "must be positive");
  if (!(score_threshold > 0.0f && score_threshold <= 1.0f)) fail("score_threshold", "must be in (0, 1]");
  if (!(nms_iou > 0.0f && nms_iou <= 1.0f)) fail("nms_iou", "must be in (0, 1]");
  if (max_detections <= 0) fail("max_detections", "must be positive");
  for (int c : class_filter) {
    if (c < 0) fail("class_filter", "class ids must be >= 0, got " + std::to_string(c));
  }
}

namespace {

std::string resolve(const std::string& file, const std::string& value) {
  if (value.empty() || value.front() == '/') return value;
  const size_t slash = file.find_last_of('/');
  return slash == std::string::npos ? value : file.substr(0, slash + 1) + value;
}

}  // namespace

DnnDetectorOptions readDnnDetectorOptions(const std::string& path) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw rgbdvio::ConfigError(path + ": not a readable YAML/JSON file: " + e.what());
  }
  if (!fs.isOpened()) throw rgbdvio::ConfigError(path + ": cannot open the detector options file");
  DnnDetectorOptions o;
  const cv::FileNode root = fs.root();
  auto bad = [&](const std::string& key, const std::string& expected) {
    return rgbdvio::ConfigError(path + ": key '" + key + "' must be " + expected);
  };
  auto number = [&](const cv::FileNode& n, const std::string& key) {
    if (!n.isInt() && !n.isReal()) throw bad(key, "a number");
    return static_cast<double>(n);
  };
  auto integer = [&](const cv::FileNode& n, const std::string& key) {
    if (!n.isInt()) throw bad(key, "an integer");
    return static_cast<int>(n);
  };
  auto text = [&](const cv::FileNode& n, const std::string& key) {
    if (!n.isString()) throw bad(key, "a string");
    return static_cast<std::string>(n);
  };
  for (const std::string& key : root.keys()) {
    const cv::FileNode n = root[key];
    if (key == "model_path") {
      o.model_path = resolve(path, text(n, key));
    } else if (key == "config_path") {
      o.config_path = resolve(path, text(n, key));
    } else if (key == "input_width") {
      o.input_width = integer(n, key);
    } else if (key == "input_height") {
      o.input_height = integer(n, key);
    } else if (key == "scale") {
      o.scale = number(n, key);
    } else if (key == "mean") {
      if (!n.isSeq() || n.size() != 3) throw bad(key, "a list of 3 numbers");
      for (int c = 0; c < 3; ++c) o.mean[c] = number(n[c], key);
    } else if (key == "swap_rb") {
      o.swap_rb = integer(n, key) != 0;
    } else if (key == "score_threshold") {
      o.score_threshold = static_cast<float>(number(n, key));
    } else if (key == "nms_iou") {
      o.nms_iou = static_cast<float>(number(n, key));
    } else if (key == "max_detections") {
      o.max_detections = integer(n, key);
    } else if (key == "class_id_offset") {
      o.class_id_offset = integer(n, key);
    } else if (key == "class_names") {
      if (!n.isSeq()) throw bad(key, "a list of strings");
      o.class_names.clear();
      for (const cv::FileNode& item : n) o.class_names.push_back(text(item, key));
    } else if (key == "class_filter") {
      if (!n.isSeq()) throw bad(key, "a list of integers");
      o.class_filter.clear();
      for (const cv::FileNode& item : n) o.class_filter.push_back(integer(item, key));
    } else {
      throw rgbdvio::ConfigError(path + ": unknown key '" + key +
                                 "' (model_path, config_path, input_width, input_height, scale, mean, swap_rb, "
                                 "score_threshold, nms_iou, max_detections, class_id_offset, class_names, "
                                 "class_filter)");
    }
  }
  o.validate();
  return o;
}

struct DnnDetector::Impl {
  cv::dnn::Net net;
  std::vector<std::string> output_names;
  std::vector<cv::Mat> outputs;

  void run(const cv::Mat& bgr, const DnnDetectorOptions& o) {
    const cv::Mat blob = cv::dnn::blobFromImage(bgr, o.scale, cv::Size(o.input_width, o.input_height),
                                                cv::Scalar(o.mean[0], o.mean[1], o.mean[2]), o.swap_rb, false);
    net.setInput(blob);
    net.forward(outputs, output_names);
  }
};

DnnDetector::DnnDetector(DnnDetectorOptions options) : options_(std::move(options)), impl_(new Impl) {
  options_.validate();
  Impl& m = *impl_;
  m.net = detail::loadNet("DnnDetector", options_.model_path, options_.config_path, options_.backend, options_.target);
  m.output_names = m.net.getUnconnectedOutLayersNames();
  const std::string what = "DnnDetector: '" + options_.model_path + "' ";
  try {
    m.run(cv::Mat(options_.input_height, options_.input_width, CV_8UC3, cv::Scalar::all(127)), options_);
  } catch (const cv::Exception& e) {
    throw rgbdvio::ConfigError(what + "does not run on a " + std::to_string(options_.input_width) + "x" +
                               std::to_string(options_.input_height) + " input: " + e.what());
  }
  const cv::Mat& out = m.outputs.front();
  if (m.outputs.size() != 1 || out.dims < 2 || out.size[out.dims - 1] != kSsdRow) {
    std::string shape;
    for (int d = 0; d < out.dims; ++d) shape += (d ? "," : "") + std::to_string(out.size[d]);
    throw rgbdvio::ConfigError(what + "gives " + std::to_string(m.outputs.size()) + " output(s), the first [" + shape +
                               "]; DnnDetector decodes one SSD-style output of rows of 7 "
                               "(image_id, class_id, score, x_min, y_min, x_max, y_max)");
  }
}

DnnDetector::~DnnDetector() = default;

std::vector<Detection> DnnDetector::detect(const cv::Mat& bgr, int64_t /*t_ns*/) {
  detail::checkBgrImage(bgr, "DnnDetector::detect");
  Impl& m = *impl_;
  m.run(bgr, options_);
  const cv::Mat& out = m.outputs.front();
  const int rows = static_cast<int>(out.total() / kSsdRow);
  const float* p = out.ptr<float>();
  const float w = static_cast<float>(bgr.cols);
  const float h = static_cast<float>(bgr.rows);
  std::vector<detail::Candidate> candidates;
  for (int r = 0; r < rows; ++r, p += kSsdRow) {
    const float score = p[2];
    const int class_id = static_cast<int>(std::lround(p[1])) - options_.class_id_offset;
    if (!(score >= options_.score_threshold) || class_id < 0) continue;
    if (!options_.class_filter.empty() && std::find(options_.class_filter.begin(), options_.class_filter.end(),
                                                    class_id) == options_.class_filter.end()) {
      continue;
    }
    const float x0 = std::clamp(p[3], 0.0f, 1.0f) * w;
    const float y0 = std::clamp(p[4], 0.0f, 1.0f) * h;
    const float x1 = std::clamp(p[5], 0.0f, 1.0f) * w;
    const float y1 = std::clamp(p[6], 0.0f, 1.0f) * h;
    if (x1 <= x0 || y1 <= y0) continue;
    candidates.push_back({class_id, score, cv::Rect2f(x0, y0, x1 - x0, y1 - y0)});
  }
  return detail::classAwareNms(candidates, options_.score_threshold, options_.nms_iou, options_.max_detections,
                               options_.class_names);
}

}  // namespace wroma
