#include <rgbdvio/init/two_view_synthesis.h>

#include <rgbdvio/geometry/so3.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace rgbdvio {

namespace {

Eigen::Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

}  // namespace

TwoViewProblem makeTwoViewProblem(const TwoViewSynthesisOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(o.min_rotation_deg * M_PI / 180.0, o.max_rotation_deg * M_PI / 180.0);
  std::uniform_real_distribution<double> base(o.min_baseline_m, o.max_baseline_m);
  const Eigen::Matrix3d R = expSO3(angle(rng) * randomUnit(rng));
  const Eigen::Vector3d t = base(rng) * randomUnit(rng);
  return makeTwoViewProblem(o, R, t, rng);
}

TwoViewProblem makeTwoViewProblem(const TwoViewSynthesisOptions& o, const Eigen::Matrix3d& R_ji,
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
