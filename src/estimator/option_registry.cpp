#include <rgbdvio/estimator/option_registry.h>

#include <rgbdvio/error.h>
#include <rgbdvio/frontend/depth_association.h>
#include <rgbdvio/io/yaml_file.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>

namespace rgbdvio {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string numberText(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// The values a number may take: an interval with open or closed ends, always finite, and odd
// where `odd` (window sizes).
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = true;
  bool hi_open = true;
  bool odd = false;

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return !odd || std::fmod(v, 2.0) != 0.0;
  }
  std::string text() const {
    const auto end = [](double x) { return std::isinf(x) ? std::string(x < 0 ? "-∞" : "∞") : numberText(x); };
    return std::string(lo_open ? "(" : "[") + end(lo) + ", " + end(hi) + (hi_open ? ")" : "]") + (odd ? ", odd" : "");
  }
};

Range finite() {
  return {};
}
Range positive() {
  return {0.0, kInf, true, true};
}
Range atLeast(double lo) {
  return {lo, kInf, false, true};
}
Range closed(double lo, double hi) {
  return {lo, hi, false, false};
}
Range open(double lo, double hi) {
  return {lo, hi, true, true};
}
Range openClosed(double lo, double hi) {
  return {lo, hi, true, false};
}
Range closedOpen(double lo, double hi) {
  return {lo, hi, false, true};
}
Range odd(Range r) {
  r.odd = true;
  return r;
}

double parseDouble(const std::string& name, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    throw ConfigError("option " + name + ": '" + text + "' is not a number");
  }
  return v;
}

template <typename T>
T parseNumber(const std::string& name, const std::string& text) {
  const double v = parseDouble(name, text);
  if constexpr (std::is_floating_point_v<T>) {
    return v;
  } else {
    // Compared as doubles before the conversion, which is undefined out of range.
    if (!(v >= static_cast<double>(std::numeric_limits<T>::min()) &&
          v <= static_cast<double>(std::numeric_limits<T>::max())) ||
        v != std::floor(v)) {
      throw ConfigError("option " + name + ": '" + text + "' is not an integer" +
                        (std::is_unsigned_v<T> ? " >= 0" : ""));
    }
    return static_cast<T>(v);
  }
}

// One row of the table: how to set, print and check one field of EstimatorOptions.
struct Option {
  std::string name;
  std::string range;  ///< as printed
  bool words;         ///< the range is a list of words, not an interval
  std::string unit;
  std::string doc;
  std::function<void(EstimatorOptions&, const std::string&)> set;
  std::function<std::string(const EstimatorOptions&)> get;
  std::function<bool(const EstimatorOptions&)> in_range;
};

// `access` maps the options to the field (RGBDVIO_OPTION below).
template <typename Access>
using FieldType = std::remove_reference_t<decltype(std::declval<Access>()(std::declval<EstimatorOptions&>()))>;

template <typename Access>
Option number(std::string name, Access access, Range range, std::string unit, std::string doc) {
  using T = FieldType<Access>;
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, "number() takes int, size_t and double fields");
  return {name,
          range.text(),
          false,
          std::move(unit),
          std::move(doc),
          [name, access](EstimatorOptions& o, const std::string& t) { access(o) = parseNumber<T>(name, t); },
          [access](const EstimatorOptions& o) {
            const T v = access(const_cast<EstimatorOptions&>(o));
            return std::is_floating_point_v<T> ? numberText(static_cast<double>(v)) : std::to_string(v);
          },
          [access, range](const EstimatorOptions& o) {
            return range.contains(static_cast<double>(access(const_cast<EstimatorOptions&>(o))));
          }};
}

