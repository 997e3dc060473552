// Randomized synthetic two-view problems (a pinhole camera seeing random points from two
// nearby poses, with pixel and depth noise), for the relative pose tests and benchmarks.
#pragma once

#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/init/observations.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <numeric>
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

// ---- definitions ------------------------------------------------------------------------

namespace synthesis_detail {

inline Eigen::Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

}  // namespace synthesis_detail

inline TwoViewProblem makeTwoViewProblem(const TwoViewSynthesisOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(o.min_rotation_deg * M_PI / 180.0, o.max_rotation_deg * M_PI / 180.0);
  std::uniform_real_distribution<double> base(o.min_baseline_m, o.max_baseline_m);
  const Eigen::Matrix3d R = expSO3(angle(rng) * synthesis_detail::randomUnit(rng));
  const Eigen::Vector3d t = base(rng) * synthesis_detail::randomUnit(rng);
  return makeTwoViewProblem(o, R, t, rng);
}

inline TwoViewProblem makeTwoViewProblem(const TwoViewSynthesisOptions& o, const Eigen::Matrix3d& R_ji,
                                         const Eigen::Vector3d& t_ji, std::mt19937_64& rng) {
  TwoViewProblem p;
  p.R_ji = R_ji;
  p.t_ji = t_ji;
  const double f = o.focal_length_px;
  const double cx = 0.5 * o.width_px;
  const double cy = 0.5 * o.height_px;
  std::uniform_real_distribution<double> ux(0.0, o.width_px), uy(0.0, o.height_px);
  std::uniform_real_distribution<double> uz(o.min_scene_depth_m, o.max_scene_depth_m);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double sn = o.pixel_sigma_px / f;

  const auto inImage = [&](const Eigen::Vector3d& P) {
    if (P.z() < 0.1) return false;
    const double u = f * P.x() / P.z() + cx;
    const double v = f * P.y() / P.z() + cy;
    return u >= 0.0 && u < o.width_px && v >= 0.0 && v < o.height_px;
  };
  int guard = 0;
  while (static_cast<int>(p.points_i.size()) < o.num_features && guard++ < 100000) {
    const double z = uz(rng);
    const Eigen::Vector3d P_i(z * (ux(rng) - cx) / f, z * (uy(rng) - cy) / f, z);
    if (!inImage(R_ji * P_i + t_ji)) continue;
    p.points_i.push_back(P_i);
  }
  const int n = static_cast<int>(p.points_i.size());

  // Depth readings for num_depth of the points whose true depth is in the sensor's range.
  std::vector<int> in_range;
  for (int k = 0; k < n; ++k) {
    const double z = p.points_i[k].z();
    if (z >= o.min_sensor_depth_m && z <= o.max_sensor_depth_m) in_range.push_back(k);
  }
  std::shuffle(in_range.begin(), in_range.end(), rng);
  std::vector<uint8_t> has_depth(n, 0);
  for (int m = 0; m < std::min<int>(o.num_depth, static_cast<int>(in_range.size())); ++m) has_depth[in_range[m]] = 1;

  p.is_outlier.assign(n, 0);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& P_i = p.points_i[k];
    const Eigen::Vector3d P_j = R_ji * P_i + t_ji;
    TwoViewCorrespondence c;
    c.id = static_cast<uint64_t>(k);
    c.xy_i = P_i.head<2>() / P_i.z() + sn * Eigen::Vector2d(gauss(rng), gauss(rng));
    c.xy_j = P_j.head<2>() / P_j.z() + sn * Eigen::Vector2d(gauss(rng), gauss(rng));
    if (unit(rng) < o.outlier_fraction) {
      c.xy_j = Eigen::Vector2d((ux(rng) - cx) / f, (uy(rng) - cy) / f);
      p.is_outlier[k] = 1;
    }
    const auto reading = [&](double z) {
      double d = z + (o.depth_noise ? o.depth_noise_model.sigmaDepth(z) * gauss(rng) : 0.0);
      if (unit(rng) < o.outlier_depth_fraction) d *= 1.3 + 0.7 * unit(rng);
      return std::max(d, 1e-3);
    };
    if (has_depth[k]) {
      c.depth_i_m = reading(P_i.z());
      ++p.num_depth;
    }
    if (o.depth_in_frame_j && P_j.z() >= o.min_sensor_depth_m && P_j.z() <= o.max_sensor_depth_m) {
      c.depth_j_m = reading(P_j.z());
    }
    p.correspondences.push_back(c);
  }
  return p;
}

}  // namespace rgbdvio
