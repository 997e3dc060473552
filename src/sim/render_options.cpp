// RenderOptions: the ideal preset, validation, and the depth noise model σ_z(z).
#include <rgbdvio/error.h>
#include <rgbdvio/sim/renderer.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace rgbdvio::sim {
namespace {

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw ConfigError("RenderOptions." + field + ": expected " + expected);
}

}  // namespace

RenderOptions RenderOptions::ideal() {
  RenderOptions o;
  o.anti_aliasing = false;
  o.lighting = false;
  o.read_noise_dn = 0.0;
  o.shot_noise_gain = 0.0;
  o.auto_exposure = false;
  o.exposure_jitter = 0.0;
  o.vignetting = 0.0;
  o.motion_blur_samples = 0;
  o.depth_noise = false;
  o.depth_edge_threshold = 0.0;
  o.depth_max_incidence_deg = 90.0;
  o.depth_dropout_probability = 0.0;
  o.depth_hole_fraction = 0.0;
  o.quantize_depth = false;
  return o;
}

void RenderOptions::validate() const {
  const auto finite_ge0 = [](double v) { return std::isfinite(v) && v >= 0.0; };
  require(std::isfinite(lod_bias), "lod_bias", "a finite number");
  require(finite_ge0(read_noise_dn), "read_noise_dn", ">= 0");
  require(finite_ge0(shot_noise_gain), "shot_noise_gain", ">= 0");
  require(finite_ge0(auto_exposure_target_dn) && auto_exposure_target_dn > 0, "auto_exposure_target_dn", "> 0");
  require(finite_ge0(auto_exposure_strength) && auto_exposure_strength <= 1.0, "auto_exposure_strength", "in [0, 1]");
  require(finite_ge0(exposure_gain_min) && exposure_gain_min > 0, "exposure_gain_min", "> 0");
  require(std::isfinite(exposure_gain_max) && exposure_gain_max >= exposure_gain_min, "exposure_gain_max",
          ">= exposure_gain_min");
  require(finite_ge0(exposure_gain) && exposure_gain > 0, "exposure_gain", "> 0");
  require(finite_ge0(exposure_jitter), "exposure_jitter", ">= 0");
  require(finite_ge0(vignetting) && vignetting < 1.0, "vignetting", "in [0, 1)");
  require(motion_blur_samples >= 0 && motion_blur_samples <= 64, "motion_blur_samples", "in 0..64");
  require(finite_ge0(motion_blur_exposure) && motion_blur_exposure <= 1.0, "motion_blur_exposure", "in [0, 1]");
  require(std::isfinite(depth_sigma_a) && std::isfinite(depth_sigma_b) && std::isfinite(depth_sigma_c),
          "depth_sigma_a/b/c", "finite coefficients");
  require(finite_ge0(depth_sigma_near_m), "depth_sigma_near_m", ">= 0");
  require(finite_ge0(depth_sigma_near_limit_m), "depth_sigma_near_limit_m", ">= 0");
  require(finite_ge0(depth_noise_correlation) && depth_noise_correlation <= 1.0, "depth_noise_correlation",
          "in [0, 1]");
  require(depth_noise_cell_px >= 1 && depth_noise_cell_px <= 256, "depth_noise_cell_px", "in 1..256");
  require(finite_ge0(depth_edge_threshold), "depth_edge_threshold", ">= 0 (0: off)");
  require(depth_edge_band_px >= 0 && depth_edge_band_px <= 20, "depth_edge_band_px", "in 0..20");
  require(std::isfinite(depth_max_incidence_deg) && depth_max_incidence_deg > 0 && depth_max_incidence_deg <= 90,
          "depth_max_incidence_deg", "in (0, 90]");
  require(finite_ge0(depth_dropout_probability) && depth_dropout_probability < 1.0, "depth_dropout_probability",
          "in [0, 1)");
  require(finite_ge0(depth_hole_fraction) && depth_hole_fraction < 1.0, "depth_hole_fraction", "in [0, 1)");
  require(depth_hole_cell_px >= 1 && depth_hole_cell_px <= 256, "depth_hole_cell_px", "in 1..256");
  require(finite_ge0(flying_pixel_probability) && flying_pixel_probability <= 1.0, "flying_pixel_probability",
          "in [0, 1]");
}

double depthSigma(const RenderOptions& o, double z_m) {
  if (z_m <= o.depth_sigma_near_limit_m) return o.depth_sigma_near_m;
  return std::max(0.0, (o.depth_sigma_a * z_m + o.depth_sigma_b) * z_m + o.depth_sigma_c);
}

}  // namespace rgbdvio::sim
