// The pieces every optimization problem over the window is built from, shared by the window
// solve, the marginalization of the oldest keyframe and the motion-only refinement of a
// frame: the calibration blocks (t_d, T_b_c, depth scale) and each landmark's factors (the
// depth prior dr_k, reprojections, depth edges dr_kj). Residuals go through an `add(cost,
// loss, blocks)` callable, so the same code feeds a ceres::Problem or a Marginalizer.
// Needs Ceres: include it only where a problem is built.
#pragma once

#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/factors/bearing_noise.h>
#include <rgbdvio/factors/bias_prior.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/factors/marginalization.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/pose_prior.h>
#include <rgbdvio/factors/scalar_prior.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/factors/vision_factors.h>
#include <rgbdvio/geometry/transform.h>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <memory>
#include <vector>

namespace rgbdvio {

/// The parameter blocks of the rig's calibration, each at a fixed address for the
/// estimator's life: the camera-IMU time offset t_d (s), the extrinsic T_b_c (pose layout)
/// and the depth camera's scale s (a reading is s times the true depth).
struct CalibrationBlocks {
  double td[1] = {0.0};
  double extrinsic[kPoseSize] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0};
  double depth_scale[1] = {1.0};

  /// extrinsic ← T_b_c, coefficient for coefficient (no renormalization).
  void setExtrinsic(const Transform& T_b_c) {
    Eigen::Map<Eigen::Vector3d>{extrinsic} = T_b_c.translation();
    Eigen::Map<Eigen::Quaterniond>{extrinsic + 3} = T_b_c.rotation();
  }
  Transform extrinsicTransform() const {
    return Transform(Eigen::Quaterniond(poseRotation(extrinsic)), Eigen::Vector3d(posePosition(extrinsic)));
  }
};

/// Which calibration blocks a problem estimates; the others are constant in it.
struct CalibrationEstimates {
  bool td = false;           ///< with its prior about td_s where td_sigma_s > 0 (ScalarPrior)
  bool extrinsic = false;    ///< with the calibration's prior (PosePrior)
  bool depth_scale = false;  ///< with its prior about 1 (ScalarPrior)
  /// The extrinsic's rotation only, on RotationOnlyPoseManifold (the translation stays the
  /// calibration's), with the same prior. Ignored with `extrinsic`.
  bool extrinsic_rotation = false;

  /// What the window solve estimates under `o` (estimate_td, estimate_extrinsic,
  /// estimate_extrinsic_rotation, the depth scale where the mode reads it).
  static CalibrationEstimates ofWindow(const EstimatorOptions& o) {
    CalibrationEstimates e;
    e.td = o.estimate_td;
    e.extrinsic = o.estimate_extrinsic;
    e.extrinsic_rotation = o.estimate_extrinsic_rotation;
    e.depth_scale = o.depthScaleEstimated();
    return e;
  }
};

class WindowResiduals {
 public:
  WindowResiduals(const EstimatorOptions& options, CalibrationBlocks& calibration)
      : o_(options), calibration_(calibration) {}

  /// The σ_τ of the factors built from here on, over the focal length.
  void setSigmaNormalized(double sigma) { sigma_normalized_ = sigma; }
  double sigmaNormalized() const { return sigma_normalized_; }
  /// κ of the factors built from here on (BearingNoise), seconds, over the model's own σ
  /// (normalized; σ_τ in force when not given); 0: σ_τ alone.
  void setSigmaPerSpeed(double kappa_s, double model_sigma_normalized = 0.0) {
    kappa_s_ = kappa_s;
    model_sigma_normalized_ = model_sigma_normalized;
  }
  /// The bearing noise in force.
  BearingNoise bearingNoise() const {
    return {sigma_normalized_, model_sigma_normalized_ > 0.0 ? model_sigma_normalized_ : sigma_normalized_, kappa_s_};
  }

  /// Observations with depth in non-anchor keyframes get depth edges dr_kj.
  bool useDepthEdges() const { return o_.use_depth_edges && o_.modeReadsEveryDepth(); }

