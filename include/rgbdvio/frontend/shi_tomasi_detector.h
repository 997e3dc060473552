// Shi-Tomasi corners (paper section V), the corners cv::goodFeaturesToTrack finds, with the
// corner response computed only where the mask lets new corners in.
//
// cv::goodFeaturesToTrack computes the minimum-eigenvalue response over the whole image, and
// that is most of its cost, yet the front end masks a disc around every tracked feature: with
// 150 tracks 30 px apart, most of a VGA image is masked when the tracker tops up. This detector
// computes the response (in integers, exactly but for its last square root and division) in
// the mask's unmasked tiles and the pixel around them only, and then follows
// goodFeaturesToTrack step by step: the quality threshold relative to the best response under
// the mask, 3×3 non-maximum suppression, the strongest first, and the minimum distance between
// new corners. Its corners are goodFeaturesToTrack's, in the same order, unless float rounding
// reorders two nearly equal responses (tests/test_shi_tomasi_detector.cpp compares them in 20
// cases; they agree in all).
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <cstdint>
#include <vector>

namespace rgbdvio {

struct ShiTomasiOptions {
  double quality_level = 0.01;    ///< a corner's response relative to the best one under the mask, (0, 1]
  double min_distance_px = 30.0;  ///< minimum distance between two new corners, pixels (≥ 0)
  int block_size = 3;             ///< window of the structure tensor, pixels (odd, 1..31)
  /// Side of the tiles the mask is scanned in. Smaller tiles skip more of a masked image, and
  /// cost a scan of the mask each and a pixel's margin around each run of them.
  int tile_px = 16;
};

class ShiTomasiDetector {
 public:
  explicit ShiTomasiDetector(const ShiTomasiOptions& options = {});

  /// Up to max_corners corners of the CV_8UC1 image `grey`, strongest first, where the CV_8UC1
  /// `mask` (the image's size; empty: everywhere) is nonzero. Throws InputError on other types
  /// or sizes, or max_corners < 0 (0: no limit, as in OpenCV).
  void detect(const cv::Mat& grey, const cv::Mat& mask, int max_corners, std::vector<cv::Point2f>& corners);

  /// The fraction of the image's pixels whose response the last detect() computed (the open
  /// tiles and the pixel around them), for benchmarks.
  double lastComputedFraction() const { return last_computed_fraction_; }

 private:
  void computeResponse(const cv::Mat& grey, const cv::Rect& region);

  ShiTomasiOptions options_;
  // Scratch, reused from call to call (the front end detects in about a third of its frames).
  cv::Mat response_;                      ///< the image's size; valid on the active tiles and a 1-px ring around them
  cv::Mat padded_;                        ///< the image around one region, mirrored beyond its edges
  std::vector<int32_t> gxx_, gxy_, gyy_;  ///< gradient products on the region ± block_size/2
  std::vector<int32_t> row_sums_;         ///< their sums along rows, three planes
  std::vector<int32_t> column_sums_;      ///< one row of the block sums, three planes
  cv::Mat all_set_mask_;                  ///< used when the caller gives no mask
  std::vector<cv::Rect> runs_;
  std::vector<uint64_t> candidates_;  ///< (response bits << 32) | pixel offset: sorts as OpenCV orders
  std::vector<std::vector<cv::Point2f>> grid_;
  double last_computed_fraction_ = 0.0;
};

}  // namespace rgbdvio
