#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/option_registry.h>

#include <rgbdvio/error.h>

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
  checkEstimatorOptionRanges(*this);
  // The rules that relate fields; each field's own range is in the option table.
  const auto fail = [](const std::string& field, const std::string& expected) {
    throw ConfigError("EstimatorOptions: " + field + " must be " + expected);
  };
  if (!(max_depth_m > min_depth_m)) fail("max_depth_m", "above min_depth_m");
  if (!(imu_gap_step_s < imu_max_gap_s)) fail("imu_gap_step_s", "below imu_max_gap_s");
  if (estimate_depth_scale && !split_depth_edges) {
    fail("split_depth_edges", "true with estimate_depth_scale (the paper's 3-d depth edge has no scale)");
  }
  if (init_min_keyframes > window_size + 1) fail("init_min_keyframes", "at most window_size + 1");
  if (window_min_span_s > 0.0 && window_max_size < window_size) fail("window_max_size", "at least window_size");
  // The option structs' own rules (tracker.detect_min_missing at most tracker.max_features,
  // the depth noise's quadratic positive over the depths it is used for, ...).
  trackerOptions().validate();
  keyframes.validate();
  map.validate();
  staticInitOptions().validate();
  imu_noise.validate();
  depth_noise.validate();
}

FeatureTrackerOptions EstimatorOptions::trackerOptions() const {
  FeatureTrackerOptions o = tracker;
  o.depth.min_depth_m = min_depth_m;
  o.depth.max_depth_m = max_depth_m;
  return o;
}

StaticInitOptions EstimatorOptions::staticInitOptions() const {
  StaticInitOptions o = static_init;
  o.g_norm = g_norm;
  return o;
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
  return o;
}

}  // namespace rgbdvio
