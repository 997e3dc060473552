// RGB-D ray casting of a sim::Scene with colour and depth sensor effects: the renderer's set-up
// (per-pixel rays, vignetting, the normal variate table), its frame buffers, and render(), which
// runs the passes of a frame and hands their output to the exposure and the depth sensor model.
// The pieces: renderer_ray_casting.cpp, renderer_shading.cpp, renderer_passes.cpp,
// renderer_exposure.cpp, renderer_depth_sensor.cpp, render_options.cpp.
#include "render_noise_sources.h"
#include "renderer_internal.h"

#include <rgbdvio/error.h>
#include <rgbdvio/sim/renderer.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace rgbdvio::sim {

struct RgbdRenderer::ScratchPool {
  struct Set {
    // The motion-blur buffers are sized on first use.
    explicit Set(size_t n) : main(n), blur(0), depth(0), rgb(3 * n) {}
    Buffers main, blur, depth;
    std::vector<float> rgb, acc, tmp;
  };
  // A set lent to one render() call, returned to the pool when the call ends.
  class Lease {
   public:
    explicit Lease(ScratchPool& pool) : pool_(pool), set_(pool.acquire()) {}
    ~Lease() { pool_.release(std::move(set_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Set& operator*() const { return *set_; }

   private:
    ScratchPool& pool_;
    std::unique_ptr<Set> set_;
  };
  explicit ScratchPool(size_t n) : pixels(n) {}
  // A free set, or a new one when every set is busy in another thread's render(). Sets are
  // kept, so each concurrent caller page-faults its buffers in once, not once per frame.
  std::unique_ptr<Set> acquire() {
    std::lock_guard<std::mutex> lock(mutex);
    if (free.empty()) return std::make_unique<Set>(pixels);
    std::unique_ptr<Set> set = std::move(free.back());
    free.pop_back();
    return set;
  }
  void release(std::unique_ptr<Set> set) {
    std::lock_guard<std::mutex> lock(mutex);
    free.push_back(std::move(set));
  }
  const size_t pixels;
  std::mutex mutex;
  std::vector<std::unique_ptr<Set>> free;
};

RgbdRenderer::RgbdRenderer(const Scene& scene, const PinholeCamera& camera, const DepthSensorParams& depth,
                           const RenderOptions& options)
    : scene_(&scene), camera_(camera), depth_(depth), opt_(options), w_(camera.width()), h_(camera.height()) {
  camera_.validate();
  depth_.validate();
  opt_.validate();
  const size_t n = static_cast<size_t>(w_) * static_cast<size_t>(h_);
  scratch_ = std::make_shared<ScratchPool>(n);
  ray_x_.resize(n);
  ray_y_.resize(n);
  vignette_.resize(n);
  ray_x_min_ = ray_y_min_ = std::numeric_limits<float>::infinity();
  ray_x_max_ = ray_y_max_ = -std::numeric_limits<float>::infinity();
  const double rc2 = std::max({camera.cx() * camera.cx(), (w_ - 1 - camera.cx()) * (w_ - 1 - camera.cx())}) +
                     std::max({camera.cy() * camera.cy(), (h_ - 1 - camera.cy()) * (h_ - 1 - camera.cy())});
  for (int y = 0; y < h_; ++y) {
    for (int x = 0; x < w_; ++x) {
      const Eigen::Vector2d xy = camera_.pixelToNormalized(Eigen::Vector2d(x, y));
      const size_t i = static_cast<size_t>(y) * w_ + x;
      ray_x_[i] = static_cast<float>(xy.x());
      ray_y_[i] = static_cast<float>(xy.y());
      ray_x_min_ = std::min(ray_x_min_, ray_x_[i]);
      ray_x_max_ = std::max(ray_x_max_, ray_x_[i]);
      ray_y_min_ = std::min(ray_y_min_, ray_y_[i]);
      ray_y_max_ = std::max(ray_y_max_, ray_y_[i]);
      const double r2 = ((x - camera.cx()) * (x - camera.cx()) + (y - camera.cy()) * (y - camera.cy())) / rc2;
      vignette_[i] = static_cast<float>(1.0 - opt_.vignetting * r2);
    }
  }
  // Equiprobable quantiles, rescaled to unit variance (the truncated tails lose 0.03 %).
  normal_table_.resize(65536);
  double var = 0.0;
  for (size_t i = 0; i < normal_table_.size(); ++i) {
    const double v = detail::inverseNormalCdf((static_cast<double>(i) + 0.5) / 65536.0);
    normal_table_[i] = static_cast<float>(v);
    var += v * v;
  }
  const float s = static_cast<float>(1.0 / std::sqrt(var / 65536.0));
  for (float& v : normal_table_) v *= s;
}

RenderedFrame RgbdRenderer::render(const Transform& T_w_c, const Transform& T_w_c_previous, uint64_t frame_seed) const {
  return render(T_w_c, T_w_c_previous, frame_seed, 1.0);
}

RenderedFrame RgbdRenderer::render(const Transform& T_w_c, const Transform& T_w_c_previous, uint64_t frame_seed,
                                   double exposure_gain) const {
  FrameCapture c;
  c.camera_pose = [&T_w_c](double) { return T_w_c; };
  c.T_w_c_previous = T_w_c_previous;
  c.frame_seed = frame_seed;
  c.exposure_gain = exposure_gain;
  return render(c);
}

RenderedFrame RgbdRenderer::render(const FrameCapture& c) const {
  const double exposure_gain = c.exposure_gain;
  const uint64_t frame_seed = c.frame_seed;
  if (!(exposure_gain > 0.0) || !std::isfinite(exposure_gain)) {
    throw InputError("RgbdRenderer::render: exposure_gain must be finite and > 0, got " +
                     std::to_string(exposure_gain));
  }
  if (!c.camera_pose) throw InputError("RgbdRenderer::render: FrameCapture::camera_pose is empty");
  if (!(c.readout_s >= 0.0) || !std::isfinite(c.readout_s) || c.band_rows < 1 || !std::isfinite(c.depth_offset_s)) {
    throw InputError("RgbdRenderer::render: FrameCapture needs readout_s >= 0, band_rows >= 1, a finite depth offset");
  }
  const bool rolling = c.readout_s > 0.0;
  const Transform T_w_c = c.camera_pose(0.0);
  const Transform& T_w_c_previous = c.T_w_c_previous;
  const size_t n = static_cast<size_t>(w_) * h_;
  const ScratchPool::Lease lease(*scratch_);
  ScratchPool::Set& pool = *lease;
  Buffers& b = pool.main;
  std::vector<float>& rgb = pool.rgb;
  if (rolling) {
    renderRollingPass(c, &b, rgb.data());
  } else {
    renderColorPass(T_w_c, c.t_s, &b, rgb.data());
  }

  // Motion blur: the shutter is open over a fraction of the inter-frame interval centred on the
  // current pose (so the blurred image stays centred on the ground-truth pose); poses beyond the
  // current one are extrapolated along the same motion.
  if (!rolling && opt_.motion_blur_samples >= 2 && opt_.motion_blur_exposure > 0.0 &&
      !T_w_c_previous.isApprox(T_w_c, 1e-12)) {
    if (pool.blur.z.size() != n) pool.blur = Buffers(n), pool.tmp.resize(3 * n);
    std::vector<float>& acc = pool.acc;
    acc.assign(3 * n, 0.0f);
    const int k_max = opt_.motion_blur_samples;
    for (int k = 0; k < k_max; ++k) {
      const double s = 1.0 + opt_.motion_blur_exposure * ((k + 0.5) / k_max - 0.5);
      renderColorPass(interpolate(T_w_c_previous, T_w_c, s), c.t_s, &pool.blur, pool.tmp.data());
      for (size_t i = 0; i < 3 * n; ++i) acc[i] += pool.tmp[i];
    }
    const float inv = 1.0f / static_cast<float>(k_max);
    for (size_t i = 0; i < 3 * n; ++i) rgb[i] = acc[i] * inv;
  }

  RenderedFrame out;
  expose(rgb.data(), c, &out);

  // ---- depth: of the colour pass, or of the depth sensor's own time (global shutter) ----
  const Buffers* bd = &b;
  if (rolling || c.depth_offset_s != 0.0) {
    if (pool.depth.z.size() != n) pool.depth = Buffers(n);
    renderDepthPass(c.camera_pose(c.depth_offset_s), c.t_s + c.depth_offset_s, &pool.depth);
    bd = &pool.depth;
  }
  out.depth_true_m.create(h_, w_, CV_32F);
  out.primitive.create(h_, w_, CV_32S);
  for (int y = 0; y < h_; ++y) {
    float* zt = out.depth_true_m.ptr<float>(y);
    int* pr = out.primitive.ptr<int>(y);
    for (int x = 0; x < w_; ++x) {
      const size_t i = static_cast<size_t>(y) * w_ + x;
      const bool hit = bd->id[i] >= 0;
      zt[x] = hit ? bd->z[i] : 0.0f;
      pr[x] = hit ? bd->prims[static_cast<size_t>(bd->id[i])].index : -1;
    }
  }
  senseDepth(*bd, frame_seed, &out);
  return out;
}

}  // namespace rgbdvio::sim
