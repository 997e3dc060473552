#include <rgbdvio/init/epnp_ransac.h>

#include <rgbdvio/geometry/so3.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <string>

namespace rgbdvio {

void EpnpRansacOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("EpnpRansacOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(focal_length_px, "focal_length_px");
  positive(ransac_threshold_px, "ransac_threshold_px");
  positive(epipolar_threshold_px, "epipolar_threshold_px");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    throw ConfigError("EpnpRansacOptions: ransac_confidence must be in (0, 1)");
  }
  if (ransac_max_iterations < 1) throw ConfigError("EpnpRansacOptions: ransac_max_iterations must be >= 1");
  if (min_depth_points < 4) throw ConfigError("EpnpRansacOptions: min_depth_points must be >= 4 (EPnP)");
  if (min_inliers < 4) throw ConfigError("EpnpRansacOptions: min_inliers must be >= 4");
}

EpnpRansac::EpnpRansac(const EpnpRansacOptions& options) : options_(options) {
  options_.validate();
}

RelativePoseResult EpnpRansac::solve(const std::vector<TwoViewCorrespondence>& c) const {
  checkCorrespondences(c);
  const int n = static_cast<int>(c.size());
  std::vector<int> idx;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int k = 0; k < n; ++k) {
    if (c[k].depth_i_m <= 0.0) continue;
    idx.push_back(k);
    const double Z = c[k].depth_i_m;
    object.emplace_back(Z * c[k].xy_i.x(), Z * c[k].xy_i.y(), Z);
    image.emplace_back(c[k].xy_j.x(), c[k].xy_j.y());
  }
  if (static_cast<int>(idx.size()) < options_.min_depth_points) {
    return RelativePoseResult::fail(RelativePoseFailure::too_few_depth_points,
                                    std::to_string(idx.size()) + " correspondences with depth in frame i, EPnP needs " +
                                        std::to_string(options_.min_depth_points));
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> inlier_idx;
  bool found = false;
  try {
    found = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, options_.ransac_max_iterations,
                               static_cast<float>(options_.ransac_threshold_px / options_.focal_length_px),
                               options_.ransac_confidence, inlier_idx, cv::SOLVEPNP_EPNP);
  } catch (const cv::Exception& e) {
    return RelativePoseResult::fail(RelativePoseFailure::ransac_failed, std::string("solvePnPRansac: ") + e.what());
  }
  if (!found || static_cast<int>(inlier_idx.size()) < options_.min_inliers) {
    return RelativePoseResult::fail(RelativePoseFailure::ransac_failed,
                                    "EPnP RANSAC found " + std::to_string(inlier_idx.size()) + " inliers, need " +
                                        std::to_string(options_.min_inliers));
  }
  if (options_.refine) {
    std::vector<cv::Point3d> obj_in;
    std::vector<cv::Point2d> img_in;
    for (int m : inlier_idx) {
      obj_in.push_back(object[m]);
      img_in.push_back(image[m]);
    }
    try {
      cv::solvePnPRefineLM(obj_in, img_in, K, cv::noArray(), rvec, tvec,
                           cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-15));
    } catch (const cv::Exception& e) {
      return RelativePoseResult::fail(RelativePoseFailure::refinement_failed,
                                      std::string("solvePnPRefineLM: ") + e.what());
    }
  }
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  RelativePoseResult result;
  cv::cv2eigen(R_cv, result.R_ji);
  cv::cv2eigen(tvec, result.t_ji);
  if (!result.R_ji.allFinite() || !result.t_ji.allFinite()) {
    return RelativePoseResult::fail(RelativePoseFailure::refinement_failed, "EPnP produced a non-finite pose");
  }
  result.ok = true;
  result.message = "ok";
  result.inliers.assign(n, 0);
  for (int m : inlier_idx) result.inliers[idx[m]] = 1;
  result.num_depth_inliers = static_cast<int>(inlier_idx.size());
  // Features without depth: inliers when they agree with the epipolar geometry of the pose.
  const Eigen::Matrix3d E = skew(result.t_ji) * result.R_ji;
  const double thr = options_.epipolar_threshold_px / options_.focal_length_px;
  for (int k = 0; k < n; ++k) {
    if (c[k].depth_i_m > 0.0) continue;
    result.inliers[k] = sampsonDistance(E, c[k].xy_i, c[k].xy_j) < thr;
  }
  for (uint8_t v : result.inliers) result.num_inliers += v;
  return result;
}

}  // namespace rgbdvio
