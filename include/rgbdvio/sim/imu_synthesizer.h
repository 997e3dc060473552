// IMU measurements synthesized from a body-motion spline: the true specific force and angular
// rate, plus white noise and bias random walks from continuous-time densities.
#pragma once

#include <rgbdvio/imu/imu_noise.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/sim/se3_spline.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

namespace rgbdvio::sim {

struct ImuSynthesisOptions {
  double rate_hz = 200.0;
  /// Densities of the continuous-time model (defaults: ImuNoise, the BMI055 figures).
  ImuNoise noise;
  /// false: the noise-free measurements (truth), biases still drawn unless their std are 0.
  bool add_noise = true;
  /// Std of the initial biases, drawn once per sequence. Assumption, docs/simulator.md: a
  /// residual gyro offset of 0.5 °/s (the BMI055 datasheet specifies ±1 °/s zero-rate
  /// offset) and an accelerometer offset of 0.05 m/s² (≈ 5 mg, after the factory trim).
  double initial_gyro_bias_std_radps = 0.0087;
  double initial_accel_bias_std_mps2 = 0.05;
  /// Magnitude of gravity in W (z up): g_w = (0, 0, −g_norm).
  double g_norm = 9.81;
  void validate() const;
};

/// One synthesized stream with its ground truth, sample for sample.
struct SynthesizedImu {
  std::vector<ImuSample> measured;          ///< what the sensor reports
  std::vector<ImuSample> truth;             ///< noise-free and bias-free f_b, ω_b
  std::vector<Eigen::Vector3d> gyro_bias;   ///< true b_g at each sample
  std::vector<Eigen::Vector3d> accel_bias;  ///< true b_a at each sample
};

/// One sample of a synthesized stream with its ground truth.
struct SynthesizedSample {
  ImuSample measured;
  ImuSample truth;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
};

class ImuSynthesizer;

/// The samples of ImuSynthesizer::generate one at a time, in constant memory (a 30-minute
/// stream at 200 Hz would otherwise hold 360 000 samples with their truths).
class ImuStream {
 public:
  /// The next sample; false at the end.
  bool next(SynthesizedSample* out);
  /// Samples in the whole stream.
  size_t size() const { return n_; }

 private:
  friend class ImuSynthesizer;
  ImuStream(const ImuSynthesizer& synth, int64_t lo_ns, size_t n, uint64_t seed);
  const ImuSynthesizer* synth_;
  int64_t lo_ns_;
  size_t n_;
  size_t k_ = 0;
  // Separate engines for biases and white noise, so that switching the noise off leaves the
  // bias draw unchanged.
  std::mt19937_64 bias_rng_;
  std::mt19937_64 noise_rng_;
  Eigen::Vector3d bg_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_ = Eigen::Vector3d::Zero();
};

/// Measurement model at time t (spline in W, gravity g_w):
///   ω_m = ω_b + b_g + n_g,   f_m = R_w_bᵀ (a_w − g_w) + b_a + n_a,
///   n ~ N(0, σ²/Δt) per sample,   b_{k+1} = b_k + N(0, σ_b² Δt).
class ImuSynthesizer {
 public:
  /// Throws ConfigError for bad options.
  ImuSynthesizer(const Se3Spline& spline_w_b, const ImuSynthesisOptions& options);

  /// The noise-free sample at t (seconds on the spline's clock).
  ImuSample trueSample(double t_s) const;

  /// Samples at t_k = t_start + round(k · 10⁹ / rate) ns while t_k ≤ t_end (both clamped to
  /// the spline's support). Deterministic for a given seed.
  SynthesizedImu generate(int64_t t_start_ns, int64_t t_end_ns, uint64_t seed) const;
  /// Over the whole spline.
  SynthesizedImu generate(uint64_t seed) const;
  /// The same samples as generate(t_start_ns, t_end_ns, seed), one at a time. The stream
  /// refers to this synthesizer, which must outlive it.
  ImuStream stream(int64_t t_start_ns, int64_t t_end_ns, uint64_t seed) const;
  /// The stamps generate(t_start_ns, t_end_ns, ·) gives, without synthesizing.
  std::vector<int64_t> sampleStamps(int64_t t_start_ns, int64_t t_end_ns) const;

  const ImuSynthesisOptions& options() const { return options_; }
  Eigen::Vector3d gravityWorld() const { return {0.0, 0.0, -options_.g_norm}; }

 private:
  const Se3Spline& spline_;
  ImuSynthesisOptions options_;
};

/// The VCU-RVI bags' accelerometer convention: a_file = −a / g_unit (g_unit = 9.8, the value the
/// authors' configs multiply by). Applied to a copy, gyro untouched.
std::vector<ImuSample> toInvertedGUnits(const std::vector<ImuSample>& samples, double g_unit = 9.8);

}  // namespace rgbdvio::sim
