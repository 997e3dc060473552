// After a window solve: which landmarks disagree with the window (outliers, removed), and the
// image noise the agreeing ones show (the track noise σ_τ measured online). Header-only.
#pragma once

#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/track_noise.h>
#include <rgbdvio/factors/bearing_noise.h>
#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace rgbdvio {

/// What the outlier test saw of the landmarks it kept.
struct KeptReprojections {
  /// Per-axis reprojection errors (px) of the kept landmarks' observations (what
  /// TrackNoiseEstimator reads), gathered in the outlier test's pass.
  std::vector<double> abs_errors_px;
  /// Set before the test: also gather speed_components (TrackNoiseEstimator with a measured κ).
  bool collect_speed_components = false;
  /// The same errors split along and across their sights' motion (appendSpeedComponents).
  std::vector<SpeedErrorComponent> speed_components;
  int free_lambdas = 0;        ///< kept landmarks with a free λ
  int multi_view_inliers = 0;  ///< landmarks seen from two keyframes or more that agree with the window
  int rejected = 0;            ///< landmarks removed as outliers
  int rejected_fixed = 0;      ///< of them, landmarks whose λ the depth fixed (DepthUse::fixed)
};

struct OutlierTest {
  /// A landmark is an outlier when its mean reprojection error over its non-anchor
  /// observations exceeds max_error_sigmas σ_τ times margin (≈ 4.5σ: 3σ with a margin for
  /// the tails the Cauchy loss leaves in the solution).
  double max_error_sigmas = 3.0;
  double margin = 1.5;
  /// A λ outside [1/max_depth_m, 1/min_depth_m] has run away in the solve.
  double min_depth_m = 0.05;
  double max_depth_m = 100.0;
  /// Error charged to an observation behind its camera (normalized units: far above any threshold).
  double behind_camera_error = 1e3;
  /// The bearing noise in force (normalized): where it grows along the sights' motion
  /// (BearingNoise::grows) an error counts as σ_τ |Σ^(-1/2) e|, so that a fast sight's larger
  /// error along its motion is not taken for an outlier. kappa_s 0: |e|.
  BearingNoise bearing;
};

/// Removes from `window` the landmarks that disagree with it, given σ_τ `pixel_sigma_px` and
/// the focal length; fills `kept` (optional) with what the kept ones show.
inline void rejectOutliers(SlidingWindow& window, const Transform& T_b_c, double focal_length_px,
                           double pixel_sigma_px, KeptReprojections* kept = nullptr, const OutlierTest& test = {}) {
  std::vector<uint64_t> bad;
  const double f = focal_length_px;
  const double max_err = test.max_error_sigmas * pixel_sigma_px / f * test.margin;
  std::vector<double> errors_px;  // this landmark's, for `kept`
  std::vector<SpeedErrorComponent> components;
  const bool with_speed = kept != nullptr && kept->collect_speed_components;
  for (auto& [id, lm] : window.landmarks().landmarks()) {
    if (lm.state == LambdaState::unknown) continue;
    if (!(lm.inverse_depth > 1.0 / test.max_depth_m) || lm.inverse_depth > 1.0 / test.min_depth_m) {
      bad.push_back(id);
      if (kept != nullptr && lm.state == LambdaState::fixed) ++kept->rejected_fixed;
      continue;
    }
    const Keyframe* anchor = window.keyframeById(lm.anchorKeyframe());
    if (anchor == nullptr) continue;
    const Transform T_w_ci = anchor->T_w_c(T_b_c);
    const Eigen::Vector3d P_w =
        T_w_ci * (Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0) / lm.inverse_depth);
    double sum = 0.0;
    int n = 0;
    errors_px.clear();
    components.clear();
    for (size_t k = 1; k < lm.observations.size(); ++k) {
      const Keyframe* kf = window.keyframeById(lm.observations[k].keyframe_id);
      if (kf == nullptr) continue;
      const Eigen::Vector3d P_c = kf->T_w_c(T_b_c).inverse() * P_w;
      if (P_c.z() <= 0.0) {
        sum += test.behind_camera_error;
      } else {
        const Eigen::Vector2d e = P_c.head<2>() / P_c.z() - lm.observations[k].xy;
        const Eigen::Vector2d& v_i = lm.anchor().velocity;
        const Eigen::Vector2d& v_j = lm.observations[k].velocity;
        if (test.bearing.grows(v_i, v_j)) {
          sum += test.bearing.sigma * (test.bearing.sqrtInformation(v_i, v_j) * e).norm();
        } else {
          sum += e.norm();
        }
        errors_px.push_back(f * std::abs(e.x()));
        errors_px.push_back(f * std::abs(e.y()));
        if (with_speed) {
          appendSpeedComponents(f * e, f * v_i, f * v_j, &components);
        }
      }
      ++n;
    }
    if (n > 0 && sum / n > max_err) {
      bad.push_back(id);
      if (kept != nullptr && lm.state == LambdaState::fixed) ++kept->rejected_fixed;
    } else if (kept != nullptr && lm.observations.size() >= 2) {
      kept->abs_errors_px.insert(kept->abs_errors_px.end(), errors_px.begin(), errors_px.end());
      kept->speed_components.insert(kept->speed_components.end(), components.begin(), components.end());
      if (lm.state == LambdaState::free) ++kept->free_lambdas;
      if (n > 0) ++kept->multi_view_inliers;
    }
  }
  if (kept != nullptr) kept->rejected = static_cast<int>(bad.size());
  for (uint64_t id : bad) window.landmarks().erase(id);
}

