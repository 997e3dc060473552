// ShiTomasiDetector against cv::goodFeaturesToTrack: the same corners in the same order, under
// masks like the tracker's, while computing the response on a fraction of the image.
#include <rgbdvio/error.h>
#include <rgbdvio/frontend/shi_tomasi_detector.h>

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace rgbdvio {
namespace {

/// Blurred noise (many weak corners) with a few hard-edged rectangles (strong corners, and
/// equal responses at their mirror-symmetric vertices, which exercises the tie order).
cv::Mat texturedImage(int w, int h, unsigned seed) {
  cv::Mat noise(h, w, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat grey;
  cv::GaussianBlur(noise, grey, cv::Size(0, 0), 2.0);
  for (int i = 0; i < 12; ++i) {
    const cv::Point a(rng.uniform(0, w), rng.uniform(0, h));
    const cv::Point b(a.x + rng.uniform(8, 60), a.y + rng.uniform(8, 60));
    cv::rectangle(grey, a, b, cv::Scalar(rng.uniform(0, 2) * 255), cv::FILLED);
  }
  return grey;
}

/// The tracker's mask: a border, and a disc of radius `radius` around each of `discs` features.
cv::Mat trackerMask(int w, int h, int discs, int radius, unsigned seed) {
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(2, 2, w - 4, h - 4)).setTo(255);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ux(0, w - 1);
  std::uniform_int_distribution<int> uy(0, h - 1);
  for (int i = 0; i < discs; ++i) cv::circle(mask, cv::Point(ux(rng), uy(rng)), radius, cv::Scalar(0), cv::FILLED);
  return mask;
}

std::vector<cv::Point2f> openCvCorners(const cv::Mat& grey, const cv::Mat& mask, int max_corners,
                                       const ShiTomasiOptions& o) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(grey, corners, max_corners, o.quality_level, o.min_distance_px, mask, o.block_size, false);
  return corners;
}

void expectSameCorners(const std::vector<cv::Point2f>& expected, const std::vector<cv::Point2f>& actual,
                       const std::string& what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(expected[i], actual[i]) << what << ", corner " << i;
  }
}

TEST(ShiTomasiDetector, FindsGoodFeaturesToTracksCornersInItsOrderUnderTrackerMasks) {
  struct Case {
    ShiTomasiOptions options;
    int max_corners;
    int discs;
  };
  std::vector<Case> cases;
  cases.push_back({ShiTomasiOptions{0.01, 30.0, 3, 32}, 30, 130});  // the tracker's topping up
  cases.push_back({ShiTomasiOptions{0.01, 30.0, 3, 32}, 150, 0});   // the first frame
  cases.push_back({ShiTomasiOptions{0.05, 10.0, 5, 17}, 0, 60});    // no limit, odd tiles, 5×5 tensor
  cases.push_back({ShiTomasiOptions{0.2, 0.5, 3, 8}, 40, 200});     // no distance rule, small tiles
  cases.push_back({ShiTomasiOptions{0.01, 30.0, 7, 64}, 25, 145});  // a nearly full mask
  int compared = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const int w = seed % 2 ? 640 : 203;  // 203×157: tiles that do not divide the image
    const int h = seed % 2 ? 480 : 157;
    const cv::Mat grey = texturedImage(w, h, seed);
    for (size_t k = 0; k < cases.size(); ++k) {
      const Case& c = cases[k];
      const cv::Mat mask = trackerMask(w, h, c.discs * w * h / (640 * 480), 30, seed * 31 + static_cast<unsigned>(k));
      ShiTomasiDetector detector(c.options);
      std::vector<cv::Point2f> corners;
      detector.detect(grey, mask, c.max_corners, corners);
      const std::vector<cv::Point2f> expected = openCvCorners(grey, mask, c.max_corners, c.options);
      EXPECT_FALSE(expected.empty());
      expectSameCorners(expected, corners, "seed " + std::to_string(seed) + ", case " + std::to_string(k));
      ++compared;
    }
  }
  EXPECT_EQ(compared, 20);
}

