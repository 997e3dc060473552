// NanoDetDetector on the converted NanoDet: the ONNX file against the TF.js reference outputs,
// the cup and other objects on real photographs, nothing on object-free textures, clear errors
// on bad configuration.
#include <gtest/gtest.h>

#include <rgbdvio/error.h>

#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include "detection_test_data.h"
#include "wroma/nanodet_detector.h"

namespace wroma {
namespace {

using test::corners;
using test::iou;

std::string modelPath() {
  return test::modelDir() + "/nanodet.onnx";
}

struct RefTensor {
  std::string name;
  std::vector<int> dims;
  std::vector<float> data;
};

/// Reads nanodet_reference.bin as written by models/tfjs_reference.js.
std::vector<RefTensor> readReference(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  size_t pos = 0;
  auto u32 = [&]() {
    uint32_t v = 0;
    if (pos + 4 > bytes.size()) throw std::runtime_error(path + ": truncated");
    std::memcpy(&v, bytes.data() + pos, 4);
    pos += 4;
    return v;
  };
  if (bytes.size() < 12 || std::memcmp(bytes.data(), "WRREF1\0\0", 8) != 0)
    throw std::runtime_error(path + ": bad magic");
  pos = 8;
  std::vector<RefTensor> tensors(u32());
  for (RefTensor& t : tensors) {
    const uint32_t len = u32();
    t.name.assign(bytes.data() + pos, len);
    pos += len;
    t.dims.resize(u32());
    size_t count = 1;
    for (int& d : t.dims) count *= (d = static_cast<int>(u32()));
    if (pos + 4 * count > bytes.size()) throw std::runtime_error(path + ": truncated data");
    t.data.resize(count);
    std::memcpy(t.data.data(), bytes.data() + pos, 4 * count);
    pos += 4 * count;
  }
  return tensors;
}

TEST(NanoDetReference, OnnxThroughCvDnnMatchesTfjsOutputs) {
  const std::string ref_path = test::modelDir() + "/nanodet_reference.bin";
  WROMA_SKIP_UNLESS_FILE(modelPath());
  WROMA_SKIP_UNLESS_FILE(ref_path);
  const std::vector<RefTensor> ref = readReference(ref_path);
  ASSERT_EQ(ref.size(), 7u) << "one input and six outputs (scores and boxes per stride)";

  cv::dnn::Net net = cv::dnn::readNetFromONNX(modelPath());
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  const cv::Mat input(static_cast<int>(ref[0].dims.size()), ref[0].dims.data(), CV_32F,
                      const_cast<float*>(ref[0].data.data()));
  net.setInput(input, ref[0].name);
  std::vector<std::string> names;
  for (size_t k = 1; k < ref.size(); ++k) names.push_back(ref[k].name);
  std::vector<cv::Mat> outs;
  net.forward(outs, names);

  double worst = 0.0;
  for (size_t k = 1; k < ref.size(); ++k) {
    const cv::Mat& got = outs[k - 1];
    ASSERT_EQ(got.total(), ref[k].data.size()) << ref[k].name;
    const cv::Mat expected(1, static_cast<int>(ref[k].data.size()), CV_32F, const_cast<float*>(ref[k].data.data()));
    const double err = cv::norm(got.reshape(1, 1), expected, cv::NORM_INF);
    worst = std::max(worst, err);
    RecordProperty(ref[k].name + "_max_abs_error", std::to_string(err));
  }
  // Both sides run the same float32 weights (dequantized from the file's float16); only the
  // summation order differs, so the box logits (|x| < 5) agree to ~1e-5. The measured figure
  // is 5.7e-6 (docs/detection.md); 1e-4 leaves headroom for other CPUs' kernels.
  EXPECT_LT(worst, 1e-4);
  std::cout << "[ reference ] max |cv::dnn - tfjs| over all outputs = " << worst << "\n";
}

/// The best detection of `class_id`, or nullptr.
const Detection* best(const std::vector<Detection>& dets, int class_id) {
  for (const Detection& d : dets) {
    if (d.class_id == class_id) return &d;  // detect() returns best first
  }
  return nullptr;
}

void print(const std::string& what, const std::vector<Detection>& dets) {
  for (const Detection& d : dets) {
    std::cout << "[ " << what << " ] " << d.label << " (" << d.class_id << ") " << d.score << " [" << d.box.x << ", "
              << d.box.y << ", " << d.box.x + d.box.width << ", " << d.box.y + d.box.height << "]\n";
  }
}

TEST(NanoDetDetector, FindsTheCupInSkimageCoffeePhoto) {
  const std::string photo = test::textureDir() + "/coffee.png";
  WROMA_SKIP_UNLESS_FILE(modelPath());
  WROMA_SKIP_UNLESS_FILE(photo);
  NanoDetDetector detector;
  const cv::Mat image = cv::imread(photo, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const std::vector<Detection> dets = detector.detect(image, 0);
  print("coffee.png", dets);
  const Detection* cup = best(dets, 41);
  ASSERT_NE(cup, nullptr) << "no cup (41) in coffee.png";
  EXPECT_EQ(cup->label, "cup");
  EXPECT_EQ(dets.front().class_id, 41) << "the cup is the most confident detection";
  // The cup with its handle, measured on the 600x400 photo: x 172..406, y 18..306. The network
  // draws the box down to the saucer's rim (y ~ 398), hence IoU ~ 0.6 rather than ~0.9.
  const float overlap = iou(cup->box, corners(172, 18, 406, 306));
  std::cout << "[ coffee.png ] cup IoU with the measured box = " << overlap << "\n";
  EXPECT_GT(overlap, 0.5f);
}

TEST(NanoDetDetector, LetterboxMapsTheCupBackToImagePixels) {
  // Aspect-preserving input (600x400 -> 416x277 plus padding): a different network input, so a
  // different score, but the box must come back in the photo's pixels around the same cup.
  const std::string photo = test::textureDir() + "/coffee.png";
  WROMA_SKIP_UNLESS_FILE(modelPath());
  WROMA_SKIP_UNLESS_FILE(photo);
  NanoDetOptions options;
  options.letterbox = true;
  options.class_filter = {41};
  options.score_threshold = 0.2f;
  const std::vector<Detection> dets = NanoDetDetector(options).detect(cv::imread(photo, cv::IMREAD_COLOR), 0);
  print("coffee.png letterbox", dets);
  ASSERT_FALSE(dets.empty());
  // Two cup boxes score within 0.003 of each other here (the cup, and the whole table top), so
  // the check is that one of them is the cup, not which ranks first.
  float best_overlap = 0.0f;
  for (const Detection& d : dets) best_overlap = std::max(best_overlap, iou(d.box, corners(172, 18, 406, 306)));
  EXPECT_GT(best_overlap, 0.6f);
}

TEST(NanoDetDetector, RgbOver255NormalisationRanksSomethingElseAboveTheCup) {
  // The human library feeds this model RGB/255 (and then ignores class 61, "toilet"); NanoDet's
  // training normalisation, BGR (x - mean) / std, ranks the cup first (the test above); RGB/255
  // ranks a "toilet" (0.58) above the cup (0.38) on the same photo.
  const std::string photo = test::textureDir() + "/coffee.png";
  WROMA_SKIP_UNLESS_FILE(modelPath());
  WROMA_SKIP_UNLESS_FILE(photo);
  const cv::Mat image = cv::imread(photo, cv::IMREAD_COLOR);
  NanoDetOptions rgb01;
  rgb01.swap_rb = true;
  rgb01.mean = {0.0f, 0.0f, 0.0f};
  rgb01.stddev = {255.0f, 255.0f, 255.0f};
  rgb01.score_threshold = 0.2f;
  const std::vector<Detection> dets = NanoDetDetector(rgb01).detect(image, 0);
  print("coffee.png RGB/255", dets);
  ASSERT_FALSE(dets.empty());
  EXPECT_NE(dets.front().class_id, 41)
      << "RGB/255 found the cup first: the default normalisation should be re-examined";
}

TEST(NanoDetDetector, FindsBicycleAndDogInDarknetDogPhoto) {
  const std::string photo = test::darknetDataDir() + "/dog.jpg";
  WROMA_SKIP_UNLESS_FILE(modelPath());
  WROMA_SKIP_UNLESS_FILE(photo);
  NanoDetDetector detector;
  const std::vector<Detection> dets = detector.detect(cv::imread(photo, cv::IMREAD_COLOR), 0);
  print("dog.jpg", dets);
  // Measured on the 768x576 photo: the bicycle's wheels, saddle and bars x 126..566, y 136..418;
  // the sitting dog x 133..310, y 222..540; the pickup truck behind x 466..690, y 75..168.
  const Detection* bicycle = best(dets, 1);
  const Detection* dog = best(dets, 16);
  const Detection* truck = best(dets, 7);
  ASSERT_NE(bicycle, nullptr);
  ASSERT_NE(dog, nullptr);
  ASSERT_NE(truck, nullptr);
  EXPECT_GT(iou(bicycle->box, corners(126, 136, 566, 418)), 0.8f);
  EXPECT_GT(iou(dog->box, corners(133, 222, 310, 540)), 0.6f);
  EXPECT_GT(iou(truck->box, corners(466, 75, 690, 168)), 0.6f);
  // Class-aware NMS leaves one box per object: no second bicycle or dog overlapping the first.
  for (const Detection& d : dets) {
    if (&d != bicycle && d.class_id == 1) {
      EXPECT_LT(iou(d.box, bicycle->box), 0.5f);
    }
    if (&d != dog && d.class_id == 16) {
      EXPECT_LT(iou(d.box, dog->box), 0.5f);
    }
  }
  for (const Detection& d : dets) {
    EXPECT_NE(d.class_id, 41) << "no cup in dog.jpg";
    EXPECT_NE(d.class_id, 45) << "no bowl in dog.jpg";
  }
}

TEST(NanoDetDetector, ClassFilterKeepsOnlyTheAskedClasses) {
  const std::string photo = test::darknetDataDir() + "/dog.jpg";
  WROMA_SKIP_UNLESS_FILE(modelPath());
  WROMA_SKIP_UNLESS_FILE(photo);
  NanoDetOptions options;
  options.class_filter = {16};
  NanoDetDetector detector(options);
  const std::vector<Detection> dets = detector.detect(cv::imread(photo, cv::IMREAD_COLOR), 0);
  ASSERT_FALSE(dets.empty());
  for (const Detection& d : dets) EXPECT_EQ(d.class_id, 16);
}

TEST(NanoDetDetector, NoConfidentDetectionOnObjectFreeImages) {
  WROMA_SKIP_UNLESS_FILE(modelPath());
  NanoDetDetector detector;
  // A flat grey frame and a smooth gradient: nothing to find.
  cv::Mat grey(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  EXPECT_TRUE(detector.detect(grey, 0).empty());
  cv::Mat gradient(480, 640, CV_8UC3);
  for (int y = 0; y < gradient.rows; ++y) {
    for (int x = 0; x < gradient.cols; ++x) gradient.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 255 / 639, y * 255 / 479, 90);
  }
  EXPECT_TRUE(detector.detect(gradient, 0).empty());
  // Photographs of bare surfaces (scikit-image's brick wall and gravel).
  for (const char* name : {"brick.png", "gravel.png"}) {
    const std::string photo = test::textureDir() + "/" + name;
    if (!test::exists(photo)) continue;
    const cv::Mat image = cv::imread(photo, cv::IMREAD_COLOR);
    const std::vector<Detection> dets = detector.detect(image, 0);
    print(name, dets);
    EXPECT_TRUE(dets.empty()) << name;
  }
}

TEST(NanoDetDetector, MissingModelFileIsAClearConfigError) {
  NanoDetOptions options;
  options.model_path = "/nonexistent/dir/nanodet.onnx";
  try {
    NanoDetDetector detector(options);
    FAIL() << "constructed from a missing file";
  } catch (const rgbdvio::ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("/nonexistent/dir/nanodet.onnx"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fetch_nanodet.sh"), std::string::npos) << msg;
  }
}

TEST(NanoDetDetector, WrongInputSizeIsAClearConfigError) {
  WROMA_SKIP_UNLESS_FILE(modelPath());
  NanoDetOptions options;
  options.input_width = 320;
  options.input_height = 320;
  try {
    NanoDetDetector detector(options);
    FAIL() << "a 416x416 network accepted a 320x320 configuration";
  } catch (const rgbdvio::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("320x320"), std::string::npos) << e.what();
  }
  options.input_width = 400;  // not a multiple of stride 32
  EXPECT_THROW(options.validate(), rgbdvio::ConfigError);
}

TEST(NanoDetOptions, ValidateRejectsOutOfRangeFields) {
  NanoDetOptions o;
  o.model_path = "x.onnx";
  EXPECT_NO_THROW(o.validate());
  auto rejects = [](NanoDetOptions bad, const std::string& field) {
    try {
      bad.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const rgbdvio::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  NanoDetOptions bad = o;
  bad.score_threshold = 0.0f;
  rejects(bad, "score_threshold");
  bad = o;
  bad.nms_iou = 1.5f;
  rejects(bad, "nms_iou");
  bad = o;
  bad.class_filter = {80};
  rejects(bad, "class_filter");
  bad = o;
  bad.stddev[1] = 0.0f;
  rejects(bad, "stddev");
  bad = o;
  bad.model_path.clear();
  rejects(bad, "model_path");
}

TEST(NanoDetDetector, RejectsNonBgrImages) {
  WROMA_SKIP_UNLESS_FILE(modelPath());
  NanoDetDetector detector;
  EXPECT_THROW(detector.detect(cv::Mat(), 0), rgbdvio::InputError);
  EXPECT_THROW(detector.detect(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), 0), rgbdvio::InputError);
}

}  // namespace
}  // namespace wroma
