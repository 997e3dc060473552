// RGB-D rendering of a sim::Scene: per-pixel ray casting into a colour image (mip-mapped
// texture sampling, edge anti-aliasing, lighting, exposure, vignetting, motion blur, image noise)
// and an aligned depth image with the Structure Core noise model, range limits, invalid
// discontinuities, dropouts and millimetre quantization.
#pragma once

#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/sim/scene.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace rgbdvio::sim {

struct RenderOptions {
  // ---- colour ----
  bool anti_aliasing = true;      ///< 4 rotated-grid samples on pixels along silhouettes and creases
  double lod_bias = 0.0;          ///< added to the mip level (log2 of the pixel footprint in texels)
  bool lighting = true;           ///< the scene's baked lighting; false: texture × tint only
  double read_noise_dn = 1.5;     ///< Gaussian read noise σ, in 8-bit digital numbers
  double shot_noise_gain = 0.04;  ///< shot noise variance per DN of signal (σ² = read² + gain · I)
  /// Auto-exposure as the camera does it: gain = (target / mean grey)^strength, clamped, from
  /// the frame itself (so brightness changes when the view does).
  bool auto_exposure = true;
  double auto_exposure_target_dn = 115.0;
  double auto_exposure_strength = 0.6;
  double exposure_gain_min = 0.4;
  double exposure_gain_max = 3.0;
  double exposure_gain = 1.0;    ///< fixed gain (× the per-call gain and the auto-exposure)
  double exposure_jitter = 0.0;  ///< σ of a random per-frame log-gain (seeded by frame_seed)
  double vignetting = 0.2;       ///< brightness loss at the image corners: gain = 1 − v · (r / r_corner)²
  /// Motion blur: this many poses between T_w_c_previous and T_w_c are averaged (≤ 1: off).
  int motion_blur_samples = 0;
  /// Fraction of the previous→current interval the shutter is open, centred on the current pose.
  double motion_blur_exposure = 0.3;

  // ---- depth ----
  bool depth_noise = true;
  /// σ_z(z) = a z² + b z + c for z > near_limit, σ_near below (Structure Core fit; docs/architecture.md).
  double depth_sigma_a = 0.00155816;
  double depth_sigma_b = -0.00362021;
  double depth_sigma_c = 0.00452812;
  double depth_sigma_near_m = 0.0007;
  double depth_sigma_near_limit_m = 0.75;
  /// Share of the noise variance that is spatially correlated (structured light matches a
  /// pattern over a window): a lattice of cells of depth_noise_cell_px, bilinearly interpolated
  /// and renormalized to unit variance; the rest is white per pixel.
  double depth_noise_correlation = 0.5;
  int depth_noise_cell_px = 8;
  /// A pixel is invalid when a 4-neighbour's true depth differs by more than this fraction of
  /// the nearer one (or one of them has no surface); the band is then dilated by band_px pixels.
  double depth_edge_threshold = 0.04;
  int depth_edge_band_px = 1;
  /// Invalid beyond this angle between the viewing ray and the surface normal (grazing).
  double depth_max_incidence_deg = 82.0;
  double depth_dropout_probability = 0.002;  ///< isolated invalid pixels
  double depth_hole_fraction = 0.01;         ///< area fraction of blob-shaped holes
  int depth_hole_cell_px = 12;               ///< size of those holes
  /// Flying pixels: a pixel of the discontinuity band whose 3×3 true depths span more than
  /// depth_edge_threshold reads, with this probability, a depth drawn uniformly between the
  /// nearest and farthest of them (the sensor's window straddles both surfaces) instead of none.
  double flying_pixel_probability = 0.0;
  bool quantize_depth = true;                ///< round to 1 / DepthSensorParams::depth_scale

  /// Everything that is not geometry off: no noise, no lighting, vignetting, exposure or AA.
  static RenderOptions ideal();
  void validate() const;
};

/// One frame as a real camera takes it: a rolling shutter (each band of rows with the pose of its
/// own time), the depth at its own time, moving objects at the frame's time.
struct FrameCapture {
  /// The colour camera's pose T_w_c dt seconds after the frame's time (that of its middle row).
  std::function<Transform(double dt_s)> camera_pose;
  Transform T_w_c_previous;  ///< for motion blur (global shutter only)
  double t_s = 0.0;          ///< the frame's time, for the scene's moving objects
  /// Row v is exposed at t + readout_s · (v / height − 1/2); 0: a global shutter.
  double readout_s = 0.0;
  int band_rows = 2;  ///< rows rendered with one pose under a rolling shutter
  /// The depth image is that of the pose at t + depth_offset_s (a global shutter).
  double depth_offset_s = 0.0;
  uint64_t frame_seed = 0;
  double exposure_gain = 1.0;       ///< × the gain, before the auto-exposure (which then counters it)
  double post_exposure_gain = 1.0;  ///< × the gain after the auto-exposure (the camera's own steps)
};