/// The image noise the window's tracks show: the robust spread (1.4826 · median |e|) of the
/// reprojection errors at the solution (those of the landmarks rejectOutliers kept), per axis,
/// corrected for the degrees of freedom the solution absorbed (free inverse depths, poses),
/// smoothed over keyframes. With `adapt`, the σ_τ in force follows it upwards from the
/// configured one. With `adapt_kappa`, the errors are fitted by σ and a growth κ along the
/// sights' motion instead (fitSpeedNoise), and the κ in force follows the measured one upwards
/// from the configured κ.
class TrackNoiseEstimator {
 public:
  TrackNoiseEstimator(double configured_sigma_px, double focal_length_px, bool adapt, double configured_kappa_s = 0.0,
                      bool adapt_kappa = false)
      : configured_px_(configured_sigma_px),
        focal_px_(focal_length_px),
        adapt_(adapt),
        configured_kappa_s_(configured_kappa_s),
        adapt_kappa_(adapt_kappa),
        kappa_s_(configured_kappa_s) {
    setInForce(configured_px_);
  }

  /// Whether update() reads KeptReprojections::speed_components (set collect_speed_components).
  bool measuresKappa() const { return adapt_kappa_; }

  /// Reads the errors of one keyframe's solve of a window of `window_size` keyframes
  /// (reorders kept.abs_errors_px). Too few errors for the degrees of freedom: no update.
  void update(KeptReprojections& kept, size_t window_size) {
    std::vector<double>& errors = kept.abs_errors_px;
    const double n = static_cast<double>(errors.size());
    const double absorbed = kept.free_lambdas + 6.0 * (static_cast<double>(window_size) - 1.0);
    if (errors.size() < kMinErrors || absorbed >= 0.5 * n) return;
    if (adapt_kappa_) {
      double sigma = 0.0, kappa = 0.0;
      if (!fitSpeedNoise(kept.speed_components, n / (n - absorbed), kMaxKappaS, &sigma, &kappa)) return;
      const bool first = measured_px_ == 0.0;
      measured_px_ = first ? sigma : measured_px_ + kSmoothing * (sigma - measured_px_);
      measured_kappa_s_ = first ? kappa : measured_kappa_s_ + kSmoothing * (kappa - measured_kappa_s_);
      kappa_s_ = std::max(configured_kappa_s_, measured_kappa_s_);
      setInForce(adapt_ && measured_px_ > configured_px_ ? measured_px_ : configured_px_);
      return;
    }
    auto mid = errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2);
    std::nth_element(errors.begin(), mid, errors.end());
    const double measured = 1.4826 * *mid * std::sqrt(n / (n - absorbed));
    measured_px_ = measured_px_ > 0.0 ? measured_px_ + kSmoothing * (measured - measured_px_) : measured;
    setInForce(adapt_ && measured_px_ > configured_px_ ? measured_px_ : configured_px_);
  }

  double measuredPx() const { return measured_px_; }         ///< 0 before the first update
  double measuredKappaS() const { return measured_kappa_s_; }  ///< with adapt_kappa; 0 before
  /// The σ the κ model adds to: the measured one with adapt_kappa (normalized), else σ_τ in force.
  double modelSigmaNormalized() const {
    return adapt_kappa_ && measured_px_ > 0.0 ? measured_px_ / focal_px_ : sigma_normalized_;
  }
  double kappaS() const { return kappa_s_; }                  ///< κ in force, seconds
  double sigmaPx() const { return sigma_px_; }                ///< σ_τ in force, pixels
  double sigmaNormalized() const { return sigma_normalized_; }  ///< the same over the focal length

 private:
  /// Fewer errors than this give no stable median.
  static constexpr size_t kMinErrors = 100;
  /// Weight of a keyframe's measurement in the running value (about five keyframes' memory).
  static constexpr double kSmoothing = 0.2;
  /// A κ this large (30 ms of image motion at every speed) is no tracker's: the fit's ceiling.
  static constexpr double kMaxKappaS = 0.03;

  void setInForce(double px) {
    sigma_px_ = px;
    sigma_normalized_ = px / focal_px_;
  }

  double configured_px_;
  double focal_px_;
  bool adapt_;
  double configured_kappa_s_;
  bool adapt_kappa_;
  double kappa_s_;
  double measured_kappa_s_ = 0.0;
  double measured_px_ = 0.0;
  double sigma_px_ = 1.0;
  double sigma_normalized_ = 0.0;
};

}  // namespace rgbdvio
