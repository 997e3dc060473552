#include <rgbdvio/init/observations.h>
#include <rgbdvio/init/relative_pose_solver.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

namespace rgbdvio {

std::vector<TwoViewCorrespondence> matchFrames(const FrameObservations& frame_i, const FrameObservations& frame_j) {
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

const char* toString(RelativePoseFailure failure) {
  switch (failure) {
    case RelativePoseFailure::none:
      return "none";
    case RelativePoseFailure::too_few_correspondences:
      return "too_few_correspondences";
    case RelativePoseFailure::too_few_depth_points:
      return "too_few_depth_points";
    case RelativePoseFailure::degenerate_configuration:
      return "degenerate_configuration";
    case RelativePoseFailure::pure_rotation:
      return "pure_rotation";
    case RelativePoseFailure::ransac_failed:
      return "ransac_failed";
    case RelativePoseFailure::refinement_failed:
      return "refinement_failed";
  }
  return "unknown";
}

double sampsonDistance(const Eigen::Matrix3d& E, const Eigen::Vector2d& xy_i, const Eigen::Vector2d& xy_j) {
  const Eigen::Vector3d x1(xy_i.x(), xy_i.y(), 1.0);
  const Eigen::Vector3d x2(xy_j.x(), xy_j.y(), 1.0);
  const Eigen::Vector3d Ex1 = E * x1;
  const Eigen::Vector3d Etx2 = E.transpose() * x2;
  const double e = x2.dot(Ex1);
  const double den = Ex1.head<2>().squaredNorm() + Etx2.head<2>().squaredNorm();
  if (den <= 0.0) return std::abs(e) > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  return std::abs(e) / std::sqrt(den);
}

void checkCorrespondences(const std::vector<TwoViewCorrespondence>& correspondences) {
  for (size_t k = 0; k < correspondences.size(); ++k) {
    const TwoViewCorrespondence& c = correspondences[k];
    if (!c.xy_i.allFinite() || !c.xy_j.allFinite() || !std::isfinite(c.depth_i_m) || !std::isfinite(c.depth_j_m)) {
      throw InputError("relative pose: correspondence " + std::to_string(k) + " (id " + std::to_string(c.id) +
                       ") is not finite");
    }
    if (c.depth_i_m < 0.0 || c.depth_j_m < 0.0) {
      throw InputError("relative pose: correspondence " + std::to_string(k) + " (id " + std::to_string(c.id) +
                       ") has a negative depth; 0 means none");
    }
  }
}

}  // namespace rgbdvio
