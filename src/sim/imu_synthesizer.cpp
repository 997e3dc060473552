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

namespace {
// The sample grid: t_k = lo + round(k · 10⁹ / rate) ns for k < n, inside the spline's support.
struct SampleGrid {
  int64_t lo = 0;
  size_t n = 0;
};
SampleGrid sampleGrid(const Se3Spline& spline, double rate_hz, int64_t t_start_ns, int64_t t_end_ns) {
  const int64_t lo = std::max(t_start_ns, secondsToNs(spline.startTime()));
  const int64_t hi = std::min(t_end_ns, secondsToNs(spline.endTime()));
  if (hi < lo) return {lo, 0};
  const double period_ns = 1e9 / rate_hz;
  return {lo, static_cast<size_t>(std::floor(static_cast<double>(hi - lo) / period_ns + 1e-9)) + 1};
}
int64_t gridStamp(int64_t lo, size_t k, double rate_hz) {
  return lo + static_cast<int64_t>(std::llround(static_cast<double>(k) * (1e9 / rate_hz)));
}
}  // namespace

ImuStream::ImuStream(const ImuSynthesizer& synth, int64_t lo_ns, size_t n, uint64_t seed)
    : synth_(&synth), lo_ns_(lo_ns), n_(n), bias_rng_(seed ^ 0x9e3779b97f4a7c15ULL),
      noise_rng_(seed * 0xbf58476d1ce4e5b9ULL + 1) {
  const ImuSynthesisOptions& o = synth.options();
  bg_ = gaussian3(bias_rng_, o.initial_gyro_bias_std_radps);
  ba_ = gaussian3(bias_rng_, o.initial_accel_bias_std_mps2);
}

bool ImuStream::next(SynthesizedSample* out) {
  if (k_ >= n_) return false;
  const ImuSynthesisOptions& o = synth_->options();
  const int64_t t_ns = gridStamp(lo_ns_, k_, o.rate_hz);
  const double dt = 1.0 / o.rate_hz;
  const ImuNoise& nz = o.noise;
  ImuSample truth = synth_->trueSample(nsToSeconds(t_ns));
  truth.t_ns = t_ns;
  ImuSample meas = truth;
  if (k_ > 0 && o.add_noise) {
    bg_ += gaussian3(bias_rng_, nz.gyroBiasStepStd(dt));
    ba_ += gaussian3(bias_rng_, nz.accelBiasStepStd(dt));
  }
  meas.gyro += bg_;
  meas.accel += ba_;
  if (o.add_noise) {
    meas.gyro += gaussian3(noise_rng_, nz.gyroNoiseStd(dt));
    meas.accel += gaussian3(noise_rng_, nz.accelNoiseStd(dt));
  }
  out->measured = meas;
  out->truth = truth;
  out->gyro_bias = bg_;
  out->accel_bias = ba_;
  ++k_;
  return true;
}

ImuStream ImuSynthesizer::stream(int64_t t_start_ns, int64_t t_end_ns, uint64_t seed) const {
  const SampleGrid g = sampleGrid(spline_, options_.rate_hz, t_start_ns, t_end_ns);
  return ImuStream(*this, g.lo, g.n, seed);
}

std::vector<int64_t> ImuSynthesizer::sampleStamps(int64_t t_start_ns, int64_t t_end_ns) const {
  const SampleGrid g = sampleGrid(spline_, options_.rate_hz, t_start_ns, t_end_ns);
  std::vector<int64_t> out(g.n);
  for (size_t k = 0; k < g.n; ++k) out[k] = gridStamp(g.lo, k, options_.rate_hz);
  return out;
}

SynthesizedImu ImuSynthesizer::generate(int64_t t_start_ns, int64_t t_end_ns, uint64_t seed) const {
  ImuStream s = stream(t_start_ns, t_end_ns, seed);
  SynthesizedImu out;
  out.measured.reserve(s.size());
  out.truth.reserve(s.size());
  out.gyro_bias.reserve(s.size());
  out.accel_bias.reserve(s.size());
  SynthesizedSample x;
  while (s.next(&x)) {
    out.measured.push_back(x.measured);
    out.truth.push_back(x.truth);
    out.gyro_bias.push_back(x.gyro_bias);
    out.accel_bias.push_back(x.accel_bias);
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
