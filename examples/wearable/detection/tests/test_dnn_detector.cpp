// DnnDetector's SSD-style decoding end to end through cv::dnn: a Caffe network written by the
// test passes channel 0 of its input through a Slice layer, so the "image" pixels are the SSD
// rows [image_id, class_id, score, x_min, y_min, x_max, y_max] the decoder receives.
#include <gtest/gtest.h>

#include <rgbdvio/error.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "detection_test_data.h"
#include "wroma/dnn_detector.h"

namespace wroma {
namespace {

namespace fs = std::filesystem;

/// A prototxt whose output is channel 0 of a 1x3xROWSxCOLS input.
std::string writeSliceNet(const fs::path& dir, int rows, int cols) {
  fs::create_directories(dir);
  const fs::path path = dir / ("slice_" + std::to_string(rows) + "x" + std::to_string(cols) + ".prototxt");
  std::ofstream(path) << "name: \"ssd_rows\"\n"
                      << "input: \"data\"\n"
                      << "input_shape { dim: 1 dim: 3 dim: " << rows << " dim: " << cols << " }\n"
                      << "layer { name: \"detection_out\" type: \"Slice\" bottom: \"data\" top: \"detection_out\"\n"
                      << "        top: \"unused\" slice_param { axis: 1 slice_point: 1 } }\n";
  return path.string();
}

fs::path scratchDir() {
  return fs::temp_directory_path() / ("wroma_test_dnn_" + std::to_string(::getpid()));
}

/// One image row per SSD row; every value v is stored as the pixel 10 v (the options' scale
/// 0.1 undoes it), so values are multiples of 0.1.
cv::Mat rowsImage(const std::vector<std::array<float, 7>>& rows) {
  cv::Mat image(static_cast<int>(rows.size()), 7, CV_8UC3);
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < 7; ++c) {
      const auto v = static_cast<uchar>(std::lround(rows[r][c] * 10.0f));
      image.at<cv::Vec3b>(r, c) = cv::Vec3b(v, v, v);
    }
  }
  return image;
}

DnnDetectorOptions fixtureOptions(const std::string& model, int rows) {
  DnnDetectorOptions o;
  o.model_path = model;
  o.input_width = 7;
  o.input_height = rows;
  o.scale = 0.1;
  o.mean = {0.0, 0.0, 0.0};
  o.swap_rb = false;
  o.score_threshold = 0.5f;
  o.nms_iou = 0.5f;
  o.class_names = {"background", "a", "b", "c", "d", "e"};
  return o;
}

TEST(DnnDetector, DecodesSsdRowsWithThresholdAndClassAwareNms) {
  const std::vector<std::array<float, 7>> rows = {
      {0, 3, 0.9f, 0.1f, 0.2f, 0.5f, 0.6f},  // kept
      {0, 3, 0.7f, 0.1f, 0.2f, 0.5f, 0.7f},  // same class, IoU 0.8 with the first: suppressed
      {0, 5, 0.8f, 0.1f, 0.2f, 0.5f, 0.6f},  // same box, other class: kept
      {0, 2, 0.2f, 0.6f, 0.6f, 0.9f, 0.9f},  // below the score threshold
      {0, 4, 0.6f, 0.6f, 0.1f, 0.9f, 0.4f},  // kept
  };
  const int n = static_cast<int>(rows.size());
  DnnDetector detector(fixtureOptions(writeSliceNet(scratchDir(), n, 7), n));
  const cv::Mat image = rowsImage(rows);
  const std::vector<Detection> dets = detector.detect(image, 0);
  ASSERT_EQ(dets.size(), 3u);
  EXPECT_EQ(dets[0].class_id, 3);
  EXPECT_EQ(dets[0].label, "c");
  EXPECT_NEAR(dets[0].score, 0.9f, 1e-5f);
  // Normalised corners times the image size (7 x 5 pixels).
  EXPECT_NEAR(dets[0].box.x, 0.1f * 7, 1e-4f);
  EXPECT_NEAR(dets[0].box.y, 0.2f * n, 1e-4f);
  EXPECT_NEAR(dets[0].box.width, 0.4f * 7, 1e-4f);
  EXPECT_NEAR(dets[0].box.height, 0.4f * n, 1e-4f);
  EXPECT_EQ(dets[1].class_id, 5);
  EXPECT_EQ(dets[2].class_id, 4);
  EXPECT_NEAR(dets[2].box.x, 0.6f * 7, 1e-4f);

  // The same network with a background class 0 removed, and a filter.
  DnnDetectorOptions shifted = fixtureOptions(writeSliceNet(scratchDir(), n, 7), n);
  shifted.class_id_offset = 1;
  shifted.class_filter = {2};  // the model's class 3
  const std::vector<Detection> only = DnnDetector(shifted).detect(image, 0);
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0].class_id, 2);
  std::error_code ec;
  fs::remove_all(scratchDir(), ec);
}