  /// Adds the three calibration blocks to `problem`, in the order t_d, T_b_c, s, each
  /// estimated (with its prior, kept in every solve and never marginalized: what a
  /// marginalization prior carries of them is only what the marginalized measurements said)
  /// or constant.
  void addCalibrationBlocks(ceres::Problem& problem, ceres::Manifold* pose_manifold, const CalibrationEstimates& e,
                            const Transform& T_b_c_calibration) const {
    problem.AddParameterBlock(calibration_.td, 1);
    if (!e.td) {
      problem.SetParameterBlockConstant(calibration_.td);
    } else if (o_.td_sigma_s > 0.0) {
      problem.AddResidualBlock(new ScalarPrior(o_.td_s, o_.td_sigma_s), nullptr, calibration_.td);
    }
    const bool rotation_only = e.extrinsic_rotation && !e.extrinsic;
    problem.AddParameterBlock(calibration_.extrinsic, kPoseSize,
                              rotation_only ? static_cast<ceres::Manifold*>(&rotation_manifold_) : pose_manifold);
    if (e.extrinsic || rotation_only) {
      // Rotation only: the prior's translation rows stay at their value, which the manifold
      // cannot move.
      problem.AddResidualBlock(
          new PosePrior(T_b_c_calibration, o_.extrinsic_sigma_m, o_.extrinsic_sigma_deg * M_PI / 180.0), nullptr,
          calibration_.extrinsic);
    } else {
      problem.SetParameterBlockConstant(calibration_.extrinsic);
    }
    problem.AddParameterBlock(calibration_.depth_scale, 1);
    if (e.depth_scale) {
      problem.AddResidualBlock(new ScalarPrior(1.0, o_.depth_scale_sigma), nullptr, calibration_.depth_scale);
    } else {
      problem.SetParameterBlockConstant(calibration_.depth_scale);
    }
  }

  /// An observation of `lm` at xy_j (velocity_j) by a state placed with t_d td_reference_j_s.
  static AnchoredObservation anchoredObservation(const Landmark& lm, const Keyframe& anchor, double td_reference_j_s,
                                                 const Eigen::Vector2d& xy_j, const Eigen::Vector2d& velocity_j) {
    AnchoredObservation ao;
    ao.xy_i = lm.anchor().xy;
    ao.velocity_i = lm.anchor().velocity;
    ao.xy_j = xy_j;
    ao.velocity_j = velocity_j;
    ao.td_reference_i_s = anchor.td_reference_s;
    ao.td_reference_j_s = td_reference_j_s;
    return ao;
  }

  /// One observation's factor between the anchor's pose and pose_j: a depth edge when
  /// `depth_m` is given (> 0) and depth edges are used, else a reprojection, under `loss`.
  /// `depth_gradient`: the depth image's slope at the reading (LandmarkObservation).
  template <typename Add>
  void addObservation(const AnchoredObservation& ao, double depth_m, const Eigen::Vector2d& depth_gradient,
                      ceres::LossFunction* loss, double* pose_i, double* pose_j, double* lambda, Add&& add) const {
    if (useDepthEdges() && depth_m > 0.0) {
      addDepthEdge(ao, depth_m, slopeSigma(depth_gradient, ao.velocity_j), loss,
                   {pose_i, pose_j, lambda, calibration_.td, calibration_.extrinsic}, add);
    } else {
      add(withBearingNoise(ao, [&](const auto& noise) -> ceres::CostFunction* {
            return new ReprojectionFactor(ao, noise);
          }),
          loss, {pose_i, pose_j, lambda, calibration_.td, calibration_.extrinsic});
    }
  }

  /// The σ_z (m) a depth reading owes to the track's error on the depth image's slope, with
  /// depth_noise_from_slope (else 0): √(∇Zᵀ Σ ∇Z), Σ = σ_τ² I + κ² u̇ u̇ᵀ of the sight (normalized).
  double slopeSigma(const Eigen::Vector2d& depth_gradient, const Eigen::Vector2d& velocity) const {
    if (!o_.depth_noise_from_slope) return 0.0;
    const BearingNoise noise = bearingNoise();
    const double along = noise.kappa_s * depth_gradient.dot(velocity);
    return std::sqrt(noise.sigma * noise.sigma * depth_gradient.squaredNorm() + along * along);
  }

