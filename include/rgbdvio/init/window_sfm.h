// Vision-only structure from motion over the initializer's window of keyframes, with metric
// scale from depth (paper V.A): relative pose of a well-separated pair, triangulation, PnP for
// the other keyframes, and a global bundle adjustment (Ceres) with the depths as priors.
#pragma once

#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/init/init_status.h>
#include <rgbdvio/init/observations.h>
#include <rgbdvio/init/relative_pose_solver.h>

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace rgbdvio {

struct WindowSfmOptions {
  double focal_length_px = 460.0;
  int min_keyframes = 3;
  int min_common_features = 20;   ///< between the reference frame and the last keyframe
  double min_parallax_px = 15.0;  ///< average raw parallax of the reference pair
  int min_pnp_points = 8;         ///< 2D-3D matches needed to register a keyframe
  double pnp_threshold_px = 3.0;
  double pixel_sigma_px = 1.0;   ///< reprojection σ in the BA
  bool use_depth_priors = true;  ///< sensor depths as residuals (z_c − d)/σ_z(d) in the BA
  DepthNoiseModel depth_noise;
  double min_triangulation_angle_deg = 1.0;
  int max_ba_iterations = 50;
  double max_reprojection_rms_px = 3.0;  ///< after BA, inlier observations
  void validate() const;
};

struct WindowSfmResult {
  bool ok = false;
  InitFailure failure = InitFailure::none;
  std::string message;
  RelativePoseFailure pose_failure = RelativePoseFailure::none;  ///< last solver failure, if any

  int reference_frame = -1;                       ///< frame l of the relative pose pair (l, last)
  std::vector<Transform> T_c0_c;                  ///< camera k → camera of keyframe 0, metric
  std::map<uint64_t, Eigen::Vector3d> points_c0;  ///< landmarks in camera 0
  double reprojection_rms_px = 0.0;
  int num_observations = 0;
};

/// Builds the structure of `frames` (keyframes in time order). Never throws on bad geometry;
/// throws InputError on non-finite observations.
WindowSfmResult runWindowSfm(const std::vector<FrameObservations>& frames, const RelativePoseSolver& solver,
                             const WindowSfmOptions& options = {});

}  // namespace rgbdvio
