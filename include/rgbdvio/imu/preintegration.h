// IMU preintegration between two keyframes (mid-point rule as in VINS-Mono, on-manifold error
// state as in Forster et al. 2017): Δp, Δv, ΔR in the first body frame, the 15×15 covariance,
// the Jacobians with respect to the biases, first-order bias correction and repropagation.
#pragma once

#include <rgbdvio/imu/imu_noise.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace rgbdvio {

/// Index of each 3-block in the 15-d error state [δp, δθ, δv, δb_a, δb_g] of preintegration,
/// of its covariance and of the IMU residual.
namespace imu_block {
inline constexpr int kP = 0;
inline constexpr int kR = 3;
inline constexpr int kV = 6;
inline constexpr int kBa = 9;
inline constexpr int kBg = 12;
}  // namespace imu_block

using Matrix15d = Eigen::Matrix<double, 15, 15>;
using Vector15d = Eigen::Matrix<double, 15, 1>;

struct PreintegrationOptions {
  /// Samples further apart than this are refused.
  double max_gap_s = 0.05;
  /// A step between samples longer than this (and at most max_gap_s) is a gap: the mid-point
  /// rule spans it with a straight line between the samples on either side, which says
  /// nothing about the motion in between, so the step adds the covariance of an unknown mean
  /// acceleration and rate over it (gap_accel_std, gap_gyro_std) on top of the sensor noise.
  /// 0: no step is a gap (the sensor noise alone, which is only honest for short steps).
  double gap_step_s = 0.0;
  double gap_accel_std = 2.0;  ///< m/s², the unknown mean acceleration over a gap (hand-held)
  double gap_gyro_std = 1.0;   ///< rad/s, the unknown mean rate over a gap
  void validate() const;
};

/// Preintegrated measurement from the first sample added (time t_i) to the last (t_j):
///   R_j = R_i ΔR,   v_j = v_i + g T + R_i Δv,   p_j = p_i + v_i T + ½ g T² + R_i Δp,
/// with T = t_j − t_i, g the gravity vector in W, and Δ computed with the linearization biases.
class Preintegration {
 public:
  Preintegration(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias, const ImuNoise& noise,
                 const PreintegrationOptions& options = {});

  /// Appends a sample. The first one only sets the start. A sample that fails
  /// checkImuSample() is refused (nothing integrated) and its status returned.
  [[nodiscard]] ImuSampleStatus add(const ImuSample& sample);

  /// Integrates again from the stored samples with new linearization biases (when the
  /// estimate has moved too far for the first-order correction).
  void repropagate(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias);

  bool empty() const { return samples_.empty(); }
  size_t numSamples() const { return samples_.size(); }
  const std::vector<ImuSample>& samples() const { return samples_; }
  int64_t startTimeNs() const { return samples_.empty() ? 0 : samples_.front().t_ns; }
  int64_t endTimeNs() const { return samples_.empty() ? 0 : samples_.back().t_ns; }
  double deltaTime() const { return sum_dt_; }
  /// Time spanned by gap steps (PreintegrationOptions::gap_step_s), seconds.
  double gapTime() const { return gap_dt_; }

  const Eigen::Vector3d& deltaP() const { return delta_p_; }
  const Eigen::Vector3d& deltaV() const { return delta_v_; }
  const Eigen::Quaterniond& deltaQ() const { return delta_q_; }
  const Eigen::Vector3d& linearizationAccelBias() const { return ba_lin_; }
  const Eigen::Vector3d& linearizationGyroBias() const { return bg_lin_; }

  /// Covariance at t_j of [Δp̂ − Δp, Log(ΔRᵀ ΔR̂), Δv̂ − Δv, b_a(t_j) − b_a,lin, b_g(t_j) − b_g,lin]
  /// (measured deltas against the truth, and the bias drift): the covariance of the residual().
  const Matrix15d& covariance() const { return covariance_; }
  /// d(error state at t_j)/d(error state at t_i); its bias columns are the bias Jacobians.
  const Matrix15d& jacobian() const { return jacobian_; }
  Eigen::Matrix3d dP_dBa() const { return jacobian_.block<3, 3>(imu_block::kP, imu_block::kBa); }
  Eigen::Matrix3d dP_dBg() const { return jacobian_.block<3, 3>(imu_block::kP, imu_block::kBg); }
  Eigen::Matrix3d dR_dBg() const { return jacobian_.block<3, 3>(imu_block::kR, imu_block::kBg); }
  Eigen::Matrix3d dV_dBa() const { return jacobian_.block<3, 3>(imu_block::kV, imu_block::kBa); }
  Eigen::Matrix3d dV_dBg() const { return jacobian_.block<3, 3>(imu_block::kV, imu_block::kBg); }

  /// First-order bias correction: the deltas as they would be with biases (ba, bg).
  Eigen::Vector3d correctedDeltaP(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const;
  Eigen::Vector3d correctedDeltaV(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const;
  Eigen::Quaterniond correctedDeltaQ(const Eigen::Vector3d& bg) const;

  /// State at t_j predicted from the state at t_i (biases carried over).
  NavState predict(const NavState& state_i, const Eigen::Vector3d& gravity_w) const;

  /// The 15-d residual [r_p, r_θ, r_v, r_ba, r_bg] between keyframe states i and j
  /// (not whitened): r_θ = Log(ΔR̃ᵀ R_iᵀ R_j), r_p = R_iᵀ(p_j − p_i − v_i T − ½ g T²) − Δp̃,
  /// r_v = R_iᵀ(v_j − v_i − g T) − Δṽ, with the deltas bias-corrected to state i's biases.
  Vector15d residual(const NavState& state_i, const NavState& state_j, const Eigen::Vector3d& gravity_w) const;

  const ImuNoise& noise() const { return noise_; }

 private:
  void reset(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias);
  void integrateStep(const ImuSample& s0, const ImuSample& s1);

  ImuNoise noise_;
  PreintegrationOptions options_;
  std::vector<ImuSample> samples_;

  Eigen::Vector3d ba_lin_;
  Eigen::Vector3d bg_lin_;
  double sum_dt_ = 0.0;
  double gap_dt_ = 0.0;
  Eigen::Vector3d delta_p_;
  Eigen::Vector3d delta_v_;
  Eigen::Quaterniond delta_q_;
  Matrix15d covariance_;
  Matrix15d jacobian_;
};

}  // namespace rgbdvio
