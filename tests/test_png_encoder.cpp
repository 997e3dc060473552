// The simulator's PNG encoder: every filter and deflate strategy decodes (with OpenCV's libpng
// reader) to exactly the encoded pixels, for every supported image type; bad input is refused.
#include <rgbdvio/error.h>
#include <rgbdvio/sim/png_encoder.h>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using namespace rgbdvio::sim;

// Smooth ramps plus noise, so that every filter meets both predictable and random bytes, and
// values near 0 and the type's maximum (the wrap-around of the byte arithmetic).
cv::Mat testImage(int type, int rows, int cols) {
  cv::Mat image(rows, cols, type);
  cv::RNG rng(7);
  cv::Mat noise(rows, cols, type);
  rng.fill(noise, cv::RNG::UNIFORM, 0, type == CV_16UC1 ? 65536 : 256);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const bool noisy = (r / 4 + c / 5) % 3 == 0;
      if (type == CV_16UC1) {
        image.at<uint16_t>(r, c) = noisy ? noise.at<uint16_t>(r, c) : static_cast<uint16_t>(65535 - 37 * r - 11 * c);
      } else if (type == CV_8UC3) {
        const cv::Vec3b ramp(static_cast<uint8_t>(r * 3), static_cast<uint8_t>(255 - c), static_cast<uint8_t>(r + c));
        image.at<cv::Vec3b>(r, c) = noisy ? noise.at<cv::Vec3b>(r, c) : ramp;
      } else {
        image.at<uint8_t>(r, c) = noisy ? noise.at<uint8_t>(r, c) : static_cast<uint8_t>(r * 7 + c);
      }
    }
  }
  return image;
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(PngEncoder, EveryFilterAndStrategyDecodesToTheSamePixels) {
  const PngFilter filters[] = {PngFilter::kNone, PngFilter::kSub, PngFilter::kUp, PngFilter::kAverage,
                               PngFilter::kPaeth};
  const PngDeflate deflates[] = {PngDeflate::kDefault, PngDeflate::kHuffmanOnly, PngDeflate::kRunLength};
  for (const int type : {CV_8UC1, CV_8UC3, CV_16UC1}) {
    const cv::Mat image = testImage(type, 37, 53);  // odd sizes: no row happens to align
    for (const PngFilter filter : filters) {
      for (const PngDeflate deflate : deflates) {
        for (const int level : {0, 1, 9}) {
          const std::vector<uint8_t> png = encodePng(image, {level, deflate, filter});
          const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
          EXPECT_TRUE(identical(image, decoded)) << "type " << type << " filter " << static_cast<int>(filter)
                                                 << " deflate " << static_cast<int>(deflate) << " level " << level;
        }
      }
    }
  }
}

TEST(PngEncoder, CompressesARenderLikeImageWithTheFastEncodings) {
  const cv::Mat color = testImage(CV_8UC3, 120, 160);
  const cv::Mat depth = testImage(CV_16UC1, 120, 160);
  EXPECT_LT(encodePng(color, fastPngEncoding()).size(), color.total() * 3);
  EXPECT_LT(encodePng(depth, fastPngEncoding()).size(), depth.total() * 2);
  EXPECT_TRUE(identical(depth, cv::imdecode(encodePng(depth, fastPngEncoding()), cv::IMREAD_UNCHANGED)));
}

TEST(PngEncoder, WritesAFileThatImreadLoads) {
  const std::string path = (std::filesystem::temp_directory_path() / "rgbdvio_png_encoder_test.png").string();
  const cv::Mat image = testImage(CV_8UC3, 30, 40);
  writePngFile(path, image, fastPngEncoding());
  EXPECT_TRUE(identical(image, cv::imread(path, cv::IMREAD_UNCHANGED)));
  std::remove(path.c_str());
}

TEST(PngEncoder, RefusesUnsupportedImagesAndUnwritablePaths) {
  EXPECT_THROW(encodePng(cv::Mat(), {}), rgbdvio::InputError);
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_32FC1, cv::Scalar(1.0)), {}), rgbdvio::InputError);
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_8UC4, cv::Scalar(1)), {}), rgbdvio::InputError);
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)), {10, PngDeflate::kDefault, PngFilter::kSub}),
               rgbdvio::InputError);
  try {
    writePngFile("/nonexistent-folder/x.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)), {});
    FAIL() << "no error for an unwritable path";
  } catch (const rgbdvio::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/x.png"), std::string::npos) << e.what();
  }
}

}  // namespace
