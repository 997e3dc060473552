// The sliding window: its keyframes, oldest first, and the landmarks they observe, with the
// landmarks' initialization (depth policy, two-view triangulation) and the window's moves:
// a keyframe in, the oldest out (re-anchoring its landmarks), or dropped before
// initialization. No optimization here (window_problem.h). Header-only.
#pragma once

#include <rgbdvio/estimator/depth_policy.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/feature_map.h>
#include <rgbdvio/estimator/keyframe.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

namespace rgbdvio {

/// What a two-view triangulation must show before its depth is trusted.
struct TriangulationLimits {
  /// Below this angle between the two rays the depth is noise.
  double min_parallax_deg = 1.0;
  /// The depth along the anchor ray must lie in this range: nearer is inside the rig, farther
  /// is beyond what a metre-scale baseline of a hand-held rig resolves.
  double min_depth_m = 0.1;
  double max_depth_m = 60.0;
};

/// Where the window assumes a depth for landmarks that nothing places
/// (EstimatorOptions::assumed_depth_m): `depth_m` while the window has too few measured depths
/// for their median (0: no assumed depths), and the parallax at which the assumption goes.
struct AssumedDepth {
  double depth_m = 0.0;
  double release_parallax_deg = 0.0;
};

inline AssumedDepth assumedDepthOf(const EstimatorOptions& o) {
  return {o.assumedDepthInForce(), o.assumed_depth_release_parallax_deg};
}

class SlidingWindow {
 public:
  using Keyframes = std::deque<std::unique_ptr<Keyframe>>;

  size_t size() const { return keyframes_.size(); }
  bool empty() const { return keyframes_.empty(); }
  Keyframe& front() { return *keyframes_.front(); }
  const Keyframe& front() const { return *keyframes_.front(); }
  Keyframe& back() { return *keyframes_.back(); }
  const Keyframe& back() const { return *keyframes_.back(); }
  Keyframe& operator[](size_t k) { return *keyframes_[k]; }
  const Keyframe& operator[](size_t k) const { return *keyframes_[k]; }
  const Keyframes& keyframes() const { return keyframes_; }
  /// Seconds from the second-oldest keyframe to the newest: the span left once the oldest goes.
  double spanWithoutOldestS() const {
    return size() < 2 ? 0.0 : 1e-9 * static_cast<double>(keyframes_.back()->t_ns - keyframes_[1]->t_ns);
  }
  /// Whether the oldest keyframe is to go: more than `keep` keyframes, and either more than
  /// `max_keep` or, with min_span_s > 0, the others spanning at least min_span_s
  /// (EstimatorOptions::window_size, window_max_size, window_min_span_s).
  bool overfull(int keep, double min_span_s, int max_keep) const {
    const int n = static_cast<int>(size());
    if (n <= keep) return false;
    if (min_span_s <= 0.0 || n > max_keep) return true;
    return spanWithoutOldestS() >= min_span_s;
  }

  FeatureMap& landmarks() { return map_; }
  const FeatureMap& landmarks() const { return map_; }

  /// Appends a keyframe at state time `t_state` with the front end's features (depth outside
  /// [min_depth_m, max_depth_m] is dropped) and the IMU since the last keyframe (ignored for
  /// the first keyframe of the window).
  Keyframe& addKeyframe(const FrameFeatures& features, int64_t t_state, const NavState& state,
                        std::shared_ptr<Preintegration> preint, double min_depth_m, double max_depth_m) {
    auto kf = std::make_unique<Keyframe>();
    kf->id = next_id_++;
    kf->t_ns = t_state;
    kf->td_reference_s = 1e-9 * static_cast<double>(t_state - features.t_ns);
    kf->setState(state);
    kf->preint = keyframes_.empty() ? nullptr : std::move(preint);
    kf->num_with_depth = features.num_with_depth;
    std::vector<LandmarkObservation> obs;
    std::vector<uint64_t> ids;
    obs.reserve(features.features.size());
    ids.reserve(features.features.size());
    // Depth is stored in every mode: no_depth ignores it in the window (DepthPolicy, depth
    // edges) but its initializer still needs it (there is no monocular SfM here).
    for (const TrackedFeature& f : features.features) {
      LandmarkObservation o;
      o.xy = f.xy;
      o.velocity = f.velocity_xy_s;
      o.depth_m = f.depth_m >= min_depth_m && f.depth_m <= max_depth_m ? f.depth_m : 0.0;
      if (o.depth_m > 0.0) o.depth_gradient = f.depth_gradient_xy;
      obs.push_back(o);
      ids.push_back(f.id);
    }
    map_.addKeyframeObservations(kf->id, obs, ids);
    keyframes_.push_back(std::move(kf));
    return *keyframes_.back();
  }

