#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_options.h>

#include <rgbdvio/error.h>

#include <cmath>
#include <string>

namespace rgbdvio {

const char* toString(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::rgbdvio:
      return "rgbdvio";
    case EstimatorMode::fixed_depth:
      return "fixed_depth";
    case EstimatorMode::no_depth:
      return "no_depth";
    case EstimatorMode::epnp_init:
      return "epnp_init";
  }
  return "unknown";
}

EstimatorMode parseEstimatorMode(const std::string& name) {
  for (EstimatorMode m :
       {EstimatorMode::rgbdvio, EstimatorMode::fixed_depth, EstimatorMode::no_depth, EstimatorMode::epnp_init}) {
    if (name == toString(m)) return m;
  }
  throw ConfigError("mode '" + name + "': expected rgbdvio, fixed_depth, no_depth or epnp_init");
}

const char* toString(EstimatorStatus status) {
  switch (status) {
    case EstimatorStatus::initializing:
      return "initializing";
    case EstimatorStatus::ok:
      return "ok";
    case EstimatorStatus::degraded_vio:
      return "degraded_vio";
    case EstimatorStatus::imu_only:
      return "imu_only";
    case EstimatorStatus::lost:
      return "lost";
  }
  return "unknown";
}

void EstimatorOptions::validate() const {
  const auto fail = [](const std::string& field, const std::string& expected) {
    throw ConfigError("EstimatorOptions: " + field + " must be " + expected);
  };
  if (window_size < 4 || window_size > 50) fail("window_size", "within [4, 50]");
  map.validate();
  if (!(map_settle_s >= 0.0)) fail("map_settle_s", ">= 0");
  if (!(map_gauge_sigma_m > 0.0) || !(map_gauge_sigma_deg > 0.0)) fail("map_gauge_sigma_m/_deg", "positive");
  if (!(window_gauge_sigma_m >= 0.0) || !std::isfinite(window_gauge_sigma_m)) {
    fail("window_gauge_sigma_m", ">= 0 (0: held exactly)");
  }
  if (!(window_gauge_sigma_deg > 0.0) || !std::isfinite(window_gauge_sigma_deg)) {
    fail("window_gauge_sigma_deg", "positive");
  }
  if (!(pixel_sigma_px > 0.0)) fail("pixel_sigma_px", "positive");
  if (!(min_depth_m >= 0.0) || !(max_depth_m > min_depth_m)) fail("min_depth_m/max_depth_m", "0 <= min < max");
  if (!(near_depth_m > 0.0)) fail("near_depth_m", "positive");
  if (!(robust_loss_scale > 0.0)) fail("robust_loss_scale", "positive");
  if (!(depth_edge_loss_scale > 0.0)) fail("depth_edge_loss_scale", "positive");
  if (!(g_norm > 0.0)) fail("g_norm", "positive");
  if (!(imu_max_gap_s > 0.0) || !std::isfinite(imu_max_gap_s)) fail("imu_max_gap_s", "positive");
  if (!(imu_gap_step_s > 0.0) || !(imu_gap_step_s < imu_max_gap_s)) fail("imu_gap_step_s", "within (0, imu_max_gap_s)");
  if (!(imu_gap_accel_std > 0.0) || !std::isfinite(imu_gap_accel_std)) fail("imu_gap_accel_std", "positive");
  if (!(imu_gap_gyro_std > 0.0) || !std::isfinite(imu_gap_gyro_std)) fail("imu_gap_gyro_std", "positive");
  if (!std::isfinite(td_s) || std::abs(td_s) > 0.5) fail("td_s", "finite and within ±0.5 s");
  if (!(extrinsic_sigma_m > 0.0) || !std::isfinite(extrinsic_sigma_m)) fail("extrinsic_sigma_m", "positive");
  if (!(extrinsic_sigma_deg > 0.0) || !(extrinsic_sigma_deg <= 30.0)) fail("extrinsic_sigma_deg", "within (0, 30]");
  if (!(depth_scale_sigma > 0.0) || !(depth_scale_sigma <= 0.5)) fail("depth_scale_sigma", "within (0, 0.5]");
  if (estimate_depth_scale && !split_depth_edges) {
    fail("split_depth_edges", "true with estimate_depth_scale (the paper's 3-d depth edge has no scale)");
  }
  if (max_iterations < 1) fail("max_iterations", "at least 1");
  if (!(max_solver_time_s > 0.0)) fail("max_solver_time_s", "positive");
  if (num_threads < 1) fail("num_threads", "at least 1");
  if (init_min_keyframes < 3 || init_min_keyframes > window_size + 1) {
    fail("init_min_keyframes", "within [3, window_size + 1]");
  }
  if (min_tracked_landmarks < 1) fail("min_tracked_landmarks", "at least 1");
  if (!(max_imu_only_s > 0.0)) fail("max_imu_only_s", "positive");
  if (!(rolling_shutter_readout_s >= 0.0 && rolling_shutter_readout_s < 1.0)) {
    fail("rolling_shutter_readout_s", "a readout time in [0, 1) s");
  }

  static_init.validate();
  tracker.validate();
  keyframes.validate();
  imu_noise.validate();
  depth_noise.validate();
}

EstimatorOptions EstimatorOptions::fromCalibration(const SensorCalibration& cal) {
  EstimatorOptions o;
  o.imu_noise = cal.imu_noise;
  o.g_norm = cal.g_norm;
  o.td_s = cal.td_s;
  o.rolling_shutter_readout_s = cal.rolling_shutter_tr_s;
  o.tracker.rolling_shutter_readout_s = cal.rolling_shutter_tr_s;
  o.tracker.depth_time_offset_s = cal.depth_td_s;
  o.min_depth_m = cal.depth.min_depth_m;
  o.max_depth_m = cal.depth.max_depth_m;
  o.near_depth_m = cal.depth.near_depth_m;
  o.tracker.depth.min_depth_m = cal.depth.min_depth_m;
  o.tracker.depth.max_depth_m = cal.depth.max_depth_m;
  return o;
}

}  // namespace rgbdvio
