// The landmarks of the sliding window: each one's observations in the window's keyframes, its
// anchor (first observing keyframe) and its inverse depth λ there. Header-only.
#pragma once

#include <rgbdvio/error.h>

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace rgbdvio {

/// One observation of a landmark in one keyframe.
struct LandmarkObservation {
  uint64_t keyframe_id = 0;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();        ///< undistorted normalized
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< normalized units per second
  double depth_m = 0.0;                                ///< 0 = no valid depth
  Eigen::Vector2d depth_gradient = Eigen::Vector2d::Zero();  ///< TrackedFeature::depth_gradient_xy
};

/// How λ is determined in the optimization.
enum class LambdaState {
  unknown,  ///< not yet triangulated: not in the optimization
  free,     ///< optimized (triangulated or depth with a prior)
  fixed,    ///< held at 1/Z of the anchor depth
};

struct Landmark {
  uint64_t id = 0;
  std::vector<LandmarkObservation> observations;  ///< in keyframe order; [0] is the anchor
  double inverse_depth = 0.0;                     ///< λ in the anchor camera
  LambdaState state = LambdaState::unknown;
  bool has_depth_prior = false;  ///< dr_k on λ (anchor depth, far policy)
  /// > 0: nothing in the window measures this landmark's depth (no reading it may use, too
  /// little parallax), so a prior holds λ near this assumed value
  /// (EstimatorOptions::assumed_depth_m); 0: none.
  double assumed_inverse_depth = 0.0;

  const LandmarkObservation& anchor() const { return observations.front(); }
  uint64_t anchorKeyframe() const { return observations.front().keyframe_id; }
};

/// Landmarks kept in id order, so that the optimization problem is built in the same order on
/// every run (determinism).
class FeatureMap {
 public:
  /// Adds the observations of a new keyframe (features with id, xy, velocity, depth).
  /// Throws InputError when the two lists differ in length.
  void addKeyframeObservations(uint64_t keyframe_id, const std::vector<LandmarkObservation>& observations,
                               const std::vector<uint64_t>& feature_ids) {
    if (observations.size() != feature_ids.size()) {
      throw InputError("FeatureMap: " + std::to_string(observations.size()) + " observations for " +
                       std::to_string(feature_ids.size()) + " ids");
    }
    for (size_t k = 0; k < observations.size(); ++k) {
      Landmark& lm = landmarks_[feature_ids[k]];
      lm.id = feature_ids[k];
      LandmarkObservation obs = observations[k];
      obs.keyframe_id = keyframe_id;
      lm.observations.push_back(obs);
    }
  }

  /// Removes every observation of `keyframe_id` (the oldest keyframe, leaving the window).
  /// Landmarks anchored there are re-anchored at their next observation by `reanchor`
  /// (called with the landmark before its first observation is erased; it must set the new λ
  /// or mark the landmark unknown); landmarks left with no observation are erased.
  template <typename Reanchor>
  void removeKeyframe(uint64_t keyframe_id, Reanchor&& reanchor) {
    for (auto it = landmarks_.begin(); it != landmarks_.end();) {
      Landmark& lm = it->second;
      if (!lm.observations.empty() && lm.anchorKeyframe() == keyframe_id) {
        if (lm.observations.size() >= 2) reanchor(lm);
        lm.observations.erase(lm.observations.begin());
      }
      if (lm.observations.empty()) {
        it = landmarks_.erase(it);
      } else {
        ++it;
      }
    }
  }

  /// Drops the observation of `keyframe_id` (the newest keyframe, when it is discarded).
  void removeNewestObservations(uint64_t keyframe_id) {
    for (auto it = landmarks_.begin(); it != landmarks_.end();) {
      Landmark& lm = it->second;
      if (!lm.observations.empty() && lm.observations.back().keyframe_id == keyframe_id) lm.observations.pop_back();
      if (lm.observations.empty()) {
        it = landmarks_.erase(it);
      } else {
        ++it;
      }
    }
  }

  void erase(uint64_t landmark_id) { landmarks_.erase(landmark_id); }
  void clear() { landmarks_.clear(); }

  Landmark* find(uint64_t id) {
    const auto it = landmarks_.find(id);
    return it == landmarks_.end() ? nullptr : &it->second;
  }
  const Landmark* find(uint64_t id) const {
    const auto it = landmarks_.find(id);
    return it == landmarks_.end() ? nullptr : &it->second;
  }
  std::map<uint64_t, Landmark>& landmarks() { return landmarks_; }
  const std::map<uint64_t, Landmark>& landmarks() const { return landmarks_; }
  size_t size() const { return landmarks_.size(); }

 private:
  std::map<uint64_t, Landmark> landmarks_;
};

}  // namespace rgbdvio