TEST(ShiTomasiDetector, ComputesTheResponseOnlyWhereTheMaskIsOpen) {
  const cv::Mat grey = texturedImage(640, 480, 7);
  ShiTomasiDetector detector;
  std::vector<cv::Point2f> corners;

  // No mask: the whole image, and OpenCV's answer without a mask.
  detector.detect(grey, cv::Mat(), 150, corners);
  EXPECT_DOUBLE_EQ(detector.lastComputedFraction(), 1.0);
  expectSameCorners(openCvCorners(grey, cv::Mat(), 150, ShiTomasiOptions{}), corners, "no mask");

  // One open quarter: about a quarter computed (its tiles and their margins), corners only there.
  cv::Mat quarter(480, 640, CV_8UC1, cv::Scalar(0));
  quarter(cv::Rect(320, 240, 320, 240)).setTo(255);
  detector.detect(grey, quarter, 150, corners);
  EXPECT_GT(detector.lastComputedFraction(), 0.25);
  EXPECT_LT(detector.lastComputedFraction(), 0.28);
  ASSERT_FALSE(corners.empty());
  for (const cv::Point2f& c : corners) {
    EXPECT_GE(c.x, 320.0f);
    EXPECT_GE(c.y, 240.0f);
  }
  expectSameCorners(openCvCorners(grey, quarter, 150, ShiTomasiOptions{}), corners, "quarter");

  // Everything masked: nothing computed, nothing found.
  const cv::Mat closed(480, 640, CV_8UC1, cv::Scalar(0));
  detector.detect(grey, closed, 150, corners);
  EXPECT_TRUE(corners.empty());
  EXPECT_DOUBLE_EQ(detector.lastComputedFraction(), 0.0);

  // A blank image has no corner to find.
  detector.detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)), cv::Mat(), 150, corners);
  EXPECT_TRUE(corners.empty());
}

TEST(ShiTomasiDetector, RejectsBadImagesMasksAndOptions) {
  ShiTomasiDetector detector;
  std::vector<cv::Point2f> corners;
  const cv::Mat grey = texturedImage(64, 48, 3);
  EXPECT_THROW(detector.detect(cv::Mat(), cv::Mat(), 10, corners), InputError);
  EXPECT_THROW(detector.detect(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(0)), cv::Mat(), 10, corners), InputError);
  EXPECT_THROW(detector.detect(grey, cv::Mat(47, 64, CV_8UC1, cv::Scalar(255)), 10, corners), InputError);
  EXPECT_THROW(detector.detect(grey, cv::Mat(48, 64, CV_32FC1, cv::Scalar(1)), 10, corners), InputError);
  EXPECT_THROW(detector.detect(grey, cv::Mat(), -1, corners), InputError);
  EXPECT_THROW(ShiTomasiDetector(ShiTomasiOptions{0.0, 30.0, 3, 32}), ConfigError);
  EXPECT_THROW(ShiTomasiDetector(ShiTomasiOptions{0.01, -1.0, 3, 32}), ConfigError);
  EXPECT_THROW(ShiTomasiDetector(ShiTomasiOptions{0.01, 30.0, 4, 32}), ConfigError);
  EXPECT_THROW(ShiTomasiDetector(ShiTomasiOptions{0.01, 30.0, 3, 2}), ConfigError);
  EXPECT_THROW(ShiTomasiDetector(ShiTomasiOptions{0.01, 30.0, 33, 32}), ConfigError);
  // An image too small for a block and its border has no corner, and no error.
  detector.detect(texturedImage(64, 48, 3)(cv::Rect(0, 0, 4, 4)).clone(), cv::Mat(), 10, corners);
  EXPECT_TRUE(corners.empty());
}

}  // namespace
}  // namespace rgbdvio
