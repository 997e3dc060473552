// The interface of the two-view relative pose solvers used to seed the initializer's SfM:
// HybridPnP (the paper's HPnP) and EpnpRansac (the VINS-RGBD baseline).
#pragma once

#include <rgbdvio/init/observations.h>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace rgbdvio {

/// Why a relative pose could not be estimated.
enum class RelativePoseFailure {
  none,
  too_few_correspondences,   ///< fewer 2D-2D matches than the solver's minimum
  too_few_depth_points,      ///< fewer matches with depth in frame i than needed for the scale
  degenerate_configuration,  ///< image points (nearly) collinear, or a rank-deficient system
  pure_rotation,             ///< parallax too small: translation direction unobservable
  ransac_failed,             ///< RANSAC found no model or too few inliers
  refinement_failed,         ///< the nonlinear refinement diverged or produced a non-finite pose
};

/// The pose of frame i in frame j, P_j = R_ji P_i + t_ji, or a failure with its reason.
struct RelativePoseResult {
  bool ok = false;
  RelativePoseFailure failure = RelativePoseFailure::none;
  std::string message;  ///< human-readable detail (counts, thresholds)

  Eigen::Matrix3d R_ji = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_ji = Eigen::Vector3d::Zero();
  std::vector<uint8_t> inliers;  ///< one flag per input correspondence
  int num_inliers = 0;
  int num_depth_inliers = 0;  ///< inliers that carried the scale (depth in frame i)

  static RelativePoseResult fail(RelativePoseFailure failure, std::string message) {
    RelativePoseResult r;
    r.failure = failure;
    r.message = std::move(message);
    return r;
  }
};

class RelativePoseSolver {
 public:
  virtual ~RelativePoseSolver() = default;
  /// Short name for logs and tables ("hpnp", "epnp").
  virtual std::string name() const = 0;
  /// Never throws on bad geometry (a failure is returned); throws InputError on non-finite input.
  virtual RelativePoseResult solve(const std::vector<TwoViewCorrespondence>& correspondences) const = 0;
};

// ---- definitions ------------------------------------------------------------------------

inline const char* toString(RelativePoseFailure failure) {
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

/// Sampson distance (normalized-coordinate units) of a correspondence under E = [t]× R.
inline double sampsonDistance(const Eigen::Matrix3d& E, const Eigen::Vector2d& xy_i, const Eigen::Vector2d& xy_j) {
  const Eigen::Vector3d x1(xy_i.x(), xy_i.y(), 1.0);
  const Eigen::Vector3d x2(xy_j.x(), xy_j.y(), 1.0);
  const Eigen::Vector3d Ex1 = E * x1;
  const Eigen::Vector3d Etx2 = E.transpose() * x2;
  const double e = x2.dot(Ex1);
  const double den = Ex1.head<2>().squaredNorm() + Etx2.head<2>().squaredNorm();
  if (den <= 0.0) return std::abs(e) > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  return std::abs(e) / std::sqrt(den);
}

/// Throws InputError naming the index when a correspondence holds NaN/Inf or a negative depth.
inline void checkCorrespondences(const std::vector<TwoViewCorrespondence>& correspondences) {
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
