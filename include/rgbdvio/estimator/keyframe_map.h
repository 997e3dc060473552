// Map reuse: the keyframes that left the sliding window, kept with the landmarks they saw
// (world point and ORB descriptor), so that a keyframe that returns to a place can observe
// those landmarks again. The matches become MapPointFactors in the window: the estimate is
// tied to the map it made on the first visit, which bounds the drift of position and heading
// that a sliding window alone cannot observe.
//
// Matching is guided by the estimated pose (the drift between visits is centimetres, not
// metres): stored keyframes near the current camera are candidates, their points are
// projected into the current image, each is matched to the current features within
// search_radius_px by Hamming distance with a ratio test, and the matches must agree on one
// camera pose (PnP in RANSAC) close to the estimate.
#pragma once

#include <rgbdvio/frontend/binary_descriptor.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <unordered_set>
#include <vector>

namespace rgbdvio {

struct KeyframeMapOptions {
  /// A stored keyframe is a candidate only this long after it was made: the window's own
  /// tracks cover the recent past.
  double min_age_s = 5.0;
  double max_center_distance_m = 2.0;  ///< camera centres at most this far apart
  double max_view_angle_deg = 40.0;    ///< optical axes at most this far apart
  int max_candidates = 4;              ///< nearest stored keyframes searched
  double search_radius_px = 20.0;      ///< around a point's predicted pixel
  int max_hamming = 50;                ///< of 256 bits
  double ratio = 0.8;                  ///< best distance below ratio × second best
  int min_inliers = 15;                ///< matches that must agree on the pose
  /// Reprojection threshold of the PnP RANSAC and of the inlier count, in σ_τ: the track noise
  /// in force, which query() is given. A fixed pixel threshold at the noise of simulated tracks
  /// (3 px at the 1 px floor) finds no place on a real camera, whose tracks scatter by 2–4 px
  /// (docs/experiments/real_camera.md, "Map reuse on the real recording").
  double ransac_threshold_sigmas = 3.0;
  /// The pose the matches agree on may differ from the estimate by at most this: a larger
  /// correction is more likely a wrong place than drift.
  double max_correction_m = 0.3;
  double max_correction_deg = 5.0;
  /// A retired keyframe this close (both) to a stored one is not stored: the map keeps the
  /// first visit of each place, and stays bounded where the camera only revisits.
  double min_separation_m = 0.15;
  double min_separation_deg = 10.0;
  size_t max_keyframes = 3000;  ///< the oldest stored keyframe goes beyond this
  void validate() const;
};

struct MapPoint {
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
  BinaryDescriptor descriptor{};
  uint64_t track_id = 0;  ///< the front end's id of the track that made it
};

struct StoredKeyframe {
  int64_t t_ns = 0;
  Transform T_w_c;
  std::vector<MapPoint> points;
};

/// A feature of the current keyframe, described.
struct MapQueryFeature {
  uint64_t track_id = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< pixel
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  ///< undistorted normalized coordinates
  BinaryDescriptor descriptor{};
};

struct MapMatch {
  size_t feature = 0;  ///< index into the query features
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
};

struct MapQueryResult {
  std::vector<MapMatch> inliers;  ///< empty unless the place was recognised
  int candidates = 0;             ///< stored keyframes searched
  int descriptor_matches = 0;     ///< before the pose check
  Transform T_w_c_verified;       ///< the pose the inliers agree on (when recognised)
};

class KeyframeMap {
 public:
  KeyframeMap(const PinholeCamera& camera, const KeyframeMapOptions& options = {});

  /// Stores a keyframe unless one within min_separation is stored already. Returns whether it was.
  bool add(StoredKeyframe keyframe);

  /// Matches the features of a keyframe at time t_ns with estimated pose T_w_c against the
  /// stored keyframes. Tracks in `live_tracks` (still in the window) are not matched to the
  /// points they made themselves. `pixel_sigma_px` is the track noise σ_τ in force, the unit of
  /// ransac_threshold_sigmas.
  MapQueryResult query(const Transform& T_w_c, int64_t t_ns, const std::vector<MapQueryFeature>& features,
                       const std::unordered_set<uint64_t>& live_tracks, double pixel_sigma_px = 1.0) const;

  size_t size() const { return keyframes_.size(); }
  size_t numPoints() const;
  void clear() { keyframes_.clear(); }
  const KeyframeMapOptions& options() const { return options_; }

 private:
  PinholeCamera camera_;
  KeyframeMapOptions options_;
  std::deque<StoredKeyframe> keyframes_;
};

}  // namespace rgbdvio
