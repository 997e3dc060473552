#include "dnn_util.h"

#include <rgbdvio/error.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>

namespace wroma {

const std::vector<std::string>& cocoClassNames() {
  static const std::vector<std::string> names = {
      "person",         "bicycle",    "car",           "motorcycle",    "airplane",     "bus",           "train",
      "truck",          "boat",       "traffic light", "fire hydrant",  "stop sign",    "parking meter", "bench",
      "bird",           "cat",        "dog",           "horse",         "sheep",        "cow",           "elephant",
      "bear",           "zebra",      "giraffe",       "backpack",      "umbrella",     "handbag",       "tie",
      "suitcase",       "frisbee",    "skis",          "snowboard",     "sports ball",  "kite",          "baseball bat",
      "baseball glove", "skateboard", "surfboard",     "tennis racket", "bottle",       "wine glass",    "cup",
      "fork",           "knife",      "spoon",         "bowl",          "banana",       "apple",         "sandwich",
      "orange",         "broccoli",   "carrot",        "hot dog",       "pizza",        "donut",         "cake",
      "chair",          "couch",      "potted plant",  "bed",           "dining table", "toilet",        "tv",
      "laptop",         "mouse",      "remote",        "keyboard",      "cell phone",   "microwave",     "oven",
      "toaster",        "sink",       "refrigerator",  "book",          "clock",        "vase",          "scissors",
      "teddy bear",     "hair drier", "toothbrush"};
  return names;
}

std::string defaultModelDir() {
  if (const char* dir = std::getenv("WROMA_MODEL_DIR"); dir != nullptr && *dir != '\0') return dir;
#ifdef WROMA_DEFAULT_MODEL_DIR
  return WROMA_DEFAULT_MODEL_DIR;
#else
  return "/usr/local/share/rgbdvio/models";
#endif
}

namespace detail {

namespace {

bool readable(const std::string& path) {
  return std::ifstream(path, std::ios::binary).good();
}

}  // namespace

cv::dnn::Net loadNet(const std::string& what, const std::string& model_path, const std::string& config_path,
                     DnnBackend backend, DnnTarget target) {
  if (!readable(model_path)) {
    throw rgbdvio::ConfigError(what + ": model file '" + model_path + "' is missing or unreadable" +
                               (model_path.find("nanodet") != std::string::npos
                                    ? " (install it with examples/wearable/models/fetch_nanodet.sh)"
                                    : ""));
  }
  if (!config_path.empty() && !readable(config_path)) {
    throw rgbdvio::ConfigError(what + ": config file '" + config_path + "' is missing or unreadable");
  }
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNet(model_path, config_path);
  } catch (const cv::Exception& e) {
    throw rgbdvio::ConfigError(what + ": cv::dnn cannot read '" + model_path + "': " + e.what());
  }
  if (net.empty()) throw rgbdvio::ConfigError(what + ": cv::dnn read an empty network from '" + model_path + "'");
  net.setPreferableBackend(backend == DnnBackend::kOpenCv ? cv::dnn::DNN_BACKEND_OPENCV : cv::dnn::DNN_BACKEND_DEFAULT);
  switch (target) {
    case DnnTarget::kCpu:
      net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
      break;
    case DnnTarget::kOpenCl:
      net.setPreferableTarget(cv::dnn::DNN_TARGET_OPENCL);
      break;
    case DnnTarget::kOpenClFp16:
      net.setPreferableTarget(cv::dnn::DNN_TARGET_OPENCL_FP16);
      break;
  }
  return net;
}

std::vector<Detection> classAwareNms(const std::vector<Candidate>& candidates, float score_threshold, float nms_iou,
                                     int max_detections, const std::vector<std::string>& class_names) {
  std::map<int, std::vector<int>> by_class;
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) by_class[candidates[i].class_id].push_back(i);

  std::vector<Detection> kept;
  std::vector<cv::Rect2d> boxes;
  std::vector<float> scores;
  std::vector<int> keep;
  for (const auto& [class_id, members] : by_class) {
    boxes.clear();
    scores.clear();
    for (int i : members) {
      boxes.emplace_back(candidates[i].box);
      scores.push_back(candidates[i].score);
    }
    cv::dnn::NMSBoxes(boxes, scores, score_threshold, nms_iou, keep);
    for (int k : keep) {
      const Candidate& c = candidates[members[k]];
      Detection d;
      d.class_id = c.class_id;
      d.label = c.class_id >= 0 && c.class_id < static_cast<int>(class_names.size()) ? class_names[c.class_id]
                                                                                     : std::to_string(c.class_id);
      d.score = c.score;
      d.box = c.box;
      kept.push_back(std::move(d));
    }
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  if (static_cast<int>(kept.size()) > max_detections) kept.resize(max_detections);
  return kept;
}

void checkBgrImage(const cv::Mat& bgr, const std::string& who) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw rgbdvio::InputError(who + ": expected a non-empty 8-bit 3-channel BGR image, got " +
                              (bgr.empty() ? std::string("an empty one") : "type " + cv::typeToString(bgr.type())));
  }
}

}  // namespace detail
}  // namespace wroma
