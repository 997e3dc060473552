// 256-bit ORB (rotated BRIEF) descriptors at given pixels, so that a landmark seen long ago can
// be recognised when the camera returns to it (map reuse, estimator/keyframe_map.h). The KLT
// front end tracks without descriptors; only keyframes are described.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace rgbdvio {

using BinaryDescriptor = std::array<uint64_t, 4>;

inline int hammingDistance(const BinaryDescriptor& a, const BinaryDescriptor& b) {
  int d = 0;
  for (size_t k = 0; k < a.size(); ++k) d += __builtin_popcountll(a[k] ^ b[k]);
  return d;
}

struct DescribedPixel {
  size_t index = 0;  ///< position in the input list
  BinaryDescriptor descriptor{};
};

/// ORB descriptors of a grey CV_8UC1 image at `uv` (pixels), every patch turned by
/// `patch_angle_deg` (ORB's keypoint angle). Giving every keypoint of an image the same angle,
/// that of gravity in the image, makes the descriptors invariant to the camera's roll without
/// ORB's per-patch orientation, which is noisier. Pixels too close to the border to be
/// described (ORB's 31-px patch) are left out. Throws InputError on a wrong image type.
std::vector<DescribedPixel> describePixels(const cv::Mat& grey, const std::vector<Eigen::Vector2d>& uv,
                                           double patch_angle_deg);

}  // namespace rgbdvio
