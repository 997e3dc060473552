// Is the camera really at rest? The IMU cannot tell rest from motion at a constant velocity
// (a cart pushed at a steady 0.4 m/s reads like a table), and a hand "at rest" turns by a few
// degrees a second, which a still-IMU test takes for gyro bias. The images tell both apart:
// between the first and the last frame of a still IMU segment, fit the camera's rotation and
// translation to the tracks that have depth, with the rotation held near the gyro's (within
// what an unknown gyro bias allows). Depth separates the two: translation moves near points
// more than far ones, rotation moves all alike.
#pragma once

#include <rgbdvio/geometry/so3.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <vector>

namespace rgbdvio {

/// A track seen in the first frame (normalized coordinates, depth) and the last (normalized).
struct StillnessTrack {
  Eigen::Vector2d xy0 = Eigen::Vector2d::Zero();
  double depth0_m = 0.0;
  Eigen::Vector2d xy1 = Eigen::Vector2d::Zero();
};

struct CameraMotionFit {
  bool ok = false;  ///< enough tracks with depth (≥ 10)
  Eigen::Matrix3d R_c1_c0 = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_c1_c0 = Eigen::Vector3d::Zero();  ///< P_c1 = R_c1_c0 P_c0 + t_c1_c0, metres
  int tracks_used = 0;                                ///< inliers of the final fit
  double rms_px = 0.0;                                ///< their reprojection error
};

/// Fits P_c1 = R P_c0 + t to `tracks` (Gauss-Newton from R = R_gyro, t = 0; from the second
/// step on, tracks beyond 3 px are left out, chosen again at each step), with a prior
/// |Log(R R_gyroᵀ)| / sigma_rotation_rad on the rotation. `focal_px` converts normalized residuals to pixels.
CameraMotionFit fitCameraMotion(const std::vector<StillnessTrack>& tracks, const Eigen::Matrix3d& R_c1_c0_gyro,
                                double sigma_rotation_rad, double focal_px);

// ---- definitions ------------------------------------------------------------------------

inline CameraMotionFit fitCameraMotion(const std::vector<StillnessTrack>& tracks, const Eigen::Matrix3d& R_c1_c0_gyro,
                                       double sigma_rotation_rad, double focal_px) {
  CameraMotionFit fit;
  std::vector<Eigen::Vector3d> P0;
  std::vector<Eigen::Vector2d> x1;
  for (const StillnessTrack& tr : tracks) {
    if (!(tr.depth0_m > 0.0) || !std::isfinite(tr.depth0_m)) continue;
    P0.push_back(tr.depth0_m * Eigen::Vector3d(tr.xy0.x(), tr.xy0.y(), 1.0));
    x1.push_back(tr.xy1);
  }
  if (P0.size() < 10) return fit;
  std::vector<bool> inlier(P0.size(), true);
  Eigen::Matrix3d R = R_c1_c0_gyro;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  const double w_prior = 1.0 / (sigma_rotation_rad * focal_px);  // the prior in pixel units
  const double max_err = 3.0 / focal_px;
  // Normalized reprojection error of track k under (R, t); infinite behind the camera.
  const auto error = [&](size_t k) {
    const Eigen::Vector3d P1 = R * P0[k] + t;
    return P1.z() > 0.0 ? (P1.head<2>() / P1.z() - x1[k]).norm() : std::numeric_limits<double>::infinity();
  };
  for (int iteration = 0; iteration < 8; ++iteration) {
    // R ← Exp(δθ) R: P1 = R P0 + t moves by −[R P0]× δθ + δt.
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    const Eigen::Vector3d prior_r = logSO3(R * R_c1_c0_gyro.transpose());
    H.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * (w_prior * w_prior);
    b.head<3>() = (w_prior * w_prior) * prior_r;
    for (size_t k = 0; k < P0.size(); ++k) {
      if (!inlier[k]) continue;
      const Eigen::Vector3d RP = R * P0[k];
      const Eigen::Vector3d P1 = RP + t;
      if (P1.z() <= 0.0) continue;
      const double iz = 1.0 / P1.z();
      Eigen::Matrix<double, 2, 3> dpi;
      dpi << iz, 0.0, -P1.x() * iz * iz, 0.0, iz, -P1.y() * iz * iz;
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -dpi * skew(RP);
      J.rightCols<3>() = dpi;
      const Eigen::Vector2d e = P1.head<2>() * iz - x1[k];
      H += J.transpose() * J;
      b += J.transpose() * e;
    }
    const Eigen::Matrix<double, 6, 1> d = H.ldlt().solve(-b);
    if (!d.allFinite()) return fit;
    R = expSO3(d.head<3>()) * R;
    t += d.tail<3>();
    if (iteration >= 1) {
      // Tracks that slid or jumped (KLT onto another surface) leave the fit once it is close;
      // chosen again at each step, as the fit moves off the slipped tracks' pull.
      for (size_t k = 0; k < P0.size(); ++k) inlier[k] = error(k) <= max_err;
    }
    if (iteration >= 3 && d.norm() < 1e-10) break;
  }
  double sum = 0.0;
  int n = 0;
  for (size_t k = 0; k < P0.size(); ++k) {
    if (!inlier[k]) continue;
    const double e = error(k);
    sum += e * e;
    ++n;
  }
  if (n < 10) return fit;
  fit.ok = true;
  fit.R_c1_c0 = R;
  fit.t_c1_c0 = t;
  fit.tracks_used = n;
  fit.rms_px = focal_px * std::sqrt(sum / n);
  return fit;
}

}  // namespace rgbdvio