  const Keyframe* keyframeById(uint64_t id) const {
    for (const auto& kf : keyframes_) {
      if (kf->id == id) return kf.get();
    }
    return nullptr;
  }

  /// Drops the oldest keyframe without a trace (before initialization: nothing to keep of it).
  void dropOldest() {
    map_.removeKeyframe(keyframes_.front()->id, [](Landmark& lm) { lm.state = LambdaState::unknown; });
    keyframes_.pop_front();
    keyframes_.front()->preint.reset();
  }

  /// Removes the oldest keyframe after its marginalization: its landmarks are re-anchored at
  /// their next keyframe carrying the current estimate, and those whose new anchor has a depth
  /// reading get the depth policy again.
  void removeOldest(const Transform& T_b_c, const DepthPolicy& policy, double depth_scale) {
    const Keyframe& k0 = *keyframes_.front();
    const Transform T_w_c0 = k0.T_w_c(T_b_c);
    map_.removeKeyframe(k0.id, [&](Landmark& lm) {
      const LandmarkObservation& next = lm.observations[1];
      const Keyframe* kf = keyframeById(next.keyframe_id);
      const bool had_estimate = lm.state != LambdaState::unknown && lm.inverse_depth > 0.0;
      lm.state = LambdaState::unknown;
      lm.has_depth_prior = false;
      if (kf == nullptr) return;
      if (had_estimate) {
        const Eigen::Vector3d P_w =
            T_w_c0 * (Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0) / lm.inverse_depth);
        const Eigen::Vector3d P_c = kf->T_w_c(T_b_c).inverse() * P_w;
        if (P_c.z() > kMinReanchoredDepth_m) {
          lm.inverse_depth = 1.0 / P_c.z();
          lm.state = LambdaState::free;
        }
      }
    });
    keyframes_.pop_front();
    keyframes_.front()->preint.reset();
    for (auto& [id, lm] : map_.landmarks()) {
      if (lm.anchorKeyframe() != keyframes_.front()->id) continue;
      if (lm.anchor().depth_m > 0.0) policy.apply(lm, depth_scale);
    }
  }

  /// Keyframes and landmarks gone; keyframe ids keep counting.
  void clear() {
    keyframes_.clear();
    map_.clear();
  }

  /// Gives every landmark without an estimate one: the depth policy where the anchor has a
  /// reading; else the reading itself as a free λ's start (every mode that reads depth); else
  /// a two-view triangulation; else, with an assumed depth and a second observation, λ at the
  /// median depth of the landmarks placed otherwise (assumed.depth_m while they are too few),
  /// held there by its prior (Landmark::assumed_inverse_depth). An assumed depth's prior goes
  /// once the landmark's rays part by assumed.release_parallax_deg.
  void initializeLandmarks(const DepthPolicy& policy, double depth_scale, const Transform& T_b_c,
                           const AssumedDepth& assumed = {}, const TriangulationLimits& limits = {}) {
    TriangulationLimits release = limits;
    release.min_parallax_deg = assumed.release_parallax_deg;
    std::vector<Landmark*> unplaced;
    for (auto& [id, lm] : map_.landmarks()) {
      if (lm.state != LambdaState::unknown) {
        // Only the parallax is tested: the optimized λ stays.
        if (lm.assumed_inverse_depth > 0.0 && release.min_parallax_deg > 0.0 &&
            triangulatedDepth(lm, T_b_c, release) > 0.0) {
          lm.assumed_inverse_depth = 0.0;
        }
        continue;
      }
      lm.assumed_inverse_depth = 0.0;
      policy.apply(lm, depth_scale);
      if (lm.state == LambdaState::unknown && lm.anchor().depth_m > 0.0 && policy.readsDepth()) {
        lm.inverse_depth = depth_scale / lm.anchor().depth_m;
        lm.state = LambdaState::free;
      }
      if (lm.state == LambdaState::unknown) triangulate(lm, T_b_c, limits);
      if (lm.state == LambdaState::unknown && lm.observations.size() >= 2) unplaced.push_back(&lm);
    }
    if (!(assumed.depth_m > 0.0) || unplaced.empty()) return;
    const double assumed_inverse_depth = medianMeasuredInverseDepth(1.0 / assumed.depth_m);
    for (Landmark* lm : unplaced) {
      lm->inverse_depth = assumed_inverse_depth;
      lm->assumed_inverse_depth = assumed_inverse_depth;
      lm->state = LambdaState::free;
    }
  }