// An enum (or bool) field and the words for its values.
template <typename Access>
Option choice(std::string name, Access access, std::vector<std::pair<std::string, FieldType<Access>>> words,
              std::string doc) {
  std::string list;
  for (size_t i = 0; i < words.size(); ++i) list += (i == 0 ? "" : " | ") + words[i].first;
  return {name,
          list,
          true,
          "",
          std::move(doc),
          [name, access, words, list](EstimatorOptions& o, const std::string& t) {
            for (const auto& [word, value] : words) {
              if (t == word) {
                access(o) = value;
                return;
              }
            }
            throw ConfigError("option " + name + ": '" + t + "' is not one of " + list);
          },
          [access, words](const EstimatorOptions& o) {
            const auto v = access(const_cast<EstimatorOptions&>(o));
            for (const auto& [word, value] : words) {
              if (v == value) return word;
            }
            return std::string("?");
          },
          [access, words](const EstimatorOptions& o) {
            const auto v = access(const_cast<EstimatorOptions&>(o));
            return std::any_of(words.begin(), words.end(), [&](const auto& w) { return w.second == v; });
          }};
}

// Booleans also read as 1/0, on/off, yes/no; they print as true/false.
template <typename Access>
Option flag(std::string name, Access access, std::string doc) {
  Option o = choice(name, access, {{"true", true}, {"false", false}}, std::move(doc));
  o.set = [name, access](EstimatorOptions& opts, const std::string& t) {
    if (t == "1" || t == "true" || t == "on" || t == "yes") {
      access(opts) = true;
    } else if (t == "0" || t == "false" || t == "off" || t == "no") {
      access(opts) = false;
    } else {
      throw ConfigError("option " + name + ": '" + t + "' is not a boolean (true/false)");
    }
  };
  return o;
}

const std::vector<std::pair<std::string, DepthUse>> kDepthUses = {
    {"fixed", DepthUse::fixed}, {"prior", DepthUse::prior}, {"ignore", DepthUse::ignore}};

#define RGBDVIO_OPTION(path)                 \
#path, [](EstimatorOptions & o) -> auto& { \
    return o.path;                           \
  }

