#include <rgbdvio/frontend/binary_descriptor.h>

#include <rgbdvio/error.h>

#include <opencv2/features2d.hpp>

#include <cstring>

namespace rgbdvio {

std::vector<DescribedPixel> describePixels(const cv::Mat& grey, const std::vector<Eigen::Vector2d>& uv,
                                           double patch_angle_deg) {
  if (grey.empty() || grey.type() != CV_8UC1) {
    throw InputError("describePixels: a non-empty CV_8UC1 image is needed");
  }
  constexpr int kPatch = 31;
  // One level, no detection: only compute() is used, on the pixels given.
  static thread_local cv::Ptr<cv::ORB> orb = cv::ORB::create(1, 1.2f, 1, kPatch, 0, 2, cv::ORB::HARRIS_SCORE, kPatch);
  std::vector<cv::KeyPoint> keypoints;
  keypoints.reserve(uv.size());
  for (size_t k = 0; k < uv.size(); ++k) {
    cv::KeyPoint kp(static_cast<float>(uv[k].x()), static_cast<float>(uv[k].y()), static_cast<float>(kPatch),
                    static_cast<float>(patch_angle_deg), 0.f, 0, static_cast<int>(k));
    keypoints.push_back(kp);
  }
  cv::Mat descriptors;
  orb->compute(grey, keypoints, descriptors);
  std::vector<DescribedPixel> out;
  out.reserve(keypoints.size());
  for (int r = 0; r < descriptors.rows; ++r) {
    DescribedPixel d;
    d.index = static_cast<size_t>(keypoints[static_cast<size_t>(r)].class_id);
    std::memcpy(d.descriptor.data(), descriptors.ptr<uint8_t>(r), sizeof(BinaryDescriptor));
    out.push_back(d);
  }
  return out;
}

}  // namespace rgbdvio