  /// The median λ of the landmarks whose depth is not assumed (a reading, a triangulation,
  /// the initialization's points where they hold no assumed depth), or `fallback` while fewer than
  /// kMinLandmarksForMedianDepth have one.
  double medianMeasuredInverseDepth(double fallback) const {
    std::vector<double> lambdas;
    for (const auto& [id, lm] : map_.landmarks()) {
      if (lm.state != LambdaState::unknown && lm.assumed_inverse_depth == 0.0 && lm.inverse_depth > 0.0) {
        lambdas.push_back(lm.inverse_depth);
      }
    }
    if (lambdas.size() < kMinLandmarksForMedianDepth) return fallback;
    const auto mid = lambdas.begin() + static_cast<std::ptrdiff_t>(lambdas.size() / 2);
    std::nth_element(lambdas.begin(), mid, lambdas.end());
    return *mid;
  }

  /// Linear two-view triangulation (midpoint of the rays) of a landmark from its anchor and
  /// the observation with the widest baseline; false (λ untouched) when no pair qualifies.
  bool triangulate(Landmark& lm, const Transform& T_b_c, const TriangulationLimits& limits = {}) const {
    const double depth = triangulatedDepth(lm, T_b_c, limits);
    if (depth == 0.0) return false;
    lm.inverse_depth = 1.0 / depth;
    lm.state = LambdaState::free;
    return true;
  }

  /// The depth along the anchor ray that triangulate() would give the landmark, 0 when no pair
  /// of its rays qualifies under `limits`.
  double triangulatedDepth(const Landmark& lm, const Transform& T_b_c, const TriangulationLimits& limits = {}) const {
    const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
    if (anchor == nullptr || lm.observations.size() < 2) return 0.0;
    const Transform T_w_ci = anchor->T_w_c(T_b_c);
    const Eigen::Vector3d ray_i = T_w_ci.rotation() * Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0);
    const double max_cos_parallax = std::cos(limits.min_parallax_deg * M_PI / 180.0);
    double best_baseline = 0.0;
    double best_depth = 0.0;
    for (size_t k = 1; k < lm.observations.size(); ++k) {
      const Keyframe* kf = keyframeById(lm.observations[k].keyframe_id);
      if (kf == nullptr) continue;
      const Transform T_w_cj = kf->T_w_c(T_b_c);
      const Eigen::Vector3d b = T_w_cj.translation() - T_w_ci.translation();
      const Eigen::Vector3d ray_j =
          T_w_cj.rotation() * Eigen::Vector3d(lm.observations[k].xy.x(), lm.observations[k].xy.y(), 1.0);
      // Solve s ray_i − u ray_j = b in least squares; s is the depth along the anchor ray (z = s).
      Eigen::Matrix<double, 3, 2> A;
      A << ray_i, -ray_j;
      const Eigen::Matrix2d AtA = A.transpose() * A;
      if (std::abs(AtA.determinant()) < 1e-12) continue;
      const Eigen::Vector2d su = AtA.inverse() * (A.transpose() * b);
      if (su.x() <= 0.0 || su.y() <= 0.0) continue;
      const double cos_par = ray_i.normalized().dot(ray_j.normalized());
      if (cos_par > max_cos_parallax) continue;
      if (b.norm() > best_baseline) {
        best_baseline = b.norm();
        best_depth = su.x();
      }
    }
    if (best_depth < limits.min_depth_m || best_depth > limits.max_depth_m) return 0.0;
    return best_depth;
  }

  /// Features of a frame that are window landmarks with an estimate.
  int countUsableLandmarks(const FrameFeatures& features) const {
    int n = 0;
    for (const TrackedFeature& f : features.features) {
      const auto it = map_.landmarks().find(f.id);
      if (it != map_.landmarks().end() && it->second.state != LambdaState::unknown) ++n;
    }
    return n;
  }

  /// Landmarks with an estimate, in id order, each at its anchor's ray scaled by 1/λ, mapped
  /// by `world_from_session` (the output frame).
  std::vector<LandmarkEstimate> landmarkEstimates(const Transform& T_b_c, const Transform& world_from_session) const {
    std::vector<LandmarkEstimate> out;
    out.reserve(map_.size());
    for (const auto& [id, lm] : map_.landmarks()) {
      if (lm.state == LambdaState::unknown || !(lm.inverse_depth > 0.0)) continue;
      const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
      if (anchor == nullptr) continue;
      const Eigen::Vector3d ray(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0);
      out.push_back({id, world_from_session * (anchor->T_w_c(T_b_c) * (ray / lm.inverse_depth))});
    }
    return out;
  }

 private:
  /// A re-anchored landmark nearer its new anchor than this has no usable estimate there.
  static constexpr double kMinReanchoredDepth_m = 0.05;
  /// Fewer landmarks with a measured depth do not say how deep the scene is.
  static constexpr size_t kMinLandmarksForMedianDepth = 10;

  Keyframes keyframes_;
  FeatureMap map_;
  uint64_t next_id_ = 0;
};

}  // namespace rgbdvio