// The table. Each field of EstimatorOptions (nested structs included) is here once, or in
// derivedEstimatorOptionFields(); test_estimator_options checks both against the headers.
// Order: the headers' declaration order.
const std::vector<Option>& table() {
  static const std::vector<Option> options = {
      choice(RGBDVIO_OPTION(mode),
             {{"rgbdvio", EstimatorMode::rgbdvio},
              {"fixed_depth", EstimatorMode::fixed_depth},
              {"no_depth", EstimatorMode::no_depth},
              {"epnp_init", EstimatorMode::epnp_init}},
             "the paper's method, or an ablation: VINS-RGBD-style fixed depth, monocular, EPnP initialization"),
      number(RGBDVIO_OPTION(window_size), closed(4, 50), "", "keyframes in the sliding window (the paper's n)"),
      number(RGBDVIO_OPTION(window_min_span_s), atLeast(0), "s",
             "> 0: more than window_size keyframes stay while those after the oldest span less; 0: off"),
      number(RGBDVIO_OPTION(window_max_size), closed(4, 50), "",
             "with window_min_span_s: the most keyframes in the window; at least window_size"),
      // ---- tracker: the front end (FeatureTrackerOptions) ----
      number(RGBDVIO_OPTION(tracker.max_features), atLeast(1), "",
             "features kept per frame; new corners fill up to it"),
      number(RGBDVIO_OPTION(tracker.min_distance_px), atLeast(0), "px", "minimum spacing between features"),
      number(RGBDVIO_OPTION(tracker.quality_level), open(0, 1), "",
             "Shi-Tomasi corner response relative to the frame's best corner"),
      number(RGBDVIO_OPTION(tracker.detector_block_size), odd(closed(3, 31)), "px",
             "window of the corner detector's structure tensor"),
      flag(RGBDVIO_OPTION(tracker.thin_tracks), "drop the shorter of two tracks closer than min_distance_px"),
      number(RGBDVIO_OPTION(tracker.detect_min_missing), atLeast(1), "",
             "detect new corners only when this many features are missing (at most max_features)"),
      number(RGBDVIO_OPTION(tracker.min_contrast_stddev), atLeast(0), "grey levels",
             "no new corners in a frame whose grey-level standard deviation is below this; 0: off"),
      number(RGBDVIO_OPTION(tracker.klt_window_px), odd(atLeast(5)), "px", "side of the KLT window"),
      number(RGBDVIO_OPTION(tracker.klt_pyramid_levels), closed(0, 8), "", "KLT pyramid levels above full resolution"),
      number(RGBDVIO_OPTION(tracker.klt_max_iterations), atLeast(1), "", "KLT iterations per pyramid level"),
      number(RGBDVIO_OPTION(tracker.klt_epsilon), positive(), "px", "KLT stops when its update is below this"),
      number(RGBDVIO_OPTION(tracker.forward_backward_max_px), positive(), "px",
             "a track whose forward-backward round trip misses by more is dropped"),
      number(RGBDVIO_OPTION(tracker.klt_backward_levels), closed(-1, 8), "",
             "pyramid levels of the backward pass (at most klt_pyramid_levels); -1: as the forward pass"),
      number(RGBDVIO_OPTION(tracker.border_px), atLeast(0), "px", "features closer to the image border are dropped"),
      flag(RGBDVIO_OPTION(tracker.use_gyro_prediction), "the gyroscope's rotation predicts KLT's starting points"),
      flag(
          RGBDVIO_OPTION(tracker.klt_gain_compensation),
          "KLT on the previous image times the gain between the frames (the tracked patches' median brightness ratio)"),
      number(RGBDVIO_OPTION(tracker.klt_gain_min_change), closedOpen(0, 1), "",
             "relative change of the gain below which KLT runs on the images as they are"),
      flag(RGBDVIO_OPTION(tracker.new_feature_gyro_velocity),
           "a new feature's image velocity from the gyroscope's rotation (its rolling-shutter correction), not zero"),
      flag(RGBDVIO_OPTION(tracker.refine_against_template),
           "refine each KLT result against the patch its track started with (no drift along a track)"),
      number(RGBDVIO_OPTION(tracker.template_radius_px), closed(2, 15), "px", "the template patch is (2r + 1)² pixels"),
      number(RGBDVIO_OPTION(tracker.template_min_zncc), closed(-1, 1), "",
             "below this correlation a track takes a new template where it is"),
      number(RGBDVIO_OPTION(tracker.template_max_correction_px), positive(), "px",
             "a refinement that moves the KLT result further is not trusted"),
      flag(RGBDVIO_OPTION(tracker.template_affine), "align the template under an affine warp rather than a shift"),
      number(RGBDVIO_OPTION(tracker.template_epsilon_px), openClosed(0, 1), "px",
             "the template alignment has converged when no pixel moves more in a step"),
      number(RGBDVIO_OPTION(tracker.template_max_iterations), closed(1, 100), "",
             "template alignment steps before it gives up"),
      flag(RGBDVIO_OPTION(tracker.defer_template_refinement),
           "refine the tracks on keyframes only, the frames that enter the window"),
      number(RGBDVIO_OPTION(tracker.ransac_threshold_px), positive(), "px",
             "epipolar distance of the fundamental-matrix RANSAC"),
      number(RGBDVIO_OPTION(tracker.ransac_confidence), open(0, 1), "", "confidence of the fundamental-matrix RANSAC"),
      number(RGBDVIO_OPTION(tracker.ransac_max_iterations), atLeast(1), "",
             "iterations of the fundamental-matrix RANSAC"),
      number(RGBDVIO_OPTION(tracker.ransac_virtual_focal_px), atLeast(0), "px",
             "focal length of the undistorted camera the RANSAC works in; 0: the camera's"),
      number(RGBDVIO_OPTION(tracker.depth.window_radius_px), closed(0, kMaxDepthWindowRadius), "px",
             "a feature's depth is the median of a (2r + 1)² window; 0: the single pixel"),
      number(RGBDVIO_OPTION(tracker.depth.min_valid_fraction), openClosed(0, 1), "",
             "fraction of the depth window that must hold valid readings"),
      number(RGBDVIO_OPTION(tracker.depth.max_relative_spread), positive(), "",
             "a depth window whose readings spread by more than this fraction of their median straddles an edge"),
      flag(RGBDVIO_OPTION(tracker.depth.subpixel_slope),
           "correct the window's median by its depth slope times the feature's sub-pixel offset"),
      number(RGBDVIO_OPTION(tracker.depth_time_offset_s), open(-1, 1), "s",
             "capture time of the depth image relative to the colour frame's stamp"),
      number(RGBDVIO_OPTION(tracker.rolling_shutter_readout_s), closedOpen(0, 1), "s",
             "rolling-shutter readout used to read a feature's depth where it was at the depth's capture"),
      // ---- keyframes (KeyframeSelectorOptions) ----
      number(RGBDVIO_OPTION(keyframes.min_parallax_px), positive(), "px",
             "rotation-compensated mean parallax that makes a keyframe"),
      number(RGBDVIO_OPTION(keyframes.min_tracked), atLeast(0), "", "fewer tracked features make a keyframe"),
      number(RGBDVIO_OPTION(keyframes.min_common), atLeast(1), "",
             "fewer features shared with the last keyframe make a keyframe"),
      number(RGBDVIO_OPTION(keyframes.min_common_fraction), closed(0, 1), "",
             "a smaller fraction of the last keyframe's features still tracked makes a keyframe"),
      number(RGBDVIO_OPTION(keyframes.max_interval_s), atLeast(0), "s",
             "longer since the last keyframe makes a keyframe; 0: never"),
      // ---- visual measurement model ----
      number(RGBDVIO_OPTION(pixel_sigma_px), positive(), "px", "σ_τ of the visual factors: a floor under the measured"),
      flag(RGBDVIO_OPTION(adapt_pixel_sigma), "σ_τ is max(pixel_sigma_px, the image noise the window's tracks show)"),
      number(RGBDVIO_OPTION(pixel_sigma_per_speed_s), atLeast(0), "s",
             "κ: a visual factor's σ grows along each sight's motion, Σ = σ_τ² I + κ²(u̇_i u̇_iᵀ + u̇_j u̇_jᵀ); 0: off"),
      flag(RGBDVIO_OPTION(adapt_pixel_sigma_per_speed),
           "κ is measured from the window's tracks (σ_τ then across the motion); pixel_sigma_per_speed_s a floor"),
      number(RGBDVIO_OPTION(rolling_shutter_readout_s), closedOpen(0, 1), "s",
             "rolling-shutter readout: tracks move along their image velocity to the middle row's time; 0: off"),
      choice(RGBDVIO_OPTION(depth_noise.kind),
             {{"structure_core", DepthNoiseModel::Kind::structure_core},
              {"disparity", DepthNoiseModel::Kind::disparity},
              {"constant", DepthNoiseModel::Kind::constant}},
             "depth noise model σ_z(z): quadratic fit, disparity noise over f·l, or constant"),
      number(RGBDVIO_OPTION(depth_noise.a), finite(), "1/m",
             "structure_core: σ_z = a z² + b z + c beyond near_limit_m"),
      number(RGBDVIO_OPTION(depth_noise.b), finite(), "", "structure_core: the linear coefficient"),
      number(RGBDVIO_OPTION(depth_noise.c), finite(), "m", "structure_core: the constant coefficient"),
      number(RGBDVIO_OPTION(depth_noise.near_limit_m), atLeast(0), "m",
             "structure_core: σ_z is sigma_near_m at or below this depth"),
      number(RGBDVIO_OPTION(depth_noise.sigma_near_m), positive(), "m", "structure_core: σ_z below near_limit_m"),
      number(RGBDVIO_OPTION(depth_noise.disparity_std_px), positive(), "px", "disparity: σ_γ"),
      number(RGBDVIO_OPTION(depth_noise.focal_px), positive(), "px", "disparity: the depth camera's focal length f"),
      number(RGBDVIO_OPTION(depth_noise.baseline_m), positive(), "m", "disparity: the IR baseline l"),
      number(RGBDVIO_OPTION(depth_noise.constant_std_m), positive(), "m", "constant: σ_z"),
      number(RGBDVIO_OPTION(min_depth_m), positive(), "m",
             "depth readings below are ignored (the estimator and its front end)"),
      number(RGBDVIO_OPTION(max_depth_m), positive(), "m",
             "depth readings above are ignored (the estimator and its front end); above min_depth_m"),
      number(RGBDVIO_OPTION(near_depth_m), positive(), "m",
             "landmarks with an anchor depth up to this are near (near_depth_use), farther far (far_depth_use)"),
      choice(RGBDVIO_OPTION(near_depth_use), kDepthUses, "what a near anchor depth does to λ (rgbdvio, epnp_init)"),
      choice(RGBDVIO_OPTION(far_depth_use), kDepthUses, "what a far anchor depth does to λ (rgbdvio, epnp_init)"),
      flag(RGBDVIO_OPTION(use_depth_edges), "depth edges dr_kj for depths in non-anchor keyframes (rgbdvio)"),
      flag(RGBDVIO_OPTION(split_depth_edges),
           "a depth edge's bearing and inverse-depth rows each under its own Cauchy loss"),
      number(RGBDVIO_OPTION(depth_edge_loss_scale), positive(), "σ",
             "Cauchy scale of the depth edges' inverse-depth row (split_depth_edges)"),
      flag(RGBDVIO_OPTION(depth_noise_from_slope),
           "a depth reading's σ also holds the depth image's slope times the track noise"),
      number(RGBDVIO_OPTION(assumed_depth_m), atLeast(0), "m",
             "no_depth: a landmark without parallax enters at the median depth (this while few), with a prior; 0: waits"),
      number(RGBDVIO_OPTION(assumed_inverse_depth_sigma), positive(), "λ₀",
             "σ of an assumed depth's prior on λ, as a fraction of the assumed λ₀"),
      number(RGBDVIO_OPTION(assumed_depth_release_parallax_deg), atLeast(0), "deg",
             "an assumed depth's prior goes at this parallax (0: stays)"),
      flag(RGBDVIO_OPTION(assumed_depth_with_readings), "assumed depths also in the modes that read depth"),
      number(RGBDVIO_OPTION(robust_loss_scale), positive(), "σ", "Cauchy scale on the whitened visual residuals"),
      // ---- IMU ----
      number(RGBDVIO_OPTION(imu_noise.gyro_noise_density), positive(), "rad/s/√Hz", "gyroscope white noise σ_g"),
      number(RGBDVIO_OPTION(imu_noise.accel_noise_density), positive(), "m/s²/√Hz", "accelerometer white noise σ_a"),
      number(RGBDVIO_OPTION(imu_noise.gyro_random_walk), positive(), "rad/s²/√Hz", "gyroscope bias random walk σ_bg"),
      number(RGBDVIO_OPTION(imu_noise.accel_random_walk), positive(), "m/s³/√Hz",
             "accelerometer bias random walk σ_ba"),
      number(RGBDVIO_OPTION(g_norm), positive(), "m/s²", "magnitude of gravity (the estimator and its initializers)"),
      number(RGBDVIO_OPTION(imu_max_gap_s), positive(), "s",
             "IMU gaps up to this long are bridged by vision once initialized; longer ones reset"),
      number(RGBDVIO_OPTION(imu_gap_step_s), positive(), "s",
             "steps between IMU samples longer than this are gaps; below imu_max_gap_s"),
      number(RGBDVIO_OPTION(imu_gap_accel_std), positive(), "m/s²", "unknown mean acceleration over an IMU gap"),
      number(RGBDVIO_OPTION(imu_gap_gyro_std), positive(), "rad/s", "unknown mean rate over an IMU gap"),
      number(RGBDVIO_OPTION(repropagate_accel_bias), atLeast(0), "m/s²",
             "repropagate a preintegration when the accelerometer bias moved more from its linearization point"),
      number(RGBDVIO_OPTION(repropagate_gyro_bias), atLeast(0), "rad/s",
             "repropagate a preintegration when the gyroscope bias moved more from its linearization point"),
      number(RGBDVIO_OPTION(accel_bias_prior_sigma), atLeast(0), "m/s²",
             "σ of the prior on each session's first accelerometer bias (0: none)"),
      // ---- time offset, extrinsic ----
      number(RGBDVIO_OPTION(td_s), closed(-0.5, 0.5), "s", "time offset camera − IMU t_d: initial, or fixed"),
      flag(RGBDVIO_OPTION(estimate_td), "estimate t_d online"),
      number(RGBDVIO_OPTION(td_hold_keyframes), atLeast(0), "",
             "estimate_td: keyframes after initialization before t_d is estimated"),
      number(RGBDVIO_OPTION(td_sigma_s), atLeast(0), "s", "estimate_td: the σ of t_d's prior about td_s (0: none)"),
      flag(RGBDVIO_OPTION(estimate_extrinsic), "calibrate T_b_c online, held near the calibration by a prior"),
      number(RGBDVIO_OPTION(extrinsic_sigma_m), positive(), "m", "the extrinsic prior's σ on translation"),
      number(RGBDVIO_OPTION(extrinsic_sigma_deg), openClosed(0, 30), "deg", "the extrinsic prior's σ on rotation"),
      flag(RGBDVIO_OPTION(estimate_extrinsic_rotation),
           "calibrate the rotation of T_b_c online, its translation held exactly at the calibration"),
      number(RGBDVIO_OPTION(extrinsic_rotation_hold_keyframes), atLeast(0), "",
             "estimate_extrinsic_rotation: keyframes after initialization before the rotation is estimated"),
      // ---- marginalization and gauge ----
      flag(RGBDVIO_OPTION(marginalize_continuing_landmarks),
           "marginalizing puts every landmark of the oldest keyframe into the prior, those still tracked too"),
      flag(RGBDVIO_OPTION(hold_window_gauge),
           "after a solve with a prior, move the window back so the oldest keyframe keeps position and heading"),
      number(RGBDVIO_OPTION(window_gauge_sigma_m), atLeast(0), "m",
             "> 0: hold the window's gauge softly, by a prior of this σ; 0: exactly"),
      number(RGBDVIO_OPTION(window_gauge_sigma_deg), positive(), "deg", "the soft gauge prior's σ on heading"),
      flag(RGBDVIO_OPTION(project_prior_gauge),
           "remove from the marginalization prior what it says about position and heading"),
      // ---- depth camera scale ----
      flag(RGBDVIO_OPTION(estimate_depth_scale),
           "estimate the depth camera's scale online (rgbdvio, epnp_init; needs split_depth_edges)"),
      number(RGBDVIO_OPTION(depth_scale_sigma), openClosed(0, 0.5), "", "the depth scale prior's σ about 1"),
      // ---- map reuse ----
      flag(RGBDVIO_OPTION(reuse_map), "keep retired keyframes and tie a keyframe that returns to a place to them"),
      number(RGBDVIO_OPTION(map.min_age_s), atLeast(0), "s", "a stored keyframe is a candidate only this long after"),
      number(RGBDVIO_OPTION(map.max_center_distance_m), positive(), "m",
             "candidate keyframes' camera centres at most this far apart"),
      number(RGBDVIO_OPTION(map.max_view_angle_deg), openClosed(0, 180), "deg",
             "candidate keyframes' optical axes at most this far apart"),
      number(RGBDVIO_OPTION(map.max_candidates), atLeast(1), "", "nearest stored keyframes searched"),
      number(RGBDVIO_OPTION(map.search_radius_px), positive(), "px",
             "match radius around a map point's predicted pixel"),
      number(RGBDVIO_OPTION(map.max_hamming), closed(0, 256), "bits", "largest descriptor distance of a match"),
      number(RGBDVIO_OPTION(map.ratio), openClosed(0, 1), "", "ratio test: best distance below ratio × second best"),
      number(RGBDVIO_OPTION(map.min_inliers), atLeast(6), "", "matches that must agree on the pose (PnP in RANSAC)"),
      number(RGBDVIO_OPTION(map.ransac_threshold_sigmas), positive(), "σ",
             "reprojection threshold of the PnP RANSAC, in the track noise σ_τ in force"),
      number(RGBDVIO_OPTION(map.max_correction_m), positive(), "m",
             "a verified pose further from the estimate is taken for a wrong place"),
      number(RGBDVIO_OPTION(map.max_correction_deg), positive(), "deg",
             "a verified pose turned further from the estimate is taken for a wrong place"),
      number(RGBDVIO_OPTION(map.min_separation_m), atLeast(0), "m",
             "a retired keyframe this close (and min_separation_deg) to a stored one is not stored"),
      number(RGBDVIO_OPTION(map.min_separation_deg), atLeast(0), "deg",
             "a retired keyframe turned this little (and min_separation_m) from a stored one is not stored"),
      number(RGBDVIO_OPTION(map.max_keyframes), atLeast(1), "", "stored keyframes; the oldest goes beyond this"),
      number(RGBDVIO_OPTION(map_settle_s), atLeast(0), "s",
             "keyframes of the first seconds after initialization are not stored"),
      number(RGBDVIO_OPTION(map_gauge_sigma_m), positive(), "m",
             "while the map observes the window, the oldest keyframe's position prior σ"),
      number(RGBDVIO_OPTION(map_gauge_sigma_deg), positive(), "deg",
             "while the map observes the window, the oldest keyframe's heading prior σ"),
      // ---- solver ----
      number(RGBDVIO_OPTION(max_iterations), atLeast(1), "", "iterations of one window solve"),
      flag(RGBDVIO_OPTION(levenberg_marquardt), "window solve by Levenberg-Marquardt instead of dogleg"),
      number(RGBDVIO_OPTION(max_solver_time_s), positive(), "s",
             "wall-clock cap of one window solve, a safety net above its p99"),
      number(RGBDVIO_OPTION(num_threads), atLeast(1), "", "threads of the Ceres solves"),
      flag(RGBDVIO_OPTION(refine_non_keyframes), "refine the pose of non-keyframes against the window"),
      // ---- initialization ----
      flag(RGBDVIO_OPTION(static_start), "initialize at once from a still IMU and a frame with depth (not no_depth)"),
      number(RGBDVIO_OPTION(static_init.window_s), positive(), "s", "static start: length of the still segment"),
      number(RGBDVIO_OPTION(static_init.max_gyro_std), positive(), "rad/s",
             "static start: largest gyroscope standard deviation per axis in the still segment"),
      number(RGBDVIO_OPTION(static_init.max_accel_std), positive(), "m/s²",
             "static start: largest accelerometer standard deviation per axis in the still segment"),
      number(RGBDVIO_OPTION(static_init.max_accel_norm_error), positive(), "m/s²",
             "static start: largest | |mean accel| − g_norm |"),
      number(RGBDVIO_OPTION(static_init.max_image_translation_m), positive(), "m",
             "static start: largest camera translation the tracks show over the still segment"),
      number(RGBDVIO_OPTION(static_init.gyro_bias_std_radps), positive(), "rad/s",
             "static start: prior σ of the raw gyroscope's offset, per axis"),
      number(RGBDVIO_OPTION(init_min_keyframes), atLeast(3), "",
             "keyframes collected before the first initialization attempt; at most window_size + 1"),
      number(RGBDVIO_OPTION(init_min_parallax_px), positive(), "px", "mean parallax needed between the SfM pair"),
      number(RGBDVIO_OPTION(init_max_gravity_tilt_std_deg), positive(), "deg",
             "initialization fails while the alignment's gravity direction is uncertain by more (1 sigma)"),
      number(RGBDVIO_OPTION(init_scale_check_rotation_std_deg), atLeast(0.0), "deg",
             "the camera-IMU rotation's uncertainty (1 sigma) that the alignment's scale check allows for"),
      number(RGBDVIO_OPTION(init_scale_check_time_offset_std_s), atLeast(0.0), "s",
             "the camera-IMU time offset's uncertainty (1 sigma) that the alignment's scale check allows for"),
      // ---- tracking quality and failure detection ----
      number(RGBDVIO_OPTION(min_tracked_landmarks), atLeast(1), "", "fewer usable landmarks in a frame: IMU only"),
      number(RGBDVIO_OPTION(max_imu_only_s), positive(), "s", "longer without vision: reset and re-initialize"),
      number(RGBDVIO_OPTION(max_accel_bias), positive(), "m/s²", "a larger accelerometer bias is a failure"),
      number(RGBDVIO_OPTION(max_gyro_bias), positive(), "rad/s", "a larger gyroscope bias is a failure"),
      number(RGBDVIO_OPTION(max_speed), positive(), "m/s", "a larger speed is a failure"),
      number(RGBDVIO_OPTION(max_keyframe_jump_m), positive(), "m",
             "a larger position change between consecutive keyframes is a failure"),
      number(RGBDVIO_OPTION(max_keyframe_jump_deg), positive(), "deg",
             "a larger rotation between consecutive keyframes is a failure"),
  };
  return options;
}

