// Map reuse: keyframes leaving the window are stored with their well-estimated landmarks and
// descriptors (KeyframeMap); a new keyframe near a stored one is matched to it, and the
// matched map points observe it in the following solves (MapPointFactor), which ties the
// window's position and heading back to the map. The map is kept in the output frame, so it
// outlives a reset.
#pragma once

#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/keyframe.h>
#include <rgbdvio/estimator/keyframe_map.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>

#include <opencv2/core/mat.hpp>

namespace rgbdvio {

class MapReuse {
 public:
  /// Stored landmarks must lie within [min_depth_m, max_depth_m] of their keyframe.
  MapReuse(const PinholeCamera& camera, const KeyframeMapOptions& options, double min_depth_m, double max_depth_m)
      : map_(camera, options), min_depth_m_(min_depth_m), max_depth_m_(max_depth_m) {}

  /// Describes the keyframe's features in `grey`, the image just tracked, every patch turned
  /// to the direction of gravity in the image (estimated attitude), so that a return to the
  /// place under another roll matches.
  void describe(Keyframe& kf, const FrameFeatures& features, const cv::Mat& grey, const Transform& T_b_c) const;

  /// Matches a keyframe, at its estimated pose, to the stored keyframes, with the window's
  /// track noise σ_τ `pixel_sigma_px`; the landmarks the match confirms observe this keyframe
  /// from the next window solve on, and go into the prior with it.
  void match(Keyframe& kf, const SlidingWindow& window, const Transform& T_b_c, const Transform& world_from_session,
             double pixel_sigma_px, EstimatorStats* stats) const;

  /// Stores a keyframe leaving the window (with its landmarks as the window holds them).
  void store(const Keyframe& kf, const SlidingWindow& window, const Transform& T_b_c,
             const Transform& world_from_session, EstimatorStats* stats);

  /// The keyframe as the map keeps it: the world points (output frame) of its landmarks that
  /// the window estimated well (depth fixed, a depth prior, or three observations or more),
  /// with the descriptors of its features.
  StoredKeyframe stored(const Keyframe& kf, const SlidingWindow& window, const Transform& T_b_c,
                        const Transform& world_from_session) const;

  const KeyframeMap& map() const { return map_; }

 private:
  KeyframeMap map_;
  double min_depth_m_;
  double max_depth_m_;
};

}  // namespace rgbdvio
