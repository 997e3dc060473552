// Cost of the IMU math: SO(3) exp/log, one preintegration step, one keyframe interval
// (200 Hz IMU, 10 Hz keyframes → 20 steps) and a full repropagation.
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

using namespace rgbdvio;

namespace {

std::vector<ImuSample> motion(int n) {
  std::vector<ImuSample> out;
  for (int k = 0; k < n; ++k) {
    const double t = 0.005 * k;
    out.push_back({k * 5'000'000LL, Eigen::Vector3d(0.3 * std::sin(t), 0.2, -0.4 * std::cos(2 * t)),
                   Eigen::Vector3d(0.5, 9.7, 0.3 * std::sin(3 * t))});
  }
  return out;
}

void BM_ExpSO3(benchmark::State& state) {
  Eigen::Vector3d phi(0.1, -0.2, 0.3);
  for (auto _ : state) {
    benchmark::DoNotOptimize(phi);
    benchmark::DoNotOptimize(expSO3(phi));
  }
}
BENCHMARK(BM_ExpSO3);

void BM_LogSO3(benchmark::State& state) {
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.1, -0.2, 0.3));
  for (auto _ : state) {
    benchmark::DoNotOptimize(R);
    benchmark::DoNotOptimize(logSO3(R));
  }
}
BENCHMARK(BM_LogSO3);

void BM_ExpQuaternion(benchmark::State& state) {
  Eigen::Vector3d phi(0.1, -0.2, 0.3);
  for (auto _ : state) {
    benchmark::DoNotOptimize(phi);
    benchmark::DoNotOptimize(expQuaternion(phi));
  }
}
BENCHMARK(BM_ExpQuaternion);

// Per IMU sample: the mean of adding a long stream, reported per sample.
void BM_PreintegrationPerSample(benchmark::State& state) {
  const std::vector<ImuSample> s = motion(2001);
  for (auto _ : state) {
    Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
    for (const ImuSample& x : s) benchmark::DoNotOptimize(p.add(x));
    benchmark::DoNotOptimize(p.covariance());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s.size() - 1));
}
BENCHMARK(BM_PreintegrationPerSample);

// Per keyframe interval: 0.1 s of 200 Hz IMU (21 samples, 20 steps).
void BM_PreintegrationPerKeyframeInterval(benchmark::State& state) {
  const std::vector<ImuSample> s = motion(21);
  for (auto _ : state) {
    Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
    for (const ImuSample& x : s) benchmark::DoNotOptimize(p.add(x));
    benchmark::DoNotOptimize(p.covariance());
  }
}
BENCHMARK(BM_PreintegrationPerKeyframeInterval);

void BM_RepropagateKeyframeInterval(benchmark::State& state) {
  Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  for (const ImuSample& x : motion(21)) benchmark::DoNotOptimize(p.add(x));
  const Eigen::Vector3d ba(0.01, 0.02, 0.03);
  for (auto _ : state) {
    p.repropagate(ba, Eigen::Vector3d::Zero());
    benchmark::DoNotOptimize(p.deltaP());
  }
}
BENCHMARK(BM_RepropagateKeyframeInterval);

}  // namespace

BENCHMARK_MAIN();
