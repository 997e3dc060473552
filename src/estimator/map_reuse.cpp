#include <rgbdvio/estimator/map_reuse.h>

#include <rgbdvio/frontend/binary_descriptor.h>

#include <cmath>
#include <unordered_set>
#include <vector>

namespace rgbdvio {

void MapReuse::describe(Keyframe& kf, const FrameFeatures& features, const cv::Mat& grey,
                        const Transform& T_b_c) const {
  if (grey.empty()) return;
  const Eigen::Quaterniond q_c_w = (kf.T_w_b() * T_b_c).rotation().conjugate();
  const Eigen::Vector3d down_c = q_c_w * Eigen::Vector3d(0.0, 0.0, -1.0);
  const double angle_deg = std::atan2(down_c.y(), down_c.x()) * 180.0 / M_PI;
  std::vector<Eigen::Vector2d> uv;
  uv.reserve(features.features.size());
  for (const TrackedFeature& f : features.features) uv.push_back(f.uv);
  const std::vector<DescribedPixel> described = describePixels(grey, uv, angle_deg);
  kf.described.clear();
  kf.described.reserve(described.size());
  for (const DescribedPixel& d : described) {
    const TrackedFeature& f = features.features[d.index];
    kf.described.push_back({f.id, f.uv, f.xy, d.descriptor});
  }
}

void MapReuse::match(Keyframe& kf, const SlidingWindow& window, const Transform& T_b_c,
                     const Transform& world_from_session, double pixel_sigma_px, EstimatorStats* stats) const {
  if (kf.described.empty() || map_.size() == 0) return;
  std::unordered_set<uint64_t> live;
  live.reserve(window.landmarks().landmarks().size());
  for (const auto& [id, lm] : window.landmarks().landmarks()) live.insert(id);
  const MapQueryResult r =
      map_.query(world_from_session * kf.T_w_c(T_b_c), kf.t_ns, kf.described, live, pixel_sigma_px);
  if (r.candidates > 0) ++stats->map_queries;
  if (r.inliers.empty()) return;
  ++stats->map_recognitions;
  stats->map_matches += static_cast<int64_t>(r.inliers.size());
  kf.map_observations.clear();
  const Transform session_from_world = world_from_session.inverse();
  for (const MapMatch& m : r.inliers) {
    kf.map_observations.push_back({session_from_world * m.p_w, kf.described[m.feature].xy});
  }
}

void MapReuse::store(const Keyframe& kf, const SlidingWindow& window, const Transform& T_b_c,
                     const Transform& world_from_session, EstimatorStats* stats) {
  if (!map_.add(stored(kf, window, T_b_c, world_from_session))) return;
  stats->map_keyframes = static_cast<int64_t>(map_.size());
  stats->map_points = static_cast<int64_t>(map_.numPoints());
}

StoredKeyframe MapReuse::stored(const Keyframe& kf, const SlidingWindow& window, const Transform& T_b_c,
                                const Transform& world_from_session) const {
  StoredKeyframe s;
  s.t_ns = kf.t_ns;
  s.T_w_c = world_from_session * kf.T_w_c(T_b_c);  // output frame
  s.points.reserve(kf.described.size());
  for (const MapQueryFeature& f : kf.described) {
    const Landmark* lm = window.landmarks().find(f.track_id);
    if (lm == nullptr || lm->state == LambdaState::unknown || lm->anchorKeyframe() != kf.id) continue;
    if (lm->state != LambdaState::fixed && !lm->has_depth_prior && lm->observations.size() < 3) continue;
    if (lm->assumed_inverse_depth > 0.0) continue;  // its depth is a guess, not a place to return to
    const double z = 1.0 / lm->inverse_depth;
    if (!(z >= min_depth_m_ && z <= max_depth_m_)) continue;
    MapPoint p;
    p.p_w = s.T_w_c * (Eigen::Vector3d(lm->anchor().xy.x(), lm->anchor().xy.y(), 1.0) * z);
    p.descriptor = f.descriptor;
    p.track_id = f.track_id;
    s.points.push_back(p);
  }
  return s;
}

}  // namespace rgbdvio
