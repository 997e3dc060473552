// Time per frame of NanoDetDetector::detect (resize, normalise, cv::dnn forward, decode, NMS) on
// one thread:
//   wroma_bench_detector [--frames N] [--warmup N] [--threads N] [--model PATH] [IMAGE]
// IMAGE defaults to scikit-image's coffee.png ($RGBDVIO_TEXTURE_DIR or /usr/local/share/rgbdvio/
// textures); prints the wall time's mean, median and p99 and the CPU time per frame in ms.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <numeric>
#include <string>
#include <vector>

#include "wroma/nanodet_detector.h"

int main(int argc, char** argv) {
  int frames = 100;
  int warmup = 5;
  int threads = 1;
  const char* texture_dir = std::getenv("RGBDVIO_TEXTURE_DIR");
  std::string image_path =
      std::string(texture_dir != nullptr && *texture_dir != '\0' ? texture_dir : "/usr/local/share/rgbdvio/textures") +
      "/coffee.png";
  wroma::NanoDetOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << arg << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--frames") {
      frames = std::stoi(next());
    } else if (arg == "--warmup") {
      warmup = std::stoi(next());
    } else if (arg == "--threads") {
      threads = std::stoi(next());
    } else if (arg == "--model") {
      options.model_path = next();
    } else if (arg == "-h" || arg == "--help") {
      std::cout << "usage: wroma_bench_detector [--frames N] [--warmup N] [--threads N] [--model PATH] [IMAGE]\n";
      return 0;
    } else {
      image_path = arg;
    }
  }
  if (frames <= 0 || warmup < 0 || threads <= 0) {
    std::cerr << "--frames and --threads must be positive, --warmup >= 0\n";
    return 2;
  }
  cv::setNumThreads(threads);
  const cv::Mat image = cv::imread(image_path, cv::IMREAD_COLOR);
  if (image.empty()) {
    std::cerr << "cannot read " << image_path << "\n";
    return 1;
  }
  try {
    wroma::NanoDetDetector detector(options);
    size_t found = 0;
    for (int i = 0; i < warmup; ++i) found = detector.detect(image, 0).size();
    std::vector<double> ms;
    ms.reserve(frames);
    // Process CPU time beside the wall time: on a shared machine the wall time includes waiting
    // for a core, the CPU time does not.
    const std::clock_t cpu0 = std::clock();
    for (int i = 0; i < frames; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      found = detector.detect(image, 0).size();
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    const double cpu_ms = 1000.0 * static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC / frames;
    std::sort(ms.begin(), ms.end());
    const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / frames;
    const auto at = [&](double q) { return ms[std::min<size_t>(ms.size() - 1, static_cast<size_t>(q * ms.size()))]; };
    std::cout << "wroma_bench_detector: " << detector.name() << " " << options.input_width << "x"
              << options.input_height << " on " << image_path << " (" << image.cols << "x" << image.rows << "), "
              << threads << " thread(s), " << frames << " frames: mean " << mean << " ms, median " << at(0.5)
              << " ms, p99 " << at(0.99) << " ms, min " << ms.front() << " ms, max " << ms.back() << " ms; CPU "
              << cpu_ms << " ms/frame; " << found << " detection(s)\n";
  } catch (const std::exception& e) {
    std::cerr << "wroma_bench_detector: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
