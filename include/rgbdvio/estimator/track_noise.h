// The track noise model measured online: σ in every direction, and κ times the image speed
// along each sight's motion (factors/bearing_noise.h), fitted to the window's reprojection
// errors. Eigen only, header-only.
#pragma once

#include <rgbdvio/factors/bearing_noise.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rgbdvio {

/// One component of an observation's reprojection error, along an eigenvector of the model's
/// speed term M = u̇_i u̇_iᵀ + u̇_j u̇_jᵀ: its variance is σ² + κ² μ, μ the eigenvalue.
struct SpeedErrorComponent {
  double error_px = 0.0;
  double speed_sq = 0.0;  ///< μ, (px/s)²
};

/// Appends the two components of an observation's error e (px) with sight velocities u̇_i, u̇_j (px/s).
inline void appendSpeedComponents(const Eigen::Vector2d& e_px, const Eigen::Vector2d& velocity_i_px,
                                  const Eigen::Vector2d& velocity_j_px, std::vector<SpeedErrorComponent>* out) {
  const SpeedEigenbasis b = speedEigenbasis(velocity_i_px, velocity_j_px);
  out->push_back({b.u1.dot(e_px), b.u1.dot(b.M * b.u1)});
  out->push_back({b.u2.dot(e_px), b.u2.dot(b.M * b.u2)});
}

/// σ (px) and κ (s) such that the normalized squared errors c²/(σ² + κ² μ) have the median of
/// χ²₁ both over the slower half of the components (which fixes σ) and over the faster half
/// (which fixes κ): a robust fit that one track in ten far off does not move. `dof_factor`
/// scales every c² for the degrees of freedom the solution absorbed. κ is 0 when the faster
/// half shows no more error than σ gives; at most kappa_max_s. Reorders `components`; false
/// (outputs untouched) with fewer than 20.
inline bool fitSpeedNoise(std::vector<SpeedErrorComponent>& components, double dof_factor, double kappa_max_s,
                          double* sigma_px, double* kappa_s) {
  if (components.size() < 20) return false;
  constexpr double kChi2Median = 0.454936;  // median of χ² with one degree of freedom
  std::sort(components.begin(), components.end(),
            [](const SpeedErrorComponent& a, const SpeedErrorComponent& b) { return a.speed_sq < b.speed_sq; });
  const auto mid = components.begin() + static_cast<std::ptrdiff_t>(components.size() / 2);
  std::vector<double> z;
  // The median of c²/(σ² + κ² μ) over [begin, end): it falls as σ or κ grows.
  const auto median = [&](auto begin, auto end, double sigma2, double kappa2) {
    z.clear();
    for (auto it = begin; it != end; ++it) {
      z.push_back(dof_factor * it->error_px * it->error_px / (sigma2 + kappa2 * it->speed_sq));
    }
    auto m = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
    std::nth_element(z.begin(), m, z.end());
    return *m;
  };
  // Bisection in log space for the root of median(x) = χ²₁'s median, x in [lo, hi]; 30 steps
  // narrow the widest bracket below (10¹⁴) to a ratio of 1 + 3·10⁻⁸.
  const auto solve = [&](double lo, double hi, auto&& median_at) {
    for (int i = 0; i < 30; ++i) {
      const double x = std::sqrt(lo * hi);
      (median_at(x) > kChi2Median ? lo : hi) = x;
    }
    return std::sqrt(lo * hi);
  };
  double sigma2 = 0.0, kappa2 = 0.0;
  // Two passes: the second σ sees the first κ (FitSpeedNoise.* checks what that recovers).
  for (int pass = 0; pass < 2; ++pass) {
    sigma2 = solve(1e-8, 1e6, [&](double s2) { return median(components.begin(), mid, s2, kappa2); });
    const double kappa2_max = kappa_max_s * kappa_max_s;
    if (median(mid, components.end(), sigma2, 0.0) <= kChi2Median) {
      kappa2 = 0.0;
    } else if (median(mid, components.end(), sigma2, kappa2_max) > kChi2Median) {
      kappa2 = kappa2_max;
    } else {
      kappa2 = solve(1e-14, kappa2_max, [&](double k2) { return median(mid, components.end(), sigma2, k2); });
    }
  }
  *sigma_px = std::sqrt(sigma2);
  *kappa_s = std::sqrt(kappa2);
  return true;
}

}  // namespace rgbdvio
