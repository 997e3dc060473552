#include <rgbdvio/estimator/option_registry.h>

#include <rgbdvio/error.h>
#include <rgbdvio/io/yaml_file.h>

#include <opencv2/core.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace rgbdvio {
namespace {

// One registry entry: how to read and how to print one field of a given options struct.
struct OptionField {
  std::string name;
  std::function<void(EstimatorOptions&, const std::string&)> set;
  std::function<std::string(const EstimatorOptions&)> get;
};

double parseDouble(const std::string& name, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    throw ConfigError("option " + name + ": '" + text + "' is not a number");
  }
  return v;
}

int parseInt(const std::string& name, const std::string& text) {
  const double v = parseDouble(name, text);
  if (!(v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max()) || v != std::floor(v)) {
    throw ConfigError("option " + name + ": '" + text + "' is not an integer");
  }
  return static_cast<int>(v);
}

bool parseBool(const std::string& name, const std::string& text) {
  if (text == "1" || text == "true" || text == "on" || text == "yes") return true;
  if (text == "0" || text == "false" || text == "off" || text == "no") return false;
  throw ConfigError("option " + name + ": '" + text + "' is not a boolean (true/false)");
}

DepthUse parseDepthUse(const std::string& name, const std::string& text) {
  if (text == "fixed") return DepthUse::fixed;
  if (text == "prior") return DepthUse::prior;
  if (text == "ignore") return DepthUse::ignore;
  throw ConfigError("option " + name + ": '" + text + "' is not fixed, prior or ignore");
}

const char* depthUseName(DepthUse u) {
  switch (u) {
    case DepthUse::fixed:
      return "fixed";
    case DepthUse::prior:
      return "prior";
    case DepthUse::ignore:
      return "ignore";
  }
  return "?";
}