TEST(DnnDetector, OptionsFromAYamlFileDriveTheSameDecoding) {
  const fs::path dir = scratchDir() / "yaml";
  const int n = 2;
  writeSliceNet(dir, n, 7);
  const fs::path yaml = dir / "detector.yaml";
  std::ofstream(yaml) << "%YAML:1.0\n"
                      << "model_path: slice_2x7.prototxt\n"  // relative to the YAML file
                      << "input_width: 7\ninput_height: 2\nscale: 0.1\nmean: [0, 0, 0]\nswap_rb: 0\n"
                      << "score_threshold: 0.5\nnms_iou: 0.5\nmax_detections: 5\nclass_id_offset: 1\n"
                      << "class_names: [cat, dog, cup]\nclass_filter: [2]\n";
  const DnnDetectorOptions o = readDnnDetectorOptions(yaml.string());
  EXPECT_EQ(o.model_path, (dir / "slice_2x7.prototxt").string());
  EXPECT_EQ(o.class_id_offset, 1);
  EXPECT_EQ(o.class_names.size(), 3u);
  const cv::Mat image = rowsImage({{0, 3, 0.9f, 0.1f, 0.1f, 0.4f, 0.5f}, {0, 2, 0.8f, 0.5f, 0.5f, 0.9f, 0.9f}});
  const std::vector<Detection> dets = DnnDetector(o).detect(image, 0);
  ASSERT_EQ(dets.size(), 1u);  // model class 3 -> 2 "cup" passes the filter, model class 2 -> 1 does not
  EXPECT_EQ(dets[0].label, "cup");

  std::ofstream(dir / "typo.yaml") << "%YAML:1.0\nmodel_path: x.onnx\nscore_treshold: 0.5\n";
  try {
    readDnnDetectorOptions((dir / "typo.yaml").string());
    ADD_FAILURE() << "a misspelt key was accepted";
  } catch (const rgbdvio::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("score_treshold"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "type.yaml") << "%YAML:1.0\nmodel_path: x.onnx\ninput_width: wide\n";
  EXPECT_THROW(readDnnDetectorOptions((dir / "type.yaml").string()), rgbdvio::ConfigError);
  EXPECT_THROW(readDnnDetectorOptions((dir / "absent.yaml").string()), rgbdvio::ConfigError);
  std::error_code ec;
  fs::remove_all(scratchDir(), ec);
}

TEST(DnnDetector, OutputThatIsNotRowsOfSevenIsAClearConfigError) {
  DnnDetectorOptions o = fixtureOptions(writeSliceNet(scratchDir(), 4, 6), 4);
  o.input_width = 6;
  try {
    DnnDetector detector(o);
    FAIL() << "accepted rows of 6";
  } catch (const rgbdvio::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("rows of 7"), std::string::npos) << e.what();
  }
  std::error_code ec;
  fs::remove_all(scratchDir(), ec);
}

TEST(DnnDetector, MissingModelAndBadOptionsAreClearConfigErrors) {
  DnnDetectorOptions o;
  o.model_path = "/nonexistent/ssd.onnx";
  try {
    DnnDetector detector(o);
    FAIL() << "constructed from a missing file";
  } catch (const rgbdvio::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ssd.onnx"), std::string::npos) << e.what();
  }
  o.input_width = 0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o.input_width = 300;
  o.scale = 0.0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
}

}  // namespace
}  // namespace wroma
