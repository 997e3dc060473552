#include <rgbdvio/estimator/feature_map.h>

#include <rgbdvio/error.h>

#include <string>

namespace rgbdvio {

void FeatureMap::addKeyframeObservations(uint64_t keyframe_id, const std::vector<LandmarkObservation>& observations,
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

void FeatureMap::removeNewestObservations(uint64_t keyframe_id) {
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

}  // namespace rgbdvio