std::string numberText(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// Field accessors: `member` maps the options struct to the field.
template <typename Member>
OptionField doubleField(std::string name, Member member) {
  return {name, [name, member](EstimatorOptions& o, const std::string& t) { member(o) = parseDouble(name, t); },
          [member](const EstimatorOptions& o) { return numberText(member(const_cast<EstimatorOptions&>(o))); }};
}
template <typename Member>
OptionField intField(std::string name, Member member) {
  return {name, [name, member](EstimatorOptions& o, const std::string& t) { member(o) = parseInt(name, t); },
          [member](const EstimatorOptions& o) { return std::to_string(member(const_cast<EstimatorOptions&>(o))); }};
}
template <typename Member>
OptionField boolField(std::string name, Member member) {
  return {name, [name, member](EstimatorOptions& o, const std::string& t) { member(o) = parseBool(name, t); },
          [member](const EstimatorOptions& o) {
            return std::string(member(const_cast<EstimatorOptions&>(o)) ? "true" : "false");
          }};
}
template <typename Member>
OptionField depthUseField(std::string name, Member member) {
  return {name, [name, member](EstimatorOptions& o, const std::string& t) { member(o) = parseDepthUse(name, t); },
          [member](const EstimatorOptions& o) {
            return std::string(depthUseName(member(const_cast<EstimatorOptions&>(o))));
          }};
}

#define RGBDVIO_FIELD(kind, path) \
  kind##Field(                    \
      #path, [](EstimatorOptions & o) -> auto& { return o.path; })

const std::vector<OptionField>& registry() {
  static const std::vector<OptionField> fields = {
      {"mode", [](EstimatorOptions& o, const std::string& t) { o.mode = parseEstimatorMode(t); },
       [](const EstimatorOptions& o) { return std::string(toString(o.mode)); }},
      RGBDVIO_FIELD(int, window_size),
      RGBDVIO_FIELD(double, pixel_sigma_px),
      RGBDVIO_FIELD(bool, adapt_pixel_sigma),
      RGBDVIO_FIELD(double, rolling_shutter_readout_s),
      RGBDVIO_FIELD(double, min_depth_m),
      RGBDVIO_FIELD(double, max_depth_m),
      RGBDVIO_FIELD(double, near_depth_m),
      RGBDVIO_FIELD(depthUse, near_depth_use),
      RGBDVIO_FIELD(depthUse, far_depth_use),
      RGBDVIO_FIELD(bool, use_depth_edges),
      RGBDVIO_FIELD(bool, split_depth_edges),
      RGBDVIO_FIELD(double, depth_edge_loss_scale),
      RGBDVIO_FIELD(double, robust_loss_scale),
      RGBDVIO_FIELD(double, g_norm),
      RGBDVIO_FIELD(double, imu_max_gap_s),
      RGBDVIO_FIELD(double, imu_gap_step_s),
      RGBDVIO_FIELD(double, imu_gap_accel_std),
      RGBDVIO_FIELD(double, imu_gap_gyro_std),
      RGBDVIO_FIELD(double, repropagate_accel_bias),
      RGBDVIO_FIELD(double, repropagate_gyro_bias),
      RGBDVIO_FIELD(double, td_s),
      RGBDVIO_FIELD(bool, estimate_td),
      RGBDVIO_FIELD(bool, estimate_extrinsic),
      RGBDVIO_FIELD(bool, estimate_depth_scale),
      RGBDVIO_FIELD(double, depth_scale_sigma),
      RGBDVIO_FIELD(double, extrinsic_sigma_m),
      RGBDVIO_FIELD(double, extrinsic_sigma_deg),
      RGBDVIO_FIELD(bool, marginalize_continuing_landmarks),
      RGBDVIO_FIELD(bool, hold_window_gauge),
      RGBDVIO_FIELD(bool, project_prior_gauge),
      RGBDVIO_FIELD(double, window_gauge_sigma_m),
      RGBDVIO_FIELD(double, window_gauge_sigma_deg),
      RGBDVIO_FIELD(bool, reuse_map),
      RGBDVIO_FIELD(double, map_settle_s),
      RGBDVIO_FIELD(double, map_gauge_sigma_m),
      RGBDVIO_FIELD(double, map_gauge_sigma_deg),
      RGBDVIO_FIELD(double, map.min_age_s),
      RGBDVIO_FIELD(double, map.max_center_distance_m),
      RGBDVIO_FIELD(double, map.max_view_angle_deg),
      RGBDVIO_FIELD(int, map.max_candidates),
      RGBDVIO_FIELD(double, map.search_radius_px),
      RGBDVIO_FIELD(int, map.max_hamming),
      RGBDVIO_FIELD(double, map.ratio),
      RGBDVIO_FIELD(int, map.min_inliers),
      RGBDVIO_FIELD(double, map.ransac_threshold_px),
      RGBDVIO_FIELD(double, map.max_correction_m),
      RGBDVIO_FIELD(double, map.max_correction_deg),
      RGBDVIO_FIELD(double, map.min_separation_m),
      RGBDVIO_FIELD(double, map.min_separation_deg),
      RGBDVIO_FIELD(int, max_iterations),
      RGBDVIO_FIELD(bool, levenberg_marquardt),
      RGBDVIO_FIELD(double, max_solver_time_s),
      RGBDVIO_FIELD(int, num_threads),
      RGBDVIO_FIELD(bool, refine_non_keyframes),
      RGBDVIO_FIELD(bool, static_start),
      RGBDVIO_FIELD(double, static_init.window_s),
      RGBDVIO_FIELD(double, static_init.max_gyro_std),
      RGBDVIO_FIELD(double, static_init.max_accel_std),
      RGBDVIO_FIELD(double, static_init.max_image_translation_m),
      RGBDVIO_FIELD(double, static_init.gyro_bias_std_radps),
      RGBDVIO_FIELD(int, init_min_keyframes),
      RGBDVIO_FIELD(double, init_min_parallax_px),
      RGBDVIO_FIELD(int, min_tracked_landmarks),
      RGBDVIO_FIELD(double, max_imu_only_s),
      RGBDVIO_FIELD(double, max_accel_bias),
      RGBDVIO_FIELD(double, max_gyro_bias),
      RGBDVIO_FIELD(double, max_speed),
      RGBDVIO_FIELD(double, max_keyframe_jump_m),
      RGBDVIO_FIELD(double, max_keyframe_jump_deg),
      RGBDVIO_FIELD(double, imu_noise.gyro_noise_density),
      RGBDVIO_FIELD(double, imu_noise.accel_noise_density),
      RGBDVIO_FIELD(double, imu_noise.gyro_random_walk),
      RGBDVIO_FIELD(double, imu_noise.accel_random_walk),
      RGBDVIO_FIELD(int, tracker.max_features),
      RGBDVIO_FIELD(double, tracker.min_distance_px),
      RGBDVIO_FIELD(double, tracker.quality_level),
      RGBDVIO_FIELD(int, tracker.detector_block_size),
      RGBDVIO_FIELD(bool, tracker.thin_tracks),
      RGBDVIO_FIELD(int, tracker.detect_min_missing),
      RGBDVIO_FIELD(double, tracker.min_contrast_stddev),
      RGBDVIO_FIELD(int, tracker.klt_window_px),
      RGBDVIO_FIELD(int, tracker.klt_pyramid_levels),
      RGBDVIO_FIELD(int, tracker.klt_max_iterations),
      RGBDVIO_FIELD(int, tracker.klt_backward_levels),
      RGBDVIO_FIELD(double, tracker.klt_epsilon),
      RGBDVIO_FIELD(double, tracker.forward_backward_max_px),
      RGBDVIO_FIELD(int, tracker.border_px),
      RGBDVIO_FIELD(bool, tracker.use_gyro_prediction),
      RGBDVIO_FIELD(bool, tracker.refine_against_template),
      RGBDVIO_FIELD(int, tracker.template_radius_px),
      RGBDVIO_FIELD(double, tracker.template_min_zncc),
      RGBDVIO_FIELD(double, tracker.template_max_correction_px),
      RGBDVIO_FIELD(bool, tracker.template_affine),
      RGBDVIO_FIELD(double, tracker.template_epsilon_px),
      RGBDVIO_FIELD(int, tracker.template_max_iterations),
      RGBDVIO_FIELD(bool, tracker.defer_template_refinement),
      RGBDVIO_FIELD(double, tracker.ransac_threshold_px),
      RGBDVIO_FIELD(bool, tracker.depth.subpixel_slope),
      RGBDVIO_FIELD(double, tracker.depth_time_offset_s),
      RGBDVIO_FIELD(double, tracker.rolling_shutter_readout_s),
      RGBDVIO_FIELD(double, tracker.ransac_confidence),
      RGBDVIO_FIELD(int, tracker.ransac_max_iterations),
      RGBDVIO_FIELD(double, keyframes.min_parallax_px),
      RGBDVIO_FIELD(int, keyframes.min_tracked),
      RGBDVIO_FIELD(int, keyframes.min_common),
      RGBDVIO_FIELD(double, keyframes.min_common_fraction),
      RGBDVIO_FIELD(double, keyframes.max_interval_s),
      RGBDVIO_FIELD(double, depth_noise.a),
      RGBDVIO_FIELD(double, depth_noise.b),
      RGBDVIO_FIELD(double, depth_noise.c),
      RGBDVIO_FIELD(double, depth_noise.near_limit_m),
      RGBDVIO_FIELD(double, depth_noise.sigma_near_m),
      RGBDVIO_FIELD(double, depth_noise.constant_std_m),
  };
  return fields;
}

#undef RGBDVIO_FIELD

void loadNode(const cv::FileNode& node, const std::string& prefix, const std::string& path, EstimatorOptions* options) {
  for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it) {
    const cv::FileNode child = *it;
    const std::string name = prefix.empty() ? child.name() : prefix + "." + child.name();
    if (child.isMap()) {
      loadNode(child, name, path, options);
      continue;
    }
    std::string text;
    if (child.isString()) {
      text = static_cast<std::string>(child);
    } else if (child.isInt()) {
      text = std::to_string(static_cast<int>(child));
    } else if (child.isReal()) {
      text = numberText(static_cast<double>(child));
    } else {
      throw ConfigError(path + ": key '" + name + "' must be a number, a boolean or a word");
    }
    try {
      setEstimatorOption(options, name, text);
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": " + e.what());
    }
  }
}

}  // namespace