  /// Every factor of a landmark with an estimate: its depth prior, its assumed depth's prior,
  /// then one per non-anchor observation in the window.
  template <typename Add>
  void addLandmark(const SlidingWindow& window, const Landmark& lm, ceres::LossFunction* loss, Add&& add) const {
    const Keyframe* anchor = window.keyframeById(lm.anchorKeyframe());
    if (anchor == nullptr) return;
    double* lambda = const_cast<double*>(&lm.inverse_depth);
    if (lm.has_depth_prior) {
      const LandmarkObservation& a = lm.anchor();
      add(new InverseDepthPrior(a.depth_m, o_.depth_noise.sigmaInverseDepth(
                                               a.depth_m, slopeSigma(a.depth_gradient, a.velocity))),
          nullptr, {lambda, calibration_.depth_scale});
    }
    if (lm.assumed_inverse_depth > 0.0) {
      add(new ScalarPrior(lm.assumed_inverse_depth, o_.assumed_inverse_depth_sigma * lm.assumed_inverse_depth), nullptr,
          {lambda});
    }
    double* pose_i = const_cast<double*>(anchor->pose);
    for (size_t k = 1; k < lm.observations.size(); ++k) {
      const LandmarkObservation& o = lm.observations[k];
      const Keyframe* kf = window.keyframeById(o.keyframe_id);
      if (kf == nullptr) continue;
      const AnchoredObservation ao = anchoredObservation(lm, *anchor, kf->td_reference_s, o.xy, o.velocity);
      addObservation(ao, o.depth_m, o.depth_gradient, loss, pose_i, const_cast<double*>(kf->pose), lambda, add);
    }
  }

  /// make(noise) with the noise of one observation's bearing rows: σ_τ (a double, normalized),
  /// or where the model grows beyond it along the motion of the sights the Σ^(-1/2) of
  /// BearingNoise.
  template <typename Make>
  ceres::CostFunction* withBearingNoise(const AnchoredObservation& ao, Make&& make) const {
    const BearingNoise noise = bearingNoise();
    if (!noise.grows(ao.velocity_i, ao.velocity_j)) return make(sigma_normalized_);
    return make(noise.sqrtInformation(ao.velocity_i, ao.velocity_j));
  }

 private:
  /// dr_kj for an observation with depth, handed to add(cost, loss): the paper's one 3-d factor
  /// under `loss`, or (option split_depth_edges) the factor that puts its bearing rows under the
  /// visual Cauchy and its depth row under its own (depth_edge_loss_scale), with no loss outside.
  /// `slope_sigma_m`: the reading's σ_z beyond the depth noise model (slopeSigma). `blocks`:
  /// pose_i, pose_j, λ, t_d, T_b_c; add(cost, loss, blocks) gets them with the depth scale
  /// appended where the factor reads it.
  template <typename Add>
  void addDepthEdge(const AnchoredObservation& ao, double depth_m, double slope_sigma_m, ceres::LossFunction* loss,
                    std::vector<double*> blocks, Add&& add) const {
    if (!o_.split_depth_edges) {
      add(withBearingNoise(ao, [&](const auto& noise) -> ceres::CostFunction* {
            return new DepthEdgeFactor(ao, depth_m, noise, o_.depth_noise, slope_sigma_m);
          }),
          loss, blocks);
      return;
    }
    blocks.push_back(calibration_.depth_scale);
    add(withBearingNoise(ao, [&](const auto& noise) -> ceres::CostFunction* {
          return new RobustDepthEdgeFactor(ao, depth_m, noise, o_.depth_noise, o_.robust_loss_scale,
                                           o_.depth_edge_loss_scale, slope_sigma_m);
        }),
        nullptr, blocks);
  }

  const EstimatorOptions& o_;
  CalibrationBlocks& calibration_;
  double sigma_normalized_ = 0.0;
  double kappa_s_ = 0.0;
  double model_sigma_normalized_ = 0.0;
  /// The extrinsic's manifold when only its rotation is estimated (stateless; Ceres wants it
  /// mutable and does not own it).
  mutable RotationOnlyPoseManifold rotation_manifold_;
};

/// add(cost, loss, blocks) into a ceres::Problem, which takes the cost.
inline auto addTo(ceres::Problem& problem) {
  return [&problem](ceres::CostFunction* cost, ceres::LossFunction* loss, const std::vector<double*>& blocks) {
    problem.AddResidualBlock(cost, loss, blocks);
  };
}

// The window's problem in the order the estimator builds it (the order fixes Ceres' own
// elimination order, and with it the rounding): keyframe blocks, calibration blocks
// (WindowResiduals::addCalibrationBlocks), the gauge (WindowGauge), the prior, the IMU
// factors, the landmarks' factors.

