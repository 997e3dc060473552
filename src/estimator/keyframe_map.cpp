#include <rgbdvio/estimator/keyframe_map.h>

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace rgbdvio {
namespace {

double viewAngleDeg(const Transform& a, const Transform& b) {
  const Eigen::Vector3d za = a.rotation() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d zb = b.rotation() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(za.dot(zb), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

void KeyframeMapOptions::validate() const {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw ConfigError(std::string("KeyframeMapOptions: ") + what);
  };
  require(min_age_s >= 0.0, "min_age_s must be >= 0");
  require(max_center_distance_m > 0.0, "max_center_distance_m must be > 0");
  require(max_view_angle_deg > 0.0 && max_view_angle_deg <= 180.0, "max_view_angle_deg must be in (0, 180]");
  require(max_candidates >= 1, "max_candidates must be >= 1");
  require(search_radius_px > 0.0, "search_radius_px must be > 0");
  require(max_hamming >= 0 && max_hamming <= 256, "max_hamming must be in [0, 256]");
  require(ratio > 0.0 && ratio <= 1.0, "ratio must be in (0, 1]");
  require(min_inliers >= 6, "min_inliers must be >= 6 (PnP in RANSAC)");
  require(ransac_threshold_sigmas > 0.0, "ransac_threshold_sigmas must be > 0");
  require(max_correction_m > 0.0 && max_correction_deg > 0.0, "max_correction_m and _deg must be > 0");
  require(min_separation_m >= 0.0 && min_separation_deg >= 0.0, "min_separation_m and _deg must be >= 0");
  require(max_keyframes >= 1, "max_keyframes must be >= 1");
}

KeyframeMap::KeyframeMap(const PinholeCamera& camera, const KeyframeMapOptions& options)
    : camera_(camera), options_(options) {
  options_.validate();
}

bool KeyframeMap::add(StoredKeyframe keyframe) {
  if (keyframe.points.empty()) return false;
  for (const StoredKeyframe& s : keyframes_) {
    if ((s.T_w_c.translation() - keyframe.T_w_c.translation()).norm() < options_.min_separation_m &&
        viewAngleDeg(s.T_w_c, keyframe.T_w_c) < options_.min_separation_deg) {
      return false;
    }
  }
  keyframes_.push_back(std::move(keyframe));
  while (keyframes_.size() > options_.max_keyframes) keyframes_.pop_front();
  return true;
}

size_t KeyframeMap::numPoints() const {
  size_t n = 0;
  for (const StoredKeyframe& s : keyframes_) n += s.points.size();
  return n;
}

MapQueryResult KeyframeMap::query(const Transform& T_w_c, int64_t t_ns, const std::vector<MapQueryFeature>& features,
                                  const std::unordered_set<uint64_t>& live_tracks, double pixel_sigma_px) const {
  MapQueryResult result;
  if (!(pixel_sigma_px > 0.0)) throw ConfigError("KeyframeMap::query: pixel_sigma_px must be > 0");
  const int64_t newest_ns = t_ns - static_cast<int64_t>(options_.min_age_s * 1e9);
  std::vector<std::pair<double, const StoredKeyframe*>> candidates;
  for (const StoredKeyframe& s : keyframes_) {
    if (s.t_ns > newest_ns) continue;
    const double d = (s.T_w_c.translation() - T_w_c.translation()).norm();
    const double angle = viewAngleDeg(s.T_w_c, T_w_c);
    if (d > options_.max_center_distance_m || angle > options_.max_view_angle_deg) continue;
    // Nearest first: the whole distance limit weighs as much as the whole angle limit.
    candidates.emplace_back(d / options_.max_center_distance_m + angle / options_.max_view_angle_deg, &s);
  }
  if (candidates.empty() || features.size() < static_cast<size_t>(options_.min_inliers)) return result;
  const size_t keep = std::min(candidates.size(), static_cast<size_t>(options_.max_candidates));
  std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep), candidates.end(),
                    [](const auto& a, const auto& b) { return a.first < b.first; });
  candidates.resize(keep);
  result.candidates = static_cast<int>(keep);

  // Each feature keeps its best point over all candidates.
  constexpr int kNone = std::numeric_limits<int>::max();
  std::vector<int> best_distance(features.size(), kNone);
  std::vector<const MapPoint*> best_point(features.size(), nullptr);
  const Transform T_c_w = T_w_c.inverse();
  const double r2 = options_.search_radius_px * options_.search_radius_px;
  for (const auto& [score, kf] : candidates) {
    for (const MapPoint& p : kf->points) {
      if (live_tracks.count(p.track_id) != 0) continue;
      const Eigen::Vector3d P_c = T_c_w * p.p_w;
      if (P_c.z() < 0.1) continue;
      const Eigen::Vector2d uv = camera_.project(P_c);
      if (uv.x() < 0.0 || uv.y() < 0.0 || uv.x() >= camera_.width() || uv.y() >= camera_.height()) continue;
      int d1 = kNone;
      int d2 = kNone;
      size_t i1 = 0;
      for (size_t i = 0; i < features.size(); ++i) {
        if ((features[i].uv - uv).squaredNorm() > r2) continue;
        const int d = hammingDistance(features[i].descriptor, p.descriptor);
        if (d < d1) {
          d2 = d1;
          d1 = d;
          i1 = i;
        } else if (d < d2) {
          d2 = d;
        }
      }
      if (d1 > options_.max_hamming) continue;
      if (d2 != kNone && static_cast<double>(d1) >= options_.ratio * static_cast<double>(d2)) continue;
      if (d1 < best_distance[i1]) {
        best_distance[i1] = d1;
        best_point[i1] = &p;
      }
    }
  }
  std::vector<size_t> matched;
  for (size_t i = 0; i < features.size(); ++i) {
    if (best_point[i] != nullptr) matched.push_back(i);
  }
  result.descriptor_matches = static_cast<int>(matched.size());
  if (matched.size() < static_cast<size_t>(options_.min_inliers)) return result;

  // The matches must agree on one pose near the estimate (normalized coordinates, K = I).
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (size_t i : matched) {
    const Eigen::Vector3d& P = best_point[i]->p_w;
    object.emplace_back(P.x(), P.y(), P.z());
    image.emplace_back(features[i].xy.x(), features[i].xy.y());
  }
  cv::Mat R_cw;
  cv::eigen2cv(T_c_w.rotationMatrix(), R_cw);
  cv::Mat rvec;
  cv::Rodrigues(R_cw, rvec);
  cv::Mat tvec(3, 1, CV_64F);
  for (int k = 0; k < 3; ++k) tvec.at<double>(k) = T_c_w.translation()(k);
  std::vector<int> inliers;
  const double threshold = options_.ransac_threshold_sigmas * pixel_sigma_px / camera_.focalLength();
  const bool ok = cv::solvePnPRansac(object, image, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, true, 100,
                                     static_cast<float>(threshold), 0.99, inliers, cv::SOLVEPNP_EPNP);
  if (!ok || inliers.size() < static_cast<size_t>(options_.min_inliers)) return result;
  std::vector<cv::Point3d> object_in;
  std::vector<cv::Point2d> image_in;
  for (int k : inliers) {
    object_in.push_back(object[static_cast<size_t>(k)]);
    image_in.push_back(image[static_cast<size_t>(k)]);
  }
  cv::solvePnPRefineLM(object_in, image_in, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec);
  cv::Mat R_cw_found;
  cv::Rodrigues(rvec, R_cw_found);
  Eigen::Matrix3d R;
  cv::cv2eigen(R_cw_found, R);
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  const Transform T_w_c_found = Transform(R, t).inverse();
  if (!T_w_c_found.translation().allFinite()) return result;
  const double correction_m = (T_w_c_found.translation() - T_w_c.translation()).norm();
  const double correction_deg = rotationAngle(T_w_c_found.rotation(), T_w_c.rotation()) * 180.0 / M_PI;
  if (correction_m > options_.max_correction_m || correction_deg > options_.max_correction_deg) return result;
  // Inliers under the refined pose.
  const Transform T_c_w_found = T_w_c_found.inverse();
  for (size_t i : matched) {
    const Eigen::Vector3d P_c = T_c_w_found * best_point[i]->p_w;
    if (P_c.z() <= 0.0) continue;
    if ((P_c.head<2>() / P_c.z() - features[i].xy).norm() > threshold) continue;
    result.inliers.push_back({i, best_point[i]->p_w});
  }
  if (result.inliers.size() < static_cast<size_t>(options_.min_inliers)) {
    result.inliers.clear();
    return result;
  }
  result.T_w_c_verified = T_w_c_found;
  return result;
}

}  // namespace rgbdvio
