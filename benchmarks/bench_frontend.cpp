// Front-end speed on one core: mean and p99 time per frame, split into detection, tracking,
// RANSAC and depth, on a synthetic 640×480 RGB-D sequence and on the real EuRoC clip (752×480).
//   bench_frontend [--frames N] [--detect-min-missing M] [--no-malloc-tuning] [--shared DIR]   (DIR holds
//   data/euroc-v1_01-clip; default
//   ../shared)
#include "../tests/test_frontend_scene.h"

#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/so3.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using rgbdvio::FeatureTracker;
using rgbdvio::FrameFeatures;
using rgbdvio::RgbdFrame;

struct Series {
  std::vector<double> detect, track, ransac, depth, total;
  std::vector<double> cpu;  ///< CPU time of the calling thread per track() call
  double features = 0.0;
  double with_depth = 0.0;
};

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

/// CPU time of this thread, ms: immune to the other processes sharing the cores, unlike the
/// tracker's steady_clock stage timings.
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

/// Plays `frames` forwards then backwards (a continuous motion) until `count` frames were tracked.
Series run(FeatureTracker& tracker, const std::vector<RgbdFrame>& frames, int count) {
  Series s;
  const int n = static_cast<int>(frames.size());
  int64_t t_ns = 0;
  for (int i = 0; i < count; ++i) {
    const int cycle = i % (2 * n - 2);
    const int k = cycle < n ? cycle : 2 * n - 2 - cycle;
    RgbdFrame f = frames[k];  // shallow: shares the pixel buffers
    f.t_ns = (t_ns += 33'333'333);
    const double cpu0 = threadCpuMs();
    const FrameFeatures ff = tracker.track(f);
    const double cpu_ms = threadCpuMs() - cpu0;
    if (i == 0) continue;  // the first frame only detects
    s.detect.push_back(ff.timing.detect_ms);
    s.track.push_back(ff.timing.track_ms);
    s.ransac.push_back(ff.timing.ransac_ms);
    s.depth.push_back(ff.timing.depth_ms);
    s.total.push_back(ff.timing.total_ms);
    s.cpu.push_back(cpu_ms);
    s.features += ff.features.size();
    s.with_depth += ff.num_with_depth;
  }
  s.features /= std::max<size_t>(1, s.total.size());
  s.with_depth /= std::max<size_t>(1, s.total.size());
  return s;
}

void print(const char* name, const Series& s) {
  std::printf("%-34s %6zu frames, %5.1f features (%5.1f with depth)\n", name, s.total.size(), s.features, s.with_depth);
  std::printf("  %-10s %8s %8s %8s   (wall clock, steady_clock; last row: thread CPU time)\n", "stage", "mean ms",
              "median", "p99");
  const std::pair<const char*, const std::vector<double>*> rows[] = {{"detect", &s.detect}, {"track", &s.track},
                                                                     {"ransac", &s.ransac}, {"depth", &s.depth},
                                                                     {"total", &s.total},   {"total CPU", &s.cpu}};
  for (const auto& [label, v] : rows) {
    std::printf("  %-10s %8.3f %8.3f %8.3f\n", label, mean(*v), quantile(*v, 0.5), quantile(*v, 0.99));
  }
}

}  // namespace

int main(int argc, char** argv) {
  int count = 300;
  rgbdvio::FeatureTrackerOptions options;
  bool malloc_tuning = true;
  // ../shared beside the project root (this file is <root>/benchmarks/bench_frontend.cpp).
  std::string shared = (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared").string();
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) count = std::max(2, std::atoi(argv[++i]));
    if (std::strcmp(argv[i], "--shared") == 0 && i + 1 < argc) shared = argv[++i];
    if (std::strcmp(argv[i], "--no-malloc-tuning") == 0) malloc_tuning = false;
    if (std::strcmp(argv[i], "--detect-min-missing") == 0 && i + 1 < argc)
      options.detect_min_missing = std::atoi(argv[++i]);
  }
  if (const char* env = std::getenv("RGBDVIO_SHARED_DIR")) shared = env;
  cv::setNumThreads(1);  // one core, as on the phone's budget
  if (malloc_tuning) {
    // OpenCV allocates multi-megabyte temporaries inside cornerMinEigenVal and friends on every
    // call; glibc serves them with fresh mmap pages and returns them on free, so each call pays
    // its page faults again (measured 10× slower on this VM). A real-time process keeps its
    // heap: no mmap for large blocks, no trimming.
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
  }
  std::printf("glibc malloc tuning (no mmap/trim of large blocks): %s\n", malloc_tuning ? "on" : "off");
  // Other processes on the same cores stretch wall-clock times: print the load with the figures.
  std::ifstream loadavg("/proc/loadavg");
  std::string load1;
  loadavg >> load1;
  std::printf("load average (1 min) at start: %s on %u hardware threads\n", load1.c_str(),
              std::thread::hardware_concurrency());

  // Synthetic: the two-plane scene of the tests with σ = 1 cm depth noise, a hand-held sweep of
  // 1 cm and 0.15° yaw per frame, 60 distinct frames played back and forth.
  {
    const rgbdvio::test::PlaneScene scene = rgbdvio::test::twoPlaneScene();
    std::vector<RgbdFrame> frames;
    for (int k = 0; k < 60; ++k) {
      const Eigen::Matrix3d R = rgbdvio::expSO3(Eigen::Vector3d(0.0, 0.0026 * k, 0.0009 * k));
      frames.push_back(scene.render(rgbdvio::Transform(R, Eigen::Vector3d(0.01 * k, 0.002 * k, 0.0)), 0, 0.01, k));
    }
    FeatureTracker tracker(scene.camera, options);
    print("synthetic 640x480 grey + depth", run(tracker, frames, count));
  }

  const std::string clip = shared + "/data/euroc-v1_01-clip";
  try {
    const rgbdvio::test::EurocCam0 cam0 = rgbdvio::test::readEurocCam0(clip);
    std::vector<RgbdFrame> frames;
    for (const std::string& path : cam0.image_paths) {
      RgbdFrame f;
      f.image = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (!f.image.empty()) frames.push_back(f);
    }
    FeatureTracker tracker(cam0.calibration.camera, options);
    print("EuRoC V1_01 clip 752x480 (no depth)", run(tracker, frames, count));
  } catch (const std::exception& e) {
    std::printf("EuRoC clip skipped (%s): %s\n", clip.c_str(), e.what());
  }
  return 0;
}