void setEstimatorOption(EstimatorOptions* options, const std::string& name, const std::string& value) {
  for (const OptionField& f : registry()) {
    if (f.name == name) {
      f.set(*options, value);
      return;
    }
  }
  std::string close;
  const std::string stem = name.substr(name.rfind('.') == std::string::npos ? 0 : name.rfind('.') + 1);
  for (const OptionField& f : registry()) {
    if (f.name.find(stem.substr(0, std::min<size_t>(stem.size(), 5))) != std::string::npos) close += " " + f.name;
  }
  throw ConfigError("unknown estimator option '" + name + "'" + (close.empty() ? "" : "; similar:" + close));
}

void setEstimatorOptionAssignment(EstimatorOptions* options, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("option assignment '" + assignment + "': expected name=value");
  }
  setEstimatorOption(options, assignment.substr(0, eq), assignment.substr(eq + 1));
}

void loadEstimatorOptions(const std::string& yaml_path, EstimatorOptions* options) {
  cv::FileStorage fs = openYamlFile(yaml_path);
  try {
    loadNode(fs.root(), "", yaml_path, options);
  } catch (const cv::Exception& e) {  // OpenCV asserts on some malformed keys while iterating
    throw ConfigError(yaml_path + ": malformed YAML (" + e.what() + ")");
  }
}

std::vector<std::string> describeEstimatorOptions(const EstimatorOptions& options) {
  std::vector<std::string> out;
  for (const OptionField& f : registry()) out.push_back(f.name + " = " + f.get(options));
  return out;
}

}  // namespace rgbdvio
