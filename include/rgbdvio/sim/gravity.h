// Where gravity points in a trajectory's own frame, and the rotation that re-expresses the
// trajectory in a gravity-aligned world W (z up, gravity along −z), as the simulator needs it
// for VCU-RVI, whose ground-truth frame is the first body pose.
#pragma once

#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/io/trajectory_io.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace rgbdvio::sim {

/// The Structure Core held upright: the camera's y axis (down in the image) is the body's −x
/// axis (T_b_c of the VCU-RVI calibration), so gravity points along −x of the first body frame.
inline Eigen::Vector3d heldUprightGravityDirection() {
  return {-1.0, 0.0, 0.0};
}

/// R_w_t, the smallest rotation that takes the unit gravity direction ĝ_t (in trajectory frame
/// T) onto −z of W; the yaw about the vertical is left as the trajectory frame has it.
/// Throws InputError for a zero or non-finite vector.
Eigen::Quaterniond gravityAlignedRotation(const Eigen::Vector3d& gravity_dir_t);

/// "X,Y,Z" (three comma-separated numbers) → vector. Throws InputError naming `what`.
Eigen::Vector3d parseVector3(const std::string& text, const std::string& what);

/// dst_k ≈ T src_k in the least-squares sense (Umeyama 1991 without scale; the SVD solution
/// with the reflection guard). Throws InputError for fewer than 3 pairs or mismatched sizes.
Transform alignPointsSE3(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst);

/// Gravity direction in the ground truth's frame from a peer estimate of the same recording
/// expressed in a gravity-aligned world G: associate timestamps (nearest within
/// max_time_diff_s), align the ground-truth positions onto the peer's (T_g_t), and
/// ĝ_t = R_g_tᵀ (0, 0, −1).
struct PeerGravityResult {
  Eigen::Vector3d gravity_dir_t = Eigen::Vector3d::Zero();
  Transform T_g_t;
  size_t matched = 0;
  double alignment_rmse_m = 0.0;
};
PeerGravityResult gravityFromPeer(const Trajectory& ground_truth_t, const Trajectory& peer_g,
                                  double max_time_diff_s = 0.02);

/// The gravity of a recording whose accelerometer is mounted at an unknown rotation: the
/// model f_k = R_c_aᵀ R_t_c(t_k)ᵀ (a_t(t_k) − g_t) + b_a, with the camera's pose R_t_c and
/// acceleration a_t from the ground truth (frame T), fitted for R_c_a (accelerometer axes in
/// the camera frame), g_t and a constant bias b_a by Gauss-Newton from 24 axis-aligned starts.
/// The direction of g_t is what a converter needs; its norm says how far the accelerometer's
/// scale is off.
struct AccelerometerGravityFit {
  Eigen::Vector3d gravity_t = Eigen::Vector3d::Zero();  ///< g in frame T, m/s²
  Eigen::Quaterniond q_c_a = Eigen::Quaterniond::Identity();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();  ///< b_a in the accelerometer's axes
  size_t samples = 0;
  double rms_residual_mps2 = 0.0;
  /// The spread of the camera's gravity direction over the samples (degrees): below a few
  /// degrees R_c_a and b_a are not separable from g_t, only the direction of g_t is.
  double attitude_spread_deg = 0.0;
};

/// One accelerometer sample with the ground truth at its stamp.
struct AccelerometerObservation {
  Eigen::Vector3d specific_force_a = Eigen::Vector3d::Zero();  ///< what the accelerometer read
  Eigen::Quaterniond q_t_c = Eigen::Quaterniond::Identity();    ///< camera attitude in T
  Eigen::Vector3d accel_t = Eigen::Vector3d::Zero();            ///< camera acceleration in T
};

/// Throws InputError for fewer than 10 samples or non-finite values.
AccelerometerGravityFit fitAccelerometerGravity(const std::vector<AccelerometerObservation>& samples);
/// The same model refined from `start` (one Gauss-Newton run instead of 24): for a scan over
/// the accelerometer's time offset, where neighbouring offsets have neighbouring solutions.
AccelerometerGravityFit refineAccelerometerGravity(const std::vector<AccelerometerObservation>& samples,
                                                   const AccelerometerGravityFit& start);

}  // namespace rgbdvio::sim
