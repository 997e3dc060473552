// Is the camera really at rest? The IMU cannot tell rest from motion at a constant velocity
// (a cart pushed at a steady 0.4 m/s reads like a table), and a hand "at rest" turns by a few
// degrees a second, which a still-IMU test takes for gyro bias. The images tell both apart:
// between the first and the last frame of a still IMU segment, fit the camera's rotation and
// translation to the tracks that have depth, with the rotation held near the gyro's (within
// what an unknown gyro bias allows). Depth separates the two: translation moves near points
// more than far ones, rotation moves all alike.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace rgbdvio {

/// A track seen in the first frame (normalized coordinates, depth) and the last (normalized).
struct StillnessTrack {
  Eigen::Vector2d xy0 = Eigen::Vector2d::Zero();
  double depth0_m = 0.0;
  Eigen::Vector2d xy1 = Eigen::Vector2d::Zero();
};

struct CameraMotionFit {
  bool ok = false;                                    ///< enough tracks with depth (≥ 10)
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

}  // namespace rgbdvio
