// The paper's claim about HPnP (section V.A), measured: success rate and errors of HybridPnP and
// of the EPnP RANSAC baseline over randomized two-view problems, as the number of features with
// depth shrinks; then the time per solve (Google Benchmark).
//
//   bench_init_hpnp [--trials N] [--seed S] [--no_table] [--table_only] [benchmark flags]
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/init/epnp_ransac.h>
#include <rgbdvio/init/hybrid_pnp.h>
#include <rgbdvio/init/two_view_synthesis.h>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace rgbdvio;

namespace {

constexpr double kFocal = 459.357;  // VCU-RVI Structure Core
constexpr double kRotThresholdDeg = 1.0;
constexpr double kTransThresholdRel = 0.10;  // of the baseline
const int kDepthCounts[] = {2, 3, 4, 6, 10, 20, 50};

struct Stats {
  int trials = 0;
  int solved = 0;
  int success = 0;
  std::vector<double> rot_deg;
  std::vector<double> trans_rel;
  std::vector<double> trans_cm;
  double time_ms = 0.0;
  std::map<std::string, int> failures;  ///< reason → count
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

std::vector<std::unique_ptr<RelativePoseSolver>> makeSolvers(double pixel_sigma) {
  std::vector<std::unique_ptr<RelativePoseSolver>> s;
  HybridPnPOptions h;
  h.focal_length_px = kFocal;
  h.pixel_sigma_px = pixel_sigma;
  s.push_back(std::make_unique<HybridPnP>(h));  // default: joint refinement of R and t
  h.refine_rotation = false;
  s.push_back(std::make_unique<HybridPnP>(h));  // the paper's literal eq. 3: t alone, R from E
  EpnpRansacOptions e;
  e.focal_length_px = kFocal;
  s.push_back(std::make_unique<EpnpRansac>(e));
  return s;
}

TwoViewSynthesisOptions scenario(int num_depth, double pixel_sigma, bool outliers) {
  TwoViewSynthesisOptions o;
  o.focal_length_px = kFocal;
  o.num_features = 100;
  o.num_depth = num_depth;
  o.pixel_sigma_px = pixel_sigma;
  o.depth_noise = true;
  if (outliers) {
    o.outlier_fraction = 0.10;
    o.outlier_depth_fraction = 0.10;
  }
  return o;
}

void runTable(int trials, uint64_t seed, bool outliers) {
  std::printf(
      "\n%s: %d trials per row, seed %llu. success = rotation error < %.1f deg and |t - t_true| < %.0f %% "
      "of |t_true|\n",
      outliers ? "10 % track outliers + 10 % depth outliers" : "no outliers", trials,
      static_cast<unsigned long long>(seed), kRotThresholdDeg, 100.0 * kTransThresholdRel);
  std::printf(
      "| σ px | depth pts | method | success %% | solved %% | median rot err (deg) | median t err (%% of "
      "baseline) | median t err (cm) | ms/solve | failures |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (double sigma : {0.5, 1.0}) {
    const auto solvers = makeSolvers(sigma);
    for (int nd : kDepthCounts) {
      std::vector<Stats> stats(solvers.size());
      std::mt19937_64 rng(seed + 1000 * static_cast<uint64_t>(nd) + static_cast<uint64_t>(sigma * 10));
      for (int trial = 0; trial < trials; ++trial) {
        const TwoViewProblem p = makeTwoViewProblem(scenario(nd, sigma, outliers), rng);
        for (size_t s = 0; s < solvers.size(); ++s) {
          Stats& st = stats[s];
          ++st.trials;
          const auto t0 = std::chrono::steady_clock::now();
          const RelativePoseResult r = solvers[s]->solve(p.correspondences);
          st.time_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          if (!r.ok) {
            ++st.failures[toString(r.failure)];
            continue;
          }
          ++st.solved;
          const double rot = logSO3(r.R_ji.transpose() * p.R_ji).norm() * 180.0 / M_PI;
          const double terr = (r.t_ji - p.t_ji).norm();
          st.rot_deg.push_back(rot);
          st.trans_rel.push_back(terr / p.t_ji.norm());
          st.trans_cm.push_back(100.0 * terr);
          if (rot < kRotThresholdDeg && terr < kTransThresholdRel * p.t_ji.norm()) ++st.success;
        }
      }
      for (size_t s = 0; s < solvers.size(); ++s) {
        const Stats& st = stats[s];
        std::string why;
        for (const auto& [reason, count] : st.failures)
          why += (why.empty() ? "" : ", ") + reason + " " + std::to_string(count);
        std::printf("| %.1f | %d | %s | %.1f | %.1f | %.3f | %.1f | %.2f | %.2f | %s |\n", sigma, nd,
                    solvers[s]->name().c_str(), 100.0 * st.success / st.trials, 100.0 * st.solved / st.trials,
                    median(st.rot_deg), 100.0 * median(st.trans_rel), median(st.trans_cm), st.time_ms / st.trials,
                    why.c_str());
      }
      std::fflush(stdout);
    }
  }
}

void solveLoop(benchmark::State& state, const RelativePoseSolver& solver) {
  std::mt19937_64 rng(7);
  std::vector<TwoViewProblem> problems;
  for (int k = 0; k < 16; ++k) problems.push_back(makeTwoViewProblem(scenario(state.range(0), 1.0, false), rng));
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.solve(problems[k++ % problems.size()].correspondences));
  }
}

void BM_HybridPnP(benchmark::State& state) {
  HybridPnPOptions o;
  o.focal_length_px = kFocal;
  solveLoop(state, HybridPnP(o));
}
BENCHMARK(BM_HybridPnP)->Arg(2)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_HybridPnPFixedRotation(benchmark::State& state) {
  HybridPnPOptions o;
  o.focal_length_px = kFocal;
  o.refine_rotation = false;
  solveLoop(state, HybridPnP(o));
}
BENCHMARK(BM_HybridPnPFixedRotation)->Arg(2)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_EpnpRansac(benchmark::State& state) {
  EpnpRansacOptions o;
  o.focal_length_px = kFocal;
  solveLoop(state, EpnpRansac(o));
}
BENCHMARK(BM_EpnpRansac)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  int trials = 300;
  uint64_t seed = 42;
  bool table = true;
  bool timings = true;
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--trials") == 0 && i + 1 < argc) {
      trials = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::strcmp(argv[i], "--no_table") == 0) {
      table = false;
    } else if (std::strcmp(argv[i], "--table_only") == 0) {
      timings = false;
    } else {
      rest.push_back(argv[i]);
    }
  }
  // One thread for OpenCV's RANSAC loops, so that ms/solve is the cost on one core for both
  // methods (Ceres is already single-threaded here).
  cv::setNumThreads(1);
  if (table) {
    std::printf(
        "Two-view problems: 100 features, scene depth U(0.5, 8) m, depth readings only for points in "
        "[0.3, 5] m with the Structure Core noise, baseline U(5, 30) cm, rotation U(2, 15) deg, f = %.3f "
        "px, 640x480.\n",
        kFocal);
    runTable(trials, seed, false);
    runTable(trials, seed, true);
  }
  if (timings) {
    int n = static_cast<int>(rest.size());
    benchmark::Initialize(&n, rest.data());
    if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  }
  return 0;
}
