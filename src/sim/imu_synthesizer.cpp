#include <rgbdvio/sim/imu_synthesizer.h>

#include <rgbdvio/error.h>
#include <rgbdvio/io/trajectory_io.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

namespace rgbdvio::sim {
namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

Eigen::Vector3d gaussian3(std::mt19937_64& rng, double sigma) {
  // std::normal_distribution's output is implementation-defined; Box–Muller on the engine's raw
  // 53-bit uniforms keeps the stream identical across standard libraries.
  const auto uniform = [&rng] { return (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0); };
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    out(k) = sigma * r * std::cos(2.0 * M_PI * uniform());
  }
  return out;
}

}  // namespace

void ImuSynthesisOptions::validate() const {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0 || rate_hz > 100000.0) {
    throw ConfigError("ImuSynthesisOptions: rate_hz must lie in (0, 100000], got " + fmt(rate_hz));
  }
  try {
    noise.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("ImuSynthesisOptions: ") + e.what());
  }
  if (!std::isfinite(initial_gyro_bias_std_radps) || initial_gyro_bias_std_radps < 0.0) {
    throw ConfigError("ImuSynthesisOptions: initial_gyro_bias_std_radps must be >= 0, got " +
                      fmt(initial_gyro_bias_std_radps));
  }
  if (!std::isfinite(initial_accel_bias_std_mps2) || initial_accel_bias_std_mps2 < 0.0) {
    throw ConfigError("ImuSynthesisOptions: initial_accel_bias_std_mps2 must be >= 0, got " +
                      fmt(initial_accel_bias_std_mps2));
  }
  if (!std::isfinite(g_norm) || g_norm <= 0.0) {
    throw ConfigError("ImuSynthesisOptions: g_norm must be positive, got " + fmt(g_norm));
  }
}

ImuSynthesizer::ImuSynthesizer(const Se3Spline& spline_w_b, const ImuSynthesisOptions& options)
    : spline_(spline_w_b), options_(options) {
  options_.validate();
}

ImuSample ImuSynthesizer::trueSample(double t_s) const {
  const SplineState s = spline_.evaluate(t_s);
  ImuSample out;
  out.t_ns = secondsToNs(t_s);
  out.gyro = s.omega_b;
  out.accel = s.T_w_b.rotation().conjugate() * (s.a_w - gravityWorld());
  return out;
}

SynthesizedImu ImuSynthesizer::generate(uint64_t seed) const {
  return generate(secondsToNs(spline_.startTime()), secondsToNs(spline_.endTime()), seed);
}

SynthesizedImu ImuSynthesizer::generate(int64_t t_start_ns, int64_t t_end_ns, uint64_t seed) const {
  const int64_t lo = std::max(t_start_ns, secondsToNs(spline_.startTime()));
  const int64_t hi = std::min(t_end_ns, secondsToNs(spline_.endTime()));
  SynthesizedImu out;
  if (hi < lo) return out;
  const double period_ns = 1e9 / options_.rate_hz;
  const auto n = static_cast<size_t>(std::floor(static_cast<double>(hi - lo) / period_ns + 1e-9)) + 1;
  out.measured.reserve(n);
  out.truth.reserve(n);
  out.gyro_bias.reserve(n);
  out.accel_bias.reserve(n);

  // Separate engines for biases and white noise, so that switching the noise off leaves the
  // bias draw unchanged.
  std::mt19937_64 bias_rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::mt19937_64 noise_rng(seed * 0xbf58476d1ce4e5b9ULL + 1);
  Eigen::Vector3d bg = gaussian3(bias_rng, options_.initial_gyro_bias_std_radps);
  Eigen::Vector3d ba = gaussian3(bias_rng, options_.initial_accel_bias_std_mps2);
  const double dt = 1.0 / options_.rate_hz;
  const ImuNoise& nz = options_.noise;
  for (size_t k = 0; k < n; ++k) {
    const int64_t t_ns = lo + static_cast<int64_t>(std::llround(static_cast<double>(k) * period_ns));
    ImuSample truth = trueSample(nsToSeconds(t_ns));
    truth.t_ns = t_ns;
    ImuSample meas = truth;
    if (k > 0 && options_.add_noise) {
      bg += gaussian3(bias_rng, nz.gyroBiasStepStd(dt));
      ba += gaussian3(bias_rng, nz.accelBiasStepStd(dt));
    }
    meas.gyro += bg;
    meas.accel += ba;
    if (options_.add_noise) {
      meas.gyro += gaussian3(noise_rng, nz.gyroNoiseStd(dt));
      meas.accel += gaussian3(noise_rng, nz.accelNoiseStd(dt));
    }
    out.truth.push_back(truth);
    out.measured.push_back(meas);
    out.gyro_bias.push_back(bg);
    out.accel_bias.push_back(ba);
  }
  return out;
}

std::vector<ImuSample> toInvertedGUnits(const std::vector<ImuSample>& samples, double g_unit) {
  if (!(g_unit > 0.0)) throw InputError("toInvertedGUnits: g_unit must be positive, got " + fmt(g_unit));
  std::vector<ImuSample> out = samples;
  for (auto& s : out) s.accel = -s.accel / g_unit;
  return out;
}

}  // namespace rgbdvio::sim
