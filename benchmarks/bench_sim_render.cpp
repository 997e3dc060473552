// Speed of the simulator's RGB-D renderer on one core: 640×480 frames of the indoor room along a
// handheld-like synthetic walk (frames/s in the "fps" counter), with the default sensor effects,
// with everything off, and with 4-pose motion blur; plus building the room, one texture sample,
// and the PNG encoding of a rendered frame: OpenCV's encoder with each zlib strategy, and the
// project's own encoder (sim/png_encoder.h) with each fixed filter.
//   build/bin/bench_sim_render [--benchmark_filter=...]
#include <rgbdvio/sim/png_encoder.h>
#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/sequence_writer.h>
#include <rgbdvio/sim/texture.h>

#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace {

using rgbdvio::PinholeCamera;
using rgbdvio::Transform;
using namespace rgbdvio::sim;

// 30 s at 30 Hz: an ellipse 4 m × 2 m at 1.4 m, the camera looking ahead and 25° outward,
// swaying (yaw ± 0.3 rad, pitch ± 0.15 rad) as a hand does.
std::vector<Transform> walk() {
  std::vector<Transform> poses;
  const double pi = 3.14159265358979323846;
  for (int k = 0; k < 900; ++k) {
    const double s = 2.0 * pi * k / 900.0;
    const Eigen::Vector3d p(2.0 * std::cos(s), 1.0 * std::sin(s), 1.4 + 0.05 * std::sin(7 * s));
    const double heading = std::atan2(std::cos(s), -2.0 * std::sin(s)) - 0.45 + 0.3 * std::sin(3 * s);
    const double pitch = -0.1 + 0.15 * std::sin(5 * s);
    const Eigen::Vector3d z_c(std::cos(heading) * std::cos(pitch), std::sin(heading) * std::cos(pitch),
                              std::sin(pitch));
    const Eigen::Vector3d x_c = z_c.cross(Eigen::Vector3d::UnitZ()).normalized();
    Eigen::Matrix3d R;
    R << x_c, z_c.cross(x_c), z_c;
    poses.emplace_back(R, p);
  }
  return poses;
}

struct Fixture {
  Fixture() : poses(walk()), scene(Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), SceneOptions{}, 1)) {}
  std::vector<Transform> poses;
  Scene scene;
  PinholeCamera camera{640, 480, 459.357, 459.764, 332.695, 258.998};
};

const Fixture& fixture() {
  static const Fixture f;  // built once, read-only afterwards
  return f;
}

void renderLoop(benchmark::State& state, const RenderOptions& options) {
  const Fixture& f = fixture();
  const RgbdRenderer renderer(f.scene, f.camera, rgbdvio::DepthSensorParams{}, options);
  size_t k = 1;
  for (auto _ : state) {
    const RenderedFrame frame = renderer.render(f.poses[k], f.poses[k - 1], k);
    benchmark::DoNotOptimize(frame.color.data);
    k = k + 1 < f.poses.size() ? k + 1 : 1;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderDefault(benchmark::State& state) {
  renderLoop(state, RenderOptions{});
}
BENCHMARK(BM_RenderDefault)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_RenderIdeal(benchmark::State& state) {
  renderLoop(state, RenderOptions::ideal());
}
BENCHMARK(BM_RenderIdeal)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The default with one effect off: where the default's time goes.
void BM_RenderDefaultWithout(benchmark::State& state) {
  RenderOptions o;
  switch (state.range(0)) {
    case 0: o.anti_aliasing = false; state.SetLabel("anti-aliasing off"); break;
    case 1: o.lighting = false; state.SetLabel("lighting off"); break;
    case 2: o.read_noise_dn = 0.0, o.shot_noise_gain = 0.0; state.SetLabel("image noise off"); break;
    default: o.depth_noise = false, o.depth_dropout_probability = 0.0, o.depth_hole_fraction = 0.0;
      state.SetLabel("depth noise and holes off"); break;
  }
  renderLoop(state, o);
}
BENCHMARK(BM_RenderDefaultWithout)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_RenderMotionBlur4(benchmark::State& state) {
  RenderOptions o;
  o.motion_blur_samples = 4;
  renderLoop(state, o);
}
BENCHMARK(BM_RenderMotionBlur4)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_BuildRoom(benchmark::State& state) {
  const std::vector<Transform> poses = walk();
  uint64_t seed = 1;
  for (auto _ : state) {
    const Scene scene = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), SceneOptions{}, seed++);
    benchmark::DoNotOptimize(scene.primitives().data());
  }
}
BENCHMARK(BM_BuildRoom)->Unit(benchmark::kMillisecond);

