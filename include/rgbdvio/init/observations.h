// Input types of the initializer: per-frame feature observations (as the front end produces
// them), two-view correspondences built from them, and the depth noise model used for weights.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/factors/depth_noise_model.h>

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace rgbdvio {

/// One tracked feature in one frame: undistorted normalized coordinates (x/z, y/z) and the
/// sensor depth at its pixel (0 = no valid depth).
struct FeatureObservation {
  uint64_t id = 0;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  double depth_m = 0.0;

  bool hasDepth() const { return depth_m > 0.0; }
};

using FrameObservations = std::vector<FeatureObservation>;

/// The same feature seen in frame i and frame j.
struct TwoViewCorrespondence {
  uint64_t id = 0;
  Eigen::Vector2d xy_i = Eigen::Vector2d::Zero();
  Eigen::Vector2d xy_j = Eigen::Vector2d::Zero();
  double depth_i_m = 0.0;  ///< 0 = no depth in frame i
  double depth_j_m = 0.0;  ///< 0 = no depth in frame j
};

/// The features of `frame_i` that are also in `frame_j`, in the order of `frame_i`.
/// Throws InputError when an id repeats within one frame.
inline std::vector<TwoViewCorrespondence> matchFrames(const FrameObservations& frame_i,
                                                      const FrameObservations& frame_j) {
  std::unordered_map<uint64_t, size_t> index_j;
  index_j.reserve(frame_j.size());
  for (size_t k = 0; k < frame_j.size(); ++k) {
    if (!index_j.emplace(frame_j[k].id, k).second) {
      throw InputError("matchFrames: feature id " + std::to_string(frame_j[k].id) + " appears twice in frame j");
    }
  }
  std::unordered_map<uint64_t, int> seen_i;
  std::vector<TwoViewCorrespondence> out;
  out.reserve(std::min(frame_i.size(), frame_j.size()));
  for (const FeatureObservation& oi : frame_i) {
    if (++seen_i[oi.id] > 1) {
      throw InputError("matchFrames: feature id " + std::to_string(oi.id) + " appears twice in frame i");
    }
    const auto it = index_j.find(oi.id);
    if (it == index_j.end()) continue;
    const FeatureObservation& oj = frame_j[it->second];
    out.push_back({oi.id, oi.xy, oj.xy, oi.hasDepth() ? oi.depth_m : 0.0, oj.hasDepth() ? oj.depth_m : 0.0});
  }
  return out;
}

}  // namespace rgbdvio
