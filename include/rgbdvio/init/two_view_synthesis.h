// Randomized synthetic two-view problems (a pinhole camera seeing random points from two
// nearby poses, with pixel and depth noise), for the relative pose tests and benchmarks.
#pragma once

#include <rgbdvio/init/observations.h>

#include <Eigen/Core>

#include <random>
#include <vector>

namespace rgbdvio {

struct TwoViewSynthesisOptions {
  int num_features = 100;
  int num_depth = 20;                ///< features that get a depth in frame i (capped by how many are in range)
  bool depth_in_frame_j = false;     ///< also give a depth in frame j (same range and noise)
  double focal_length_px = 459.357;  ///< VCU-RVI Structure Core
  double width_px = 640.0;
  double height_px = 480.0;
  double min_scene_depth_m = 0.5;  ///< true depths drawn uniformly in [min, max]
  double max_scene_depth_m = 8.0;
  double min_sensor_depth_m = 0.3;  ///< only points in this range can carry a depth reading
  double max_sensor_depth_m = 5.0;
  double min_baseline_m = 0.05;
  double max_baseline_m = 0.30;
  double min_rotation_deg = 2.0;
  double max_rotation_deg = 15.0;
  double pixel_sigma_px = 0.0;  ///< Gaussian noise on both views' image points
  bool depth_noise = false;     ///< Gaussian depth noise with σ_z(z) of `depth_noise_model`
  DepthNoiseModel depth_noise_model;
  double outlier_fraction = 0.0;        ///< correspondences whose frame-j point is replaced by a random one
  double outlier_depth_fraction = 0.0;  ///< depth readings multiplied by U(1.3, 2) (edge bleeding)
};

struct TwoViewProblem {
  std::vector<TwoViewCorrespondence> correspondences;
  Eigen::Matrix3d R_ji = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_ji = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points_i;  ///< the true points in frame i
  std::vector<uint8_t> is_outlier;        ///< frame-j point replaced
  int num_depth = 0;                      ///< depth readings actually given in frame i
};

/// Draws one problem. Points are resampled until they project inside both images.
TwoViewProblem makeTwoViewProblem(const TwoViewSynthesisOptions& options, std::mt19937_64& rng);

/// Same, with the relative pose given instead of drawn.
TwoViewProblem makeTwoViewProblem(const TwoViewSynthesisOptions& options, const Eigen::Matrix3d& R_ji,
                                  const Eigen::Vector3d& t_ji, std::mt19937_64& rng);

}  // namespace rgbdvio