// One bilinear texture sample (lod ≤ 0) and one blended between two mip levels, over a
// 640×480 grid of coherent coordinates as a plane seen by the camera gives: ns per sample.
void BM_TextureSample(benchmark::State& state) {
  cv::Mat img(512, 512, CV_8UC3);
  cv::randu(img, 0, 255);
  Texture tex = Texture::fromImage(img, "random", "benchmark", 512);
  tex.setMirrored(true);
  const float lod = state.range(0) == 0 ? -1.0f : 1.5f;
  float acc = 0.0f;
  for (auto _ : state) {
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) acc += tex.sample(1.3f * x + 0.2f * y, 1.1f * y - 0.1f * x, lod)[0];
    }
  }
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations() * 640 * 480);
  state.SetLabel(state.range(0) == 0 ? "bilinear" : "two mip levels");
}
BENCHMARK(BM_TextureSample)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

// One default-rendered frame as the writer stores it: colour, or depth in uint16 millimetres.
cv::Mat renderedImage(bool depth) {
  const Fixture& f = fixture();
  const RgbdRenderer renderer(f.scene, f.camera, rgbdvio::DepthSensorParams{}, RenderOptions{});
  const RenderedFrame frame = renderer.render(f.poses[300], f.poses[299], 300);
  return depth ? depthToUint16(frame.depth_m, 1000.0) : frame.color;
}

// PNG encoding of that frame by OpenCV at level 1 with zlib's default strategy, Huffman-only
// and run-length (what the writer used before sim/png_encoder.h); bytes in the counter.
void BM_EncodePng(benchmark::State& state) {
  const bool depth = state.range(0) == 1;
  const cv::Mat image = renderedImage(depth);
  const int strategy = static_cast<int>(state.range(1));
  std::vector<uchar> bytes;
  for (auto _ : state) {
    cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY, strategy});
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
  const char* names[] = {"default", "filtered", "huffman-only", "run-length"};
  state.SetLabel(std::string(depth ? "depth " : "colour ") + names[strategy]);
}
BENCHMARK(BM_EncodePng)
    ->ArgsProduct({{0, 1}, {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY,
                            cv::IMWRITE_PNG_STRATEGY_RLE}})
    ->Unit(benchmark::kMillisecond);

// The project's encoder: range(0) colour/depth, range(1) the PngFilter, range(2) the PngDeflate.
void BM_EncodePngFixedFilter(benchmark::State& state) {
  const bool depth = state.range(0) == 1;
  const cv::Mat image = renderedImage(depth);
  const PngEncoding encoding{1, static_cast<PngDeflate>(state.range(2)), static_cast<PngFilter>(state.range(1))};
  std::vector<uint8_t> bytes;
  for (auto _ : state) {
    bytes = encodePng(image, encoding);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
  const char* filters[] = {"none", "sub", "up", "average", "paeth"};
  const char* deflates[] = {"default", "huffman-only", "run-length"};
  state.SetLabel(std::string(depth ? "depth " : "colour ") + filters[state.range(1)] + " " + deflates[state.range(2)]);
}
BENCHMARK(BM_EncodePngFixedFilter)->ArgsProduct({{0, 1}, {0, 1, 2, 3, 4}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