#undef RGBDVIO_OPTION

const Option* find(const std::string& name) {
  for (const Option& o : table()) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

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

const std::vector<DerivedOptionField>& derivedEstimatorOptionFields() {
  static const std::vector<DerivedOptionField> fields = {
      {"tracker.depth.min_depth_m", "min_depth_m"},
      {"tracker.depth.max_depth_m", "max_depth_m"},
      {"static_init.g_norm", "g_norm"},
  };
  return fields;
}

void setEstimatorOption(EstimatorOptions* options, const std::string& name, const std::string& value) {
  if (const Option* o = find(name)) {
    o->set(*options, value);
    return;
  }
  for (const DerivedOptionField& d : derivedEstimatorOptionFields()) {
    if (d.name == name) throw ConfigError("estimator option '" + name + "' is set from " + d.source + "; set that");
  }
  std::string close;
  const std::string stem = name.substr(name.rfind('.') == std::string::npos ? 0 : name.rfind('.') + 1);
  for (const Option& o : table()) {
    if (o.name.find(stem.substr(0, std::min<size_t>(stem.size(), 5))) != std::string::npos) close += " " + o.name;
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

std::vector<OptionDescription> estimatorOptionTable(const EstimatorOptions& options) {
  std::vector<OptionDescription> out;
  for (const Option& o : table()) out.push_back({o.name, o.get(options), o.range, o.unit, o.doc});
  return out;
}

std::vector<std::string> describeEstimatorOptions(const EstimatorOptions& options) {
  std::vector<std::string> out;
  for (const OptionDescription& d : estimatorOptionTable(options)) {
    const bool words = d.range[0] != '(' && d.range[0] != '[';
    out.push_back(d.name + " = " + d.value + "  # " + (d.unit.empty() ? "" : d.unit + " ") +
                  (words ? "one of " : "in ") + d.range + ": " + d.doc);
  }
  return out;
}

std::string estimatorOptionsMarkdown() {
  std::ostringstream md;
  md << "# Estimator options\n\n"
        "Every field of `EstimatorOptions` (`include/rgbdvio/estimator/estimator_options.h` and the option\n"
        "structs it holds), by the dotted name that `rgbdvio_run --set NAME=VALUE` and an `--options` YAML\n"
        "file take (flat dotted names, or nested maps such as `tracker: {max_features: 200}`). The default\n"
        "is the struct's; `rgbdvio_run DATASET --print-options` prints the values a run would use, with\n"
        "the dataset's calibration applied (`EstimatorOptions::fromCalibration`). `EstimatorOptions::validate()`\n"
        "refuses a value outside its range, and a few combinations named in the description.\n\n"
        "This file is generated from the option table in `src/estimator/option_registry.cpp` by\n"
        "`rgbdvio_options --markdown > docs/options.md`; a test checks that it is up to date.\n\n"
        "| name | default | range | unit | description |\n"
        "|---|---|---|---|---|\n";
  for (const OptionDescription& d : estimatorOptionTable(EstimatorOptions{})) {
    std::string range = d.range;
    for (size_t p = range.find('|'); p != std::string::npos; p = range.find('|', p + 2)) range.replace(p, 1, "\\|");
    md << "| `" << d.name << "` | " << d.value << " | " << range << " | " << d.unit << " | " << d.doc << " |\n";
  }
  md << "\nSet from another option, not options of their own:\n\n";
  for (const DerivedOptionField& d : derivedEstimatorOptionFields()) {
    md << "- `" << d.name << "`: `" << d.source << "`\n";
  }
  return md.str();
}

void checkEstimatorOptionRanges(const EstimatorOptions& options) {
  for (const Option& o : table()) {
    if (!o.in_range(options)) {
      throw ConfigError("EstimatorOptions: " + o.name + " must be " + (o.words ? "one of " : "in ") + o.range +
                        ", got " + o.get(options));
    }
  }
}

}  // namespace rgbdvio
