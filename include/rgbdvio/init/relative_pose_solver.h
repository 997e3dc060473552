// The interface of the two-view relative pose solvers used to seed the initializer's SfM:
// HybridPnP (the paper's HPnP) and EpnpRansac (the VINS-RGBD baseline).
#pragma once

#include <rgbdvio/init/observations.h>

#include <Eigen/Core>

#include <cstdint>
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

const char* toString(RelativePoseFailure failure);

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

/// Sampson distance (normalized-coordinate units) of a correspondence under E = [t]× R.
double sampsonDistance(const Eigen::Matrix3d& E, const Eigen::Vector2d& xy_i, const Eigen::Vector2d& xy_j);

/// Throws InputError naming the index when a correspondence holds NaN/Inf or a negative depth.
void checkCorrespondences(const std::vector<TwoViewCorrespondence>& correspondences);

}  // namespace rgbdvio