/// Every keyframe's pose (on `pose_manifold`) and speed-and-biases block, oldest first.
inline void addKeyframeBlocks(ceres::Problem& problem, SlidingWindow& window, ceres::Manifold* pose_manifold) {
  for (size_t k = 0; k < window.size(); ++k) {
    problem.AddParameterBlock(window[k].pose, kPoseSize, pose_manifold);
    problem.AddParameterBlock(window[k].speed_bias, kSpeedBiasSize);
  }
}

/// The accelerometer-bias prior of a session's first keyframe (accel_bias_prior_sigma about
/// `accel_bias`) while no marginalization `prior` carries it yet; null otherwise, or without
/// `accel_bias`. The window solve puts it on the oldest keyframe, the first marginalization
/// into the prior it makes.
inline std::unique_ptr<AccelBiasPrior> firstAccelBiasPrior(const EstimatorOptions& o,
                                                           const std::shared_ptr<LinearizedPrior>& prior,
                                                           const Eigen::Vector3d* accel_bias) {
  if (prior || accel_bias == nullptr || !(o.accel_bias_prior_sigma > 0.0)) return nullptr;
  return std::make_unique<AccelBiasPrior>(*accel_bias, o.accel_bias_prior_sigma);
}

/// The marginalization prior, if any.
inline void addPriorFactor(ceres::Problem& problem, const std::shared_ptr<LinearizedPrior>& prior) {
  if (prior) problem.AddResidualBlock(new MarginalizationFactor(prior), nullptr, prior->blocks);
}

/// The IMU factor between consecutive keyframes (Keyframe::hasImuFactor), each
/// preintegration first relinearized at the earlier keyframe's biases where they moved by
/// more than repropagate_accel_bias / repropagate_gyro_bias.
inline void addImuFactors(ceres::Problem& problem, SlidingWindow& window, const EstimatorOptions& o) {
  const Eigen::Vector3d g = gravityVector(o.g_norm);
  for (size_t k = 1; k < window.size(); ++k) {
    Keyframe& a = window[k - 1];
    Keyframe& b = window[k];
    if (!b.hasImuFactor()) continue;
    const NavState sa = a.state();
    if ((sa.accel_bias - b.preint->linearizationAccelBias()).norm() > o.repropagate_accel_bias ||
        (sa.gyro_bias - b.preint->linearizationGyroBias()).norm() > o.repropagate_gyro_bias) {
      b.preint->repropagate(sa.accel_bias, sa.gyro_bias);
    }
    problem.AddResidualBlock(new ImuFactor(b.preint, g), nullptr, a.pose, a.speed_bias, b.pose, b.speed_bias);
  }
}

/// The settings of a window solve under `o`: dense Schur (the landmarks eliminated first), the
/// trust region (levenberg_marquardt or dogleg), at most `max_iterations` and
/// max_solver_time_s, num_threads, silent. No explicit elimination ordering: Ceres' own (stable
/// in insertion order) eliminates the landmarks just as well, while a ParameterBlockOrdering
/// sorts each group by address, which made the rounding, and through the outlier decisions the
/// trajectory, differ run to run.
inline ceres::Solver::Options windowSolverOptions(const EstimatorOptions& o, int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.trust_region_strategy_type = o.levenberg_marquardt ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  so.max_num_iterations = max_iterations;
  so.max_solver_time_in_seconds = o.max_solver_time_s;
  so.num_threads = o.num_threads;
  so.logging_type = ceres::SILENT;
  return so;
}

/// Every landmark with an estimate and two observations or more: its λ block (constant
/// when fixed) and its factors under `loss`.
inline void addLandmarkFactors(ceres::Problem& problem, SlidingWindow& window, const WindowResiduals& residuals,
                               ceres::LossFunction* loss) {
  for (auto& [id, lm] : window.landmarks().landmarks()) {
    if (lm.state == LambdaState::unknown || lm.observations.size() < 2) continue;
    problem.AddParameterBlock(&lm.inverse_depth, 1);
    residuals.addLandmark(window, lm, loss, addTo(problem));
    if (lm.state == LambdaState::fixed) problem.SetParameterBlockConstant(&lm.inverse_depth);
  }
}

}  // namespace rgbdvio
