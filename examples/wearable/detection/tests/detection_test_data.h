// Where the detector tests find the model and the photographs; each test skips with a message
// when its file is absent (install with .ci/install_deps.sh).
#pragma once

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cstdlib>
#include <fstream>
#include <string>

namespace wroma::test {

inline std::string envOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

inline std::string modelDir() {
  return envOr("WROMA_MODEL_DIR", WROMA_TEST_MODEL_DIR);
}
inline std::string textureDir() {
  return envOr("RGBDVIO_TEXTURE_DIR", WROMA_TEST_TEXTURE_DIR);
}
inline std::string darknetDataDir() {
  return WROMA_TEST_DARKNET_DATA_DIR;
}

inline bool exists(const std::string& path) {
  return std::ifstream(path, std::ios::binary).good();
}

/// Intersection over union of two boxes.
inline float iou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float inter = (a & b).area();
  const float uni = a.area() + b.area() - inter;
  return uni > 0.0f ? inter / uni : 0.0f;
}

/// Box from corners, as measured on the photographs.
inline cv::Rect2f corners(float x0, float y0, float x1, float y1) {
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace wroma::test

#define WROMA_SKIP_UNLESS_FILE(path)                                                                                \
  do {                                                                                                              \
    if (!::wroma::test::exists(path))                                                                               \
      GTEST_SKIP() << (path)                                                                                        \
                   << " is absent (install with .ci/install_deps.sh or examples/wearable/models/fetch_nanodet.sh)"; \
  } while (0)
