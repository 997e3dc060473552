// Marginalization of the oldest keyframe: the factors that touch it (the previous prior, its
// IMU factor to the next keyframe, the landmarks anchored in it and its map observations)
// are linearized and its blocks eliminated, leaving a prior on what stays in the window.
// The keyframe itself is then removed by SlidingWindow::removeOldest. Needs Ceres.
#pragma once

#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/window_gauge.h>
#include <rgbdvio/estimator/window_problem.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/factors/marginalization.h>
#include <rgbdvio/factors/vision_factors.h>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>

#include <memory>
#include <set>
#include <utility>
#include <vector>

namespace rgbdvio {

/// What becomes of each parameter block the marginalized factors touch.
enum class BlockKind {
  marginalized,  ///< eliminated: the prior no longer refers to it
  constant,      ///< held fixed: linearized around, not part of the prior
  kept,          ///< stays in the window: the prior is on it
};

/// The blocks of one marginalization by kind; every block not named is kept.
class MarginalizationBlocks {
 public:
  void mark(const double* block, BlockKind kind) {
    if (kind == BlockKind::marginalized) marginalized_.insert(block);
    if (kind == BlockKind::constant) constant_.insert(block);
  }
  const std::set<const double*>& marginalized() const { return marginalized_; }
  const std::set<const double*>& constant() const { return constant_; }

 private:
  std::set<const double*> marginalized_;
  std::set<const double*> constant_;
};

/// The prior after marginalizing `window`'s oldest keyframe (two keyframes at least) out of
/// `prior` (null: none yet) and its factors; `anchored_to_map` becomes true when map
/// observations went into it. Null when nothing touched the oldest keyframe.
/// `accel_bias_prior` (with accel_bias_prior_sigma, and no `prior` yet): the value the session's
/// first keyframe's accelerometer bias is held near, which the new prior then carries.
inline std::shared_ptr<LinearizedPrior> marginalizeOldestKeyframe(const SlidingWindow& window,
                                                                  const std::shared_ptr<LinearizedPrior>& prior,
                                                                  const WindowResiduals& residuals,
                                                                  CalibrationBlocks& calibration,
                                                                  const EstimatorOptions& o, bool* anchored_to_map,
                                                                  const Eigen::Vector3d* accel_bias_prior = nullptr) {
  const Keyframe& k0 = window.front();
  const Keyframe& k1 = window[1];
  double* k0_pose = const_cast<double*>(k0.pose);
  double* k0_speed_bias = const_cast<double*>(k0.speed_bias);
  Marginalizer marginalizer;
  // The Marginalizer reads its factors until marginalize() returns: they live here until then.
  std::vector<std::unique_ptr<ceres::CostFunction>> keep;
  ceres::CauchyLoss loss(o.robust_loss_scale);
  MarginalizationBlocks blocks;
  blocks.mark(k0.pose, BlockKind::marginalized);
  blocks.mark(k0.speed_bias, BlockKind::marginalized);
  if (!o.estimate_td) blocks.mark(calibration.td, BlockKind::constant);
  if (!o.extrinsicEstimated()) blocks.mark(calibration.extrinsic, BlockKind::constant);
  if (!o.depthScaleEstimated()) blocks.mark(calibration.depth_scale, BlockKind::constant);
  if (prior) {
    keep.emplace_back(new MarginalizationFactor(prior));
    marginalizer.addResidualBlock(keep.back().get(), nullptr, prior->blocks);
  }
  if (auto bias_prior = firstAccelBiasPrior(o, prior, accel_bias_prior)) {
    keep.emplace_back(std::move(bias_prior));
    marginalizer.addResidualBlock(keep.back().get(), nullptr, {k0_speed_bias});
  }
  if (k1.hasImuFactor()) {
    keep.emplace_back(new ImuFactor(k1.preint, gravityVector(o.g_norm)));
    marginalizer.addResidualBlock(keep.back().get(), nullptr,
                                  {k0_pose, k0_speed_bias, const_cast<double*>(k1.pose),
                                   const_cast<double*>(k1.speed_bias)});
  }
  const auto add = [&](ceres::CostFunction* cost, ceres::LossFunction* l, const std::vector<double*>& b) {
    keep.emplace_back(cost);
    marginalizer.addResidualBlock(cost, l, b);
  };
  for (const auto& [id, lm] : window.landmarks().landmarks()) {
    if (lm.state == LambdaState::unknown || lm.anchorKeyframe() != k0.id || lm.observations.size() < 2) continue;
    // A landmark that stays usable after re-anchoring (two observations or more left) brings
    // its later observations back into the window; in the prior as well, they count twice.
    if (!o.marginalize_continuing_landmarks && lm.observations.size() >= 3) continue;
    residuals.addLandmark(window, lm, &loss, add);
    blocks.mark(&lm.inverse_depth, lm.state == LambdaState::fixed ? BlockKind::constant : BlockKind::marginalized);
  }
  for (const Keyframe::MapObservation& m : k0.map_observations) {
    keep.emplace_back(new MapPointFactor(m.p_w, m.xy, residuals.sigmaNormalized()));
    marginalizer.addResidualBlock(keep.back().get(), &loss, {k0_pose, calibration.extrinsic});
    *anchored_to_map = true;
  }
  std::shared_ptr<LinearizedPrior> out = marginalizer.marginalize(blocks.marginalized(), blocks.constant());
  if (out && !*anchored_to_map && o.project_prior_gauge) WindowGauge::projectGaugeOutOfPrior(*out, window);
  return out;
}

}  // namespace rgbdvio
