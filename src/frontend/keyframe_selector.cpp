// Keyframe selection by rotation-compensated parallax (see keyframe_selector.h).
#include <rgbdvio/error.h>
#include <rgbdvio/frontend/keyframe_selector.h>

#include <Eigen/Geometry>

#include <cmath>
#include <string>

namespace rgbdvio {

void KeyframeSelectorOptions::validate() const {
  if (!(min_parallax_px > 0.0) || !std::isfinite(min_parallax_px)) {
    throw ConfigError("KeyframeSelectorOptions.min_parallax_px: expected > 0, got " + std::to_string(min_parallax_px));
  }
  if (min_tracked < 0) {
    throw ConfigError("KeyframeSelectorOptions.min_tracked: expected >= 0, got " + std::to_string(min_tracked));
  }
  if (!(max_interval_s >= 0.0) || !std::isfinite(max_interval_s)) {
    throw ConfigError("KeyframeSelectorOptions.max_interval_s: expected >= 0, got " + std::to_string(max_interval_s));
  }
  if (!(min_common_fraction >= 0.0 && min_common_fraction <= 1.0)) {
    throw ConfigError("KeyframeSelectorOptions.min_common_fraction: expected 0..1, got " +
                      std::to_string(min_common_fraction));
  }
  if (min_common < 1) {
    throw ConfigError("KeyframeSelectorOptions.min_common: expected >= 1, got " + std::to_string(min_common));
  }
}

KeyframeSelector::KeyframeSelector(double focal_length_px, const KeyframeSelectorOptions& options)
    : focal_length_px_(focal_length_px), options_(options) {
  if (!(focal_length_px > 0.0) || !std::isfinite(focal_length_px)) {
    throw ConfigError("KeyframeSelector: focal_length_px must be finite and > 0, got " +
                      std::to_string(focal_length_px));
  }
  options_.validate();
}

KeyframeDecision KeyframeSelector::decide(const FrameFeatures& frame, const Eigen::Matrix3d* R_ckf_ccur) {
  KeyframeDecision d;
  if (has_keyframe_) {
    // Both lists are sorted by id: a merge join finds the shared features without a hash map.
    double sum = 0.0;
    size_t k = 0;
    for (const TrackedFeature& f : frame.features) {
      while (k < kf_ids_.size() && kf_ids_[k] < f.id) ++k;
      if (k == kf_ids_.size()) break;
      if (kf_ids_[k] != f.id) continue;
      Eigen::Vector2d predicted = kf_xy_[k];
      if (R_ckf_ccur != nullptr) {
        const Eigen::Vector3d p = R_ckf_ccur->transpose() * kf_xy_[k].homogeneous();
        if (p.z() <= 1e-6) continue;
        predicted = p.hnormalized();
      }
      sum += (f.xy - predicted).norm();
      ++d.num_common;
    }
    d.mean_parallax_px = d.num_common > 0 ? focal_length_px_ * sum / d.num_common : 0.0;
    if (frame.num_tracked < options_.min_tracked) {
      d.reason = KeyframeReason::few_tracked;
    } else if (d.num_common < options_.min_common ||
               d.num_common < options_.min_common_fraction * static_cast<double>(kf_ids_.size())) {
      d.reason = KeyframeReason::few_common;
    } else if (d.mean_parallax_px >= options_.min_parallax_px) {
      d.reason = KeyframeReason::parallax;
    } else if (options_.max_interval_s > 0.0 &&
               1e-9 * static_cast<double>(frame.t_ns - kf_t_ns_) >= options_.max_interval_s) {
      d.reason = KeyframeReason::interval;
    }
  } else {
    d.reason = KeyframeReason::first_frame;
  }
  d.is_keyframe = d.reason != KeyframeReason::none;
  if (d.is_keyframe) {
    has_keyframe_ = true;
    kf_t_ns_ = frame.t_ns;
    kf_ids_.clear();
    kf_xy_.clear();
    for (const TrackedFeature& f : frame.features) {
      kf_ids_.push_back(f.id);
      kf_xy_.push_back(f.xy);
    }
  }
  return d;
}

}  // namespace rgbdvio
