// Front end on real images: the EuRoC V1_01 clip (95 frames of cam0 at 20 Hz) against the Vicon
// ground truth. Skips with a message when ../shared is absent.
#include "shared_data.h"
#include "test_frontend_scene.h"

#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/io/trajectory_io.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/SVD>

#include <gtest/gtest.h>

#include "test_helpers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

namespace rgbdvio {
namespace {
using test::quantile;

constexpr const char* kClip = "data/euroc-v1_01-clip";

/// Ground-truth pose at t_ns, interpolated between the bracketing samples.
Transform poseAt(const Trajectory& gt, int64_t t_ns) {
  const auto it =
      std::lower_bound(gt.begin(), gt.end(), t_ns, [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  if (it == gt.begin()) return gt.front().T_w_b;
  if (it == gt.end()) return gt.back().T_w_b;
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return interpolate(a.T_w_b, b.T_w_b, s);
}

double degrees(double rad) {
  return rad * 180.0 / M_PI;
}

/// Rotation-only fit R_c2_c1 = argmin Σ‖b2 − R b1‖² over unit bearings (Kabsch/SVD): the
/// well-posed estimate when the baseline is ~0, where the essential matrix is undefined.
Eigen::Matrix3d fitRotation(const std::vector<Eigen::Vector2d>& xy1, const std::vector<Eigen::Vector2d>& xy2) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < xy1.size(); ++i) {
    H += xy2[i].homogeneous().normalized() * xy1[i].homogeneous().normalized().transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

/// R_c2_c1 from the essential matrix (RANSAC, 1 px) and recoverPose; false when E is ambiguous.
bool essentialRotation(const std::vector<Eigen::Vector2d>& xy1, const std::vector<Eigen::Vector2d>& xy2, double f,
                       Eigen::Matrix3d* R_c2_c1) {
  std::vector<cv::Point2d> p1, p2;
  for (size_t i = 0; i < xy1.size(); ++i) {
    p1.emplace_back(xy1[i].x(), xy1[i].y());
    p2.emplace_back(xy2[i].x(), xy2[i].y());
  }
  cv::Mat mask;
  const cv::Mat E = cv::findEssentialMat(p1, p2, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999, 1.0 / f, 1000, mask);
  if (E.rows != 3 || E.cols != 3) return false;  // several solutions stacked
  cv::Mat R_cv, t_cv;
  cv::recoverPose(E, p1, p2, cv::Mat::eye(3, 3, CV_64F), R_cv, t_cv, mask);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) (*R_c2_c1)(r, c) = R_cv.at<double>(r, c);
  return true;
}

/// The image the camera would see after rotating by R_c_cnew about its centre: each pixel of
/// the new view is undistorted, its ray rotated into the old camera and re-distorted there.
cv::Mat rotateView(const cv::Mat& image, const PinholeCamera& camera, const Eigen::Matrix3d& R_c_cnew) {
  cv::Mat map_x(image.size(), CV_32F), map_y(image.size(), CV_32F);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const Eigen::Vector3d r = R_c_cnew * camera.unproject(Eigen::Vector2d(u, v));
      const Eigen::Vector2d uv = r.z() > 0.0 ? camera.project(r) : Eigen::Vector2d(-1e4, -1e4);
      map_x.at<float>(v, u) = static_cast<float>(uv.x());
      map_y.at<float>(v, u) = static_cast<float>(uv.y());
    }
  }
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

struct Clip {
  test::EurocCam0 cam0;
  Trajectory gt;
  std::vector<cv::Mat> images;
  Eigen::Matrix3d R_b_c;
  /// Vicon R_c1_c2 = (R_w_b1 R_b_c)ᵀ (R_w_b2 R_b_c) between frames i and j.
  Eigen::Matrix3d R_ci_cj(size_t i, size_t j) const {
    const Eigen::Matrix3d R_w_ci = poseAt(gt, cam0.t_ns[i]).rotationMatrix() * R_b_c;
    const Eigen::Matrix3d R_w_cj = poseAt(gt, cam0.t_ns[j]).rotationMatrix() * R_b_c;
    return R_w_ci.transpose() * R_w_cj;
  }
};

Clip loadClip() {
  Clip c;
  const std::string root = test::sharedPath(kClip);
  c.cam0 = test::readEurocCam0(root);
  c.gt = readTumTrajectory(root + "/groundtruth.tum");
  c.R_b_c = c.cam0.calibration.T_b_c.rotationMatrix();
  for (const std::string& path : c.cam0.image_paths) c.images.push_back(cv::imread(path, cv::IMREAD_GRAYSCALE));
  return c;
}

TEST(FrontendEuroc, TracksSurviveAndRotationFromTracksMatchesVicon) {
  RGBDVIO_REQUIRE_SHARED(kClip);
  const Clip clip = loadClip();
  ASSERT_GE(clip.images.size(), 90u);
  for (const cv::Mat& img : clip.images) ASSERT_FALSE(img.empty());
  const PinholeCamera& camera = clip.cam0.calibration.camera;

  FeatureTracker tracker(camera);
  std::vector<std::map<uint64_t, Eigen::Vector2d>> xy_of_frame;
  double survival_sum = 0.0;
  double inlier_sum = 0.0;
  int ratio_frames = 0;
  size_t previous_count = 0;
  for (size_t k = 0; k < clip.images.size(); ++k) {
    RgbdFrame frame;
    frame.t_ns = clip.cam0.t_ns[k];
    frame.image = clip.images[k];
    const FrameFeatures ff = tracker.track(frame);
    std::map<uint64_t, Eigen::Vector2d> xy;
    for (const auto& f : ff.features) xy[f.id] = f.xy;
    xy_of_frame.push_back(std::move(xy));
    if (k > 0 && previous_count > 0) {
      // Survival: previous features still tracked after KLT, forward-backward and RANSAC
      // (thinned ones were tracked fine; dropping them is a spacing choice).
      const int survived = ff.num_tracked + ff.num_thinned;
      survival_sum += static_cast<double>(survived) / previous_count;
      inlier_sum += static_cast<double>(survived) / (survived + ff.num_rejected_ransac);
      ++ratio_frames;
    }
    previous_count = ff.features.size();
  }
  const double survival = survival_sum / ratio_frames;
  const double inlier_ratio = inlier_sum / ratio_frames;
  const size_t last = clip.images.size() - 1;
  const double clip_translation_m =
      (poseAt(clip.gt, clip.cam0.t_ns[last]).translation() - poseAt(clip.gt, clip.cam0.t_ns[0]).translation()).norm();

  std::vector<double> errors_deg, essential_errors_deg, angles_deg;
  const double f = camera.focalLength();
  for (size_t k = 0; k + 5 < xy_of_frame.size(); ++k) {
    std::vector<Eigen::Vector2d> xy1, xy2;
    for (const auto& [id, a] : xy_of_frame[k]) {
      const auto it = xy_of_frame[k + 5].find(id);
      if (it == xy_of_frame[k + 5].end()) continue;
      xy1.push_back(a);
      xy2.push_back(it->second);
    }
    if (xy1.size() < 20) continue;
    const Eigen::Matrix3d R_c1_c2 = clip.R_ci_cj(k, k + 5);
    errors_deg.push_back(degrees(logSO3(fitRotation(xy1, xy2) * R_c1_c2).norm()));
    angles_deg.push_back(degrees(logSO3(R_c1_c2).norm()));
    Eigen::Matrix3d R_e;
    if (essentialRotation(xy1, xy2, f, &R_e)) essential_errors_deg.push_back(degrees(logSO3(R_e * R_c1_c2).norm()));
  }
  std::printf(
      "[ frontend ] EuRoC V1_01 clip, %zu frames: track survival per frame %.3f, F-RANSAC inlier ratio %.3f; "
      "Vicon: the body moves %.4f m over the clip, median rotation over 5 frames %.3f deg\n",
      clip.images.size(), survival, inlier_ratio, clip_translation_m, quantile(angles_deg, 0.5));
  std::printf(
      "[ frontend ] rotation from tracks vs Vicon over %zu pairs (k, k+5): rotation-only fit error median "
      "%.3f deg, max %.3f; essential matrix (no baseline: ill-posed) median %.1f deg\n",
      errors_deg.size(), quantile(errors_deg, 0.5), quantile(errors_deg, 1.0), quantile(essential_errors_deg, 0.5));

  // The tracker measures 0.99+ on both here (see docs/frontend.md); a regression in KLT or
  // RANSAC on real images drops them well below.
  EXPECT_GT(survival, 0.95);
  EXPECT_GT(inlier_ratio, 0.95);
  ASSERT_GT(errors_deg.size(), 80u);
  // The clip is the static start of V1_01 (the MAV on the ground): Vicon sees < 0.1°. Error
  // budget of the rotation-only fit: Vicon orientation noise ~0.05°, ~150 bearings with
  // 0.1 px KLT noise at f = 458 px → < 0.01°; 0.15° median and 0.3° max leave 2-3× margin. A
  // wrong undistortion or a drifting track would show as a spurious rotation.
  EXPECT_LT(quantile(errors_deg, 0.5), 0.15);
  EXPECT_LT(quantile(errors_deg, 1.0), 0.3);
}

TEST(FrontendEuroc, InjectedRotationOfRealImagesIsRecoveredFromTracks) {
  // The clip has no motion, so the rotation is injected: frame k+5 is re-rendered as if the
  // camera had turned by a known R (3°, seeded axis) through the real lens distortion. The
  // tracker must then follow ~25 px of distorted real-image flow, and the rotation from its
  // tracks must equal Vicon's R_c1_c2 composed with the injected one.
  RGBDVIO_REQUIRE_SHARED(kClip);
  const Clip clip = loadClip();
  const PinholeCamera& camera = clip.cam0.calibration.camera;
  cv::RNG rng(2024);
  std::vector<double> errors_deg;
  int tracked_sum = 0;
  int offered_sum = 0;
  int pairs = 0;
  for (size_t k = 0; k + 5 < clip.images.size(); k += 5) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)).normalized();
    const Eigen::Matrix3d R_c2_c2new = expSO3(axis * 3.0 * M_PI / 180.0);
    FeatureTracker tracker(camera);
    RgbdFrame a, b;
    a.t_ns = clip.cam0.t_ns[k];
    a.image = clip.images[k];
    b.t_ns = clip.cam0.t_ns[k + 5];
    b.image = rotateView(clip.images[k + 5], camera, R_c2_c2new);
    const FrameFeatures fa = tracker.track(a);
    const FrameFeatures fb = tracker.track(b);
    std::map<uint64_t, Eigen::Vector2d> xy_a;
    for (const auto& f : fa.features) xy_a[f.id] = f.xy;
    std::vector<Eigen::Vector2d> xy1, xy2;
    for (const auto& f : fb.features) {
      const auto it = xy_a.find(f.id);
      if (it == xy_a.end()) continue;
      xy1.push_back(it->second);
      xy2.push_back(f.xy);
    }
    tracked_sum += static_cast<int>(xy1.size());
    offered_sum += static_cast<int>(fa.features.size());
    ++pairs;
    ASSERT_GT(xy1.size(), 50u) << "pair " << k;
    const Eigen::Matrix3d R_c1_c2new = clip.R_ci_cj(k, k + 5) * R_c2_c2new;
    errors_deg.push_back(degrees(logSO3(fitRotation(xy1, xy2) * R_c1_c2new).norm()));
  }
  std::printf(
      "[ frontend ] injected 3 deg rotations on %d real pairs: %.0f of %.0f tracks kept per pair, rotation error "
      "median "
      "%.3f deg, max %.3f\n",
      pairs, static_cast<double>(tracked_sum) / pairs, static_cast<double>(offered_sum) / pairs,
      quantile(errors_deg, 0.5), quantile(errors_deg, 1.0));
  // Same budget as above plus the bilinear resampling of the re-rendered view (unbiased).
  EXPECT_LT(quantile(errors_deg, 0.5), 0.15);
  EXPECT_LT(quantile(errors_deg, 1.0), 0.3);
}

}  // namespace
}  // namespace rgbdvio
