// IMU preintegration between two keyframes (mid-point rule as in VINS-Mono, on-manifold error
// state as in Forster et al. 2017): Δp, Δv, ΔR in the first body frame, the 15×15 covariance,
// the Jacobians with respect to the biases, first-order bias correction and repropagation.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/imu_noise.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <string>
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

// ---- definitions ------------------------------------------------------------------------
inline void PreintegrationOptions::validate() const {
  if (!std::isfinite(max_gap_s) || max_gap_s <= 0.0) {
    throw ConfigError("PreintegrationOptions: max_gap_s must be positive, got " + std::to_string(max_gap_s));
  }
  if (!std::isfinite(gap_step_s) || gap_step_s < 0.0) {
    throw ConfigError("PreintegrationOptions: gap_step_s must be >= 0, got " + std::to_string(gap_step_s));
  }
  if (!std::isfinite(gap_accel_std) || gap_accel_std <= 0.0 || !std::isfinite(gap_gyro_std) || gap_gyro_std <= 0.0) {
    throw ConfigError("PreintegrationOptions: gap_accel_std and gap_gyro_std must be positive, got " +
                      std::to_string(gap_accel_std) + " and " + std::to_string(gap_gyro_std));
  }
}

inline Preintegration::Preintegration(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias,
                                      const ImuNoise& noise, const PreintegrationOptions& options)
    : noise_(noise), options_(options) {
  noise_.validate();
  options_.validate();
  reset(accel_bias, gyro_bias);
}

inline void Preintegration::reset(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias) {
  ba_lin_ = accel_bias;
  bg_lin_ = gyro_bias;
  sum_dt_ = 0.0;
  gap_dt_ = 0.0;
  delta_p_.setZero();
  delta_v_.setZero();
  delta_q_.setIdentity();
  covariance_.setZero();
  jacobian_.setIdentity();
}

inline ImuSampleStatus Preintegration::add(const ImuSample& sample) {
  const ImuSample* previous = samples_.empty() ? nullptr : &samples_.back();
  const ImuSampleStatus status = checkImuSample(sample, previous, options_.max_gap_s);
  if (status != ImuSampleStatus::ok) return status;
  if (previous != nullptr) integrateStep(*previous, sample);
  samples_.push_back(sample);
  return status;
}

inline void Preintegration::repropagate(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias) {
  reset(accel_bias, gyro_bias);
  for (size_t k = 1; k < samples_.size(); ++k) integrateStep(samples_[k - 1], samples_[k]);
}