/// σ_z(z) of the options' depth noise model, metres.
double depthSigma(const RenderOptions& options, double z_m);

struct RenderedFrame {
  cv::Mat color;               ///< CV_8UC3 BGR
  cv::Mat depth_m;             ///< CV_32F, noisy, 0 = invalid
  cv::Mat depth_true_m;        ///< CV_32F, exact z (along the optical axis) of the surface hit, 0 = nothing
  cv::Mat primitive;           ///< CV_32S, index of the scene primitive hit at the pixel centre, −1 = none
  double exposure_gain = 1.0;  ///< the total gain applied to this frame
};

class RgbdRenderer {
 public:
  /// The scene must outlive the renderer. Throws ConfigError for invalid options or camera.
  RgbdRenderer(const Scene& scene, const PinholeCamera& camera, const DepthSensorParams& depth,
               const RenderOptions& options);

  /// Renders the view of camera pose T_w_c; T_w_c_previous is the previous frame's pose (for
  /// motion blur; pass T_w_c for none). frame_seed seeds every random effect of this frame.
  RenderedFrame render(const Transform& T_w_c, const Transform& T_w_c_previous, uint64_t frame_seed) const;
  /// Same with an extra exposure gain for this frame (e.g. a scripted light change).
  RenderedFrame render(const Transform& T_w_c, const Transform& T_w_c_previous, uint64_t frame_seed,
                       double exposure_gain) const;
  /// A frame as a real camera takes it (FrameCapture). With a global shutter, no depth offset and
  /// a static scene it is the frame of render(camera_pose(0), T_w_c_previous, seed, gain).
  RenderedFrame render(const FrameCapture& capture) const;

  const PinholeCamera& camera() const { return camera_; }
  const RenderOptions& options() const { return opt_; }

 private:
  struct Prepared;
  struct Buffers;
  struct ScratchPool;
  void prepare(const Transform& T_w_c, double t_s, std::vector<Prepared>* prims) const;
  void castPrimary(const std::vector<Prepared>& prims, Buffers* b) const;
  void shade(const std::vector<Prepared>& prims, const Transform& T_w_c, Buffers* b, float* rgb) const;
  bool traceSample(const Prepared* begin, const Prepared* end, int px, int py, float rx, float ry,
                   const Transform& T_w_c, float* rgb) const;
  void shadePixel(const Prepared& p, float rx, float ry, float t, float u, float v, const Transform& T_w_c, float* rgb,
                  float* cos_incidence) const;
  void shadeBowl(const Prepared& p, float rx, float ry, float t, const Transform& T_w_c, float* rgb,
                 float* cos_incidence) const;
  void renderColorPass(const Transform& T_w_c, double t_s, Buffers* b, float* rgb) const;
  void renderRollingPass(const FrameCapture& capture, Buffers* b, float* rgb) const;
  void renderDepthPass(const Transform& T_w_c, double t_s, Buffers* b) const;
  /// The 8-bit colour image and its gain from the linear colour rgb of the passes.
  void expose(const float* rgb, const FrameCapture& capture, RenderedFrame* out) const;
  /// out->depth_m from out->depth_true_m and the incidence of the depth pass b.
  void senseDepth(const Buffers& b, uint64_t frame_seed, RenderedFrame* out) const;

  const Scene* scene_;
  PinholeCamera camera_;
  DepthSensorParams depth_;
  RenderOptions opt_;
  int w_;
  int h_;
  std::vector<float> ray_x_;  // undistorted normalized ray (x, y, 1) through each pixel centre
  std::vector<float> ray_y_;
  std::vector<float> vignette_;  // per-pixel gain
  float ray_x_min_, ray_x_max_, ray_y_min_, ray_y_max_;
  std::vector<float> normal_table_;  // Φ⁻¹((i + 0.5) / 65536), for fast Gaussian noise
  // Frame buffers reused from one render() to the next (a fresh 10 MB per frame costs more in
  // page faults than the ray casting); one set per concurrent render() call, lent under a mutex.
  std::shared_ptr<ScratchPool> scratch_;
};

}  // namespace rgbdvio::sim
