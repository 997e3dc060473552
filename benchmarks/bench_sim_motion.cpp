// Simulator motion figures for docs/simulator.md: spline fit residual and time on every VCU-RVI
// ground truth (counters rms_mm, max_mm, rms_deg, gaps), spline evaluation and IMU synthesis
// speed, and how far noise-free IMU integrated with the project's preintegration drifts from
// the spline in 60 s at several rates.
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/builtin_trajectories.h>
#include <rgbdvio/sim/imu_synthesizer.h>
#include <rgbdvio/sim/se3_spline.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <string>

namespace {

using namespace rgbdvio;
using namespace rgbdvio::sim;

std::string groundTruthPath(const std::string& sequence) {
  const char* env = std::getenv("RGBDVIO_SHARED_DIR");
  const std::string shared = env != nullptr ? env : "../shared";
  return shared + "/data/vcu-rvi/groundtruth/" + sequence + ".tum";
}

void BM_FitVcuRvi(benchmark::State& state, const std::string& sequence, double knot_interval_s) {
  const std::string path = groundTruthPath(sequence);
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("not found: " + path + " (run from the project root or set RGBDVIO_SHARED_DIR)").c_str());
    return;
  }
  const Trajectory gt = readTumTrajectory(path);
  Se3SplineFitOptions o;
  o.knot_interval_s = knot_interval_s;
  Se3SplineFitReport rep;
  for (auto _ : state) {
    Se3Spline s = Se3Spline::fit(gt, o, &rep);
    benchmark::DoNotOptimize(s);
  }
  state.counters["rms_mm"] = 1e3 * rep.rms_position_error_m;
  state.counters["max_mm"] = 1e3 * rep.max_position_error_m;
  state.counters["rms_deg"] = rep.rms_rotation_error_rad * 180.0 / M_PI;
  state.counters["gaps"] = static_cast<double>(rep.num_gaps_bridged);
  state.counters["max_gap_s"] = rep.max_gap_s;
  state.counters["duration_s"] = nsToSeconds(gt.back().t_ns - gt.front().t_ns);
}

void registerFits() {
  for (const char* seq :
       {"lab_simple1", "lab_simple2", "lab_motion1", "lab_motion2", "lab_dynamic1", "lab_light4", "lab_manual2"}) {
    benchmark::RegisterBenchmark((std::string("BM_FitVcuRvi/") + seq).c_str(), BM_FitVcuRvi, seq, 0.05)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  // The knot interval's effect on the real handheld motion.
  for (double dt : {0.025, 0.1}) {
    benchmark::RegisterBenchmark(("BM_FitVcuRvi/lab_motion2/knot_" + std::to_string(dt)).c_str(), BM_FitVcuRvi,
                                 "lab_motion2", dt)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
}

void BM_SplineEvaluate(benchmark::State& state) {
  const Se3Spline s = makeBuiltinTrajectory("handheld_loop");
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.evaluate(t));
    t += 0.0013;
    if (t > 59.0) t = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SplineEvaluate);

// A 60 s stream at 200 Hz with noise: items = samples.
void BM_ImuSynthesis60s(benchmark::State& state) {
  const Se3Spline s = makeBuiltinTrajectory("handheld_loop", 60.0);
  const ImuSynthesizer synth(s, {});
  size_t n = 0;
  for (auto _ : state) {
    const SynthesizedImu imu = synth.generate(1);
    n += imu.measured.size();
    benchmark::DoNotOptimize(imu.measured.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(n));
}
BENCHMARK(BM_ImuSynthesis60s)->Unit(benchmark::kMillisecond);

// Noise-free IMU of a spline integrated in one preintegration over 60 s: counter err_mm.
void BM_IntegrationDrift(benchmark::State& state, const std::string& source) {
  Se3Spline s;
  if (source == "handheld_loop") {
    s = makeBuiltinTrajectory("handheld_loop", 60.0);
  } else {
    const std::string path = groundTruthPath(source);
    if (!std::filesystem::exists(path)) {
      state.SkipWithError(("not found: " + path).c_str());
      return;
    }
    // VCU-RVI's frame is not gravity-aligned; held upright is close enough for a drift figure.
    const Se3Spline raw = Se3Spline::fit(readTumTrajectory(path));
    s = raw.transformed(
        Transform(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 0, -1)),
                  Eigen::Vector3d::Zero()));
  }
  ImuSynthesisOptions o;
  o.rate_hz = static_cast<double>(state.range(0));
  o.add_noise = false;
  o.initial_gyro_bias_std_radps = 0.0;
  o.initial_accel_bias_std_mps2 = 0.0;
  const ImuSynthesizer synth(s, o);
  const int64_t t0 = secondsToNs(s.startTime());
  double err = 0.0;
  for (auto _ : state) {
    const SynthesizedImu imu = synth.generate(t0, t0 + secondsToNs(60.0), 1);
    Preintegration pre(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), o.noise);
    for (const auto& m : imu.measured) benchmark::DoNotOptimize(pre.add(m));
    const double ta = nsToSeconds(imu.measured.front().t_ns);
    const double tb = nsToSeconds(imu.measured.back().t_ns);
    NavState x0;
    x0.p_w_b = s.position(ta);
    x0.q_w_b = s.rotation(ta);
    x0.v_w_b = s.velocityWorld(ta);
    err = (pre.predict(x0, synth.gravityWorld()).p_w_b - s.position(tb)).norm();
  }
  state.counters["err_mm"] = 1e3 * err;
}

void registerDrift() {
  for (const char* src : {"handheld_loop", "lab_motion2"}) {
    benchmark::RegisterBenchmark((std::string("BM_IntegrationDrift/") + src).c_str(), BM_IntegrationDrift, src)
        ->Arg(200)
        ->Arg(1000)
        ->Arg(2000)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
}

}  // namespace

int main(int argc, char** argv) {
  registerFits();
  registerDrift();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