// One mid-point step from sample s0 to s1 (interval dt):
//   ω̄ = ½(ω0 + ω1) − b_g,  ΔR1 = ΔR0 Exp(ω̄ dt),
//   ā  = ½(ΔR0 (a0 − b_a) + ΔR1 (a1 − b_a)),  Δp1 = Δp0 + Δv0 dt + ½ ā dt²,  Δv1 = Δv0 + ā dt.
// The error state x = [δp, δθ, δv, δb_a, δb_g] (right perturbation ΔR = ΔR̂ Exp(δθ)) evolves as
// x1 = F x0 + G n with n = [n_a, n_g, w_a, w_g]. F is the exact derivative of this discrete map,
// so its bias columns, chained over the steps, are the exact bias Jacobians of the deltas.
// The white noise of one interval has covariance σ²/dt (the continuous density over the
// interval), the bias steps σ_b² dt.
inline void Preintegration::integrateStep(const ImuSample& s0, const ImuSample& s1) {
  using namespace imu_block;
  const double dt = 1e-9 * static_cast<double>(s1.t_ns - s0.t_ns);
  const Eigen::Vector3d omega = 0.5 * (s0.gyro + s1.gyro) - bg_lin_;
  const Eigen::Vector3d phi = omega * dt;
  const Eigen::Matrix3d dR = expSO3(phi);
  const Eigen::Matrix3d Jr = rightJacobianSO3(phi);

  const Eigen::Matrix3d R0 = delta_q_.toRotationMatrix();
  const Eigen::Quaterniond q1 = (delta_q_ * expQuaternion(phi)).normalized();
  const Eigen::Matrix3d R1 = q1.toRotationMatrix();
  const Eigen::Vector3d a0 = s0.accel - ba_lin_;
  const Eigen::Vector3d a1 = s1.accel - ba_lin_;
  const Eigen::Vector3d acc_mid = 0.5 * (R0 * a0 + R1 * a1);

  // Derivatives of ā.
  const Eigen::Matrix3d R1_a1x = R1 * skew(a1);
  const Eigen::Matrix3d dA_dTheta = -0.5 * R0 * skew(a0) - 0.5 * R1_a1x * dR.transpose();
  const Eigen::Matrix3d dA_dBa = -0.5 * (R0 + R1);
  const Eigen::Matrix3d dA_dBg = 0.5 * R1_a1x * Jr * dt;
  const Eigen::Matrix3d dA_dNg = -dA_dBg;
  const Eigen::Matrix3d dA_dNa = 0.5 * (R0 + R1);

  Matrix15d F = Matrix15d::Identity();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const double hdt2 = 0.5 * dt * dt;
  F.block<3, 3>(kP, kR) = hdt2 * dA_dTheta;
  F.block<3, 3>(kP, kV) = I * dt;
  F.block<3, 3>(kP, kBa) = hdt2 * dA_dBa;
  F.block<3, 3>(kP, kBg) = hdt2 * dA_dBg;
  F.block<3, 3>(kR, kR) = dR.transpose();
  F.block<3, 3>(kR, kBg) = -Jr * dt;
  F.block<3, 3>(kV, kR) = dt * dA_dTheta;
  F.block<3, 3>(kV, kBa) = dt * dA_dBa;
  F.block<3, 3>(kV, kBg) = dt * dA_dBg;

  // The covariance describes e = [Δ̂ − Δ (δθ = Log(ΔRᵀ ΔR̂)), b_true − b_lin]: how far the
  // measured deltas and the bias drift are from the truth, which is what the IMU residual
  // [Δ̂ − Δ(x_i, x_j), b_j − b_i] sees. A true bias above b_lin moves Δ̂ opposite to
  // d Δ / d b_lin, so its coupling is F's bias columns negated. A bias step w inside the
  // interval reaches the mid-point only half-way (it changes the second sample of the pair).
  Matrix15d F_cov = F;
  F_cov.block<9, 6>(kP, kBa) = -F.block<9, 6>(kP, kBa);
  Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
  G.block<3, 3>(kP, 0) = hdt2 * dA_dNa;
  G.block<3, 3>(kP, 3) = hdt2 * dA_dNg;
  G.block<3, 3>(kR, 3) = Jr * dt;
  G.block<3, 3>(kV, 0) = dt * dA_dNa;
  G.block<3, 3>(kV, 3) = dt * dA_dNg;
  G.block<9, 6>(kP, 6) = 0.5 * F_cov.block<9, 6>(kP, kBa);
  G.block<3, 3>(kBa, 6) = I;
  G.block<3, 3>(kBg, 9) = I;

  Eigen::Matrix<double, 12, 1> q_diag;
  q_diag << Eigen::Vector3d::Constant(noise_.accel_noise_density * noise_.accel_noise_density / dt),
      Eigen::Vector3d::Constant(noise_.gyro_noise_density * noise_.gyro_noise_density / dt),
      Eigen::Vector3d::Constant(noise_.accel_random_walk * noise_.accel_random_walk * dt),
      Eigen::Vector3d::Constant(noise_.gyro_random_walk * noise_.gyro_random_walk * dt);

  const bool gap = options_.gap_step_s > 0.0 && dt > options_.gap_step_s;
  if (gap) {
    // A gap: the mean acceleration and rate over the step are unknown to about gap_*_std
    // (an error of the whole step, not white sensor noise, so not divided by dt).
    q_diag.head<3>().array() += options_.gap_accel_std * options_.gap_accel_std;
    q_diag.segment<3>(3).array() += options_.gap_gyro_std * options_.gap_gyro_std;
    gap_dt_ += dt;
  }
  covariance_ = F_cov * covariance_ * F_cov.transpose() + G * q_diag.asDiagonal() * G.transpose();
  if (gap) {
    // One mean-acceleration error moves p and v in lockstep (σ²T⁴/4, σ²T³/2, σ²T²); the
    // acceleration varies within the gap, so p also errs on its own: this adds the σ²T⁴/12
    // that makes the pair that of an acceleration random within the step (σ²T⁴/3 for p).
    const double pos_var = options_.gap_accel_std * options_.gap_accel_std * dt * dt * dt * dt / 12.0;
    covariance_.block<3, 3>(kP, kP) += pos_var * I;
  }
  jacobian_ = F * jacobian_;

  delta_p_ += delta_v_ * dt + hdt2 * acc_mid;
  delta_v_ += acc_mid * dt;
  delta_q_ = q1;
  sum_dt_ += dt;
}

inline Eigen::Vector3d Preintegration::correctedDeltaP(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
  return delta_p_ + dP_dBa() * (ba - ba_lin_) + dP_dBg() * (bg - bg_lin_);
}

inline Eigen::Vector3d Preintegration::correctedDeltaV(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
  return delta_v_ + dV_dBa() * (ba - ba_lin_) + dV_dBg() * (bg - bg_lin_);
}

inline Eigen::Quaterniond Preintegration::correctedDeltaQ(const Eigen::Vector3d& bg) const {
  return (delta_q_ * expQuaternion(dR_dBg() * (bg - bg_lin_))).normalized();
}

inline NavState Preintegration::predict(const NavState& s, const Eigen::Vector3d& g) const {
  const double T = sum_dt_;
  NavState out = s;
  out.t_ns = endTimeNs();
  out.q_w_b = (s.q_w_b * correctedDeltaQ(s.gyro_bias)).normalized();
  out.v_w_b = s.v_w_b + g * T + s.q_w_b * correctedDeltaV(s.accel_bias, s.gyro_bias);
  out.p_w_b = s.p_w_b + s.v_w_b * T + 0.5 * g * T * T + s.q_w_b * correctedDeltaP(s.accel_bias, s.gyro_bias);
  return out;
}

inline Vector15d Preintegration::residual(const NavState& si, const NavState& sj, const Eigen::Vector3d& g) const {
  using namespace imu_block;
  const double T = sum_dt_;
  const Eigen::Quaterniond qi_inv = si.q_w_b.conjugate();
  Vector15d r;
  r.segment<3>(kP) =
      qi_inv * (sj.p_w_b - si.p_w_b - si.v_w_b * T - 0.5 * g * T * T) - correctedDeltaP(si.accel_bias, si.gyro_bias);
  r.segment<3>(kR) = logQuaternion(correctedDeltaQ(si.gyro_bias).conjugate() * qi_inv * sj.q_w_b);
  r.segment<3>(kV) = qi_inv * (sj.v_w_b - si.v_w_b - g * T) - correctedDeltaV(si.accel_bias, si.gyro_bias);
  r.segment<3>(kBa) = sj.accel_bias - si.accel_bias;
  r.segment<3>(kBg) = sj.gyro_bias - si.gyro_bias;
  return r;
}

}  // namespace rgbdvio
