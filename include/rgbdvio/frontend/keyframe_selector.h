// Keyframe decision (paper section V): a frame is a keyframe when the mean parallax of the features
// it shares with the last keyframe exceeds a threshold (rotation-compensated) or too few are tracked.
#pragma once

#include <rgbdvio/frontend/feature_tracker.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace rgbdvio {

struct KeyframeSelectorOptions {
  /// Mean parallax, in pixels of a camera of focal length focal_length_px, that makes a keyframe.
  double min_parallax_px = 10.0;
  /// Fewer tracked features than this (features carried over from the previous frame) → keyframe.
  int min_tracked = 20;
  /// Fewer features shared with the last keyframe than this → keyframe (the parallax would rest
  /// on too few points to mean anything).
  int min_common = 10;
  /// Fewer than this fraction of the last keyframe's features still tracked → keyframe. The
  /// parallax is measured after de-rotation, so while the camera turns in place it stays small
  /// as the features leave the image; without this rule a real camera's tracks, which last a
  /// few frames under blur, all die between two keyframes and the window falls apart.
  double min_common_fraction = 0.5;
  /// Longer than this since the last keyframe → keyframe (0 = never). Without parallax — the
  /// device held still — the window would otherwise never be optimized, and the IMU alone
  /// would carry the state (biases unestimated) for as long as the stillness lasts.
  double max_interval_s = 0.5;
  void validate() const;
};

enum class KeyframeReason { first_frame, parallax, few_tracked, few_common, interval, none };

struct KeyframeDecision {
  bool is_keyframe = false;
  KeyframeReason reason = KeyframeReason::none;
  double mean_parallax_px = 0.0;  ///< over the features shared with the last keyframe
  int num_common = 0;             ///< features shared with the last keyframe
};

class KeyframeSelector {
 public:
  /// focal_length_px converts normalized-plane parallax to pixels (PinholeCamera::focalLength()).
  KeyframeSelector(double focal_length_px, const KeyframeSelectorOptions& options = {});

  /// Decides on `frame` and, when it is a keyframe, makes it the new reference. R_ckf_ccur
  /// (optional): the rotation of the current camera in the last keyframe's, e.g. integrated
  /// from the gyroscope; the parallax is then measured after de-rotating the keyframe rays,
  /// ‖xy_cur − π(R_ckf_ccurᵀ [xy_kf; 1])‖ · f, so a pure rotation gives ≈ 0. Without it the
  /// raw ‖xy_cur − xy_kf‖ · f is used. `frame.features` must be sorted by id (as the tracker gives).
  KeyframeDecision decide(const FrameFeatures& frame, const Eigen::Matrix3d* R_ckf_ccur = nullptr);

  /// Forgets the reference keyframe (the next frame becomes a keyframe).
  void reset() { has_keyframe_ = false; }

 private:
  double focal_length_px_;
  KeyframeSelectorOptions options_;
  bool has_keyframe_ = false;
  int64_t kf_t_ns_ = 0;
  std::vector<uint64_t> kf_ids_;
  std::vector<Eigen::Vector2d> kf_xy_;
};

}  // namespace rgbdvio
