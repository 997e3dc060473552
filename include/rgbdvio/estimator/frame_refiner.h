// Motion-only refinement of a frame that is not a keyframe: its state, predicted by the IMU
// from the newest keyframe, is refined against the window's landmarks (held fixed, as are
// the keyframes and the calibration) and the IMU factor. A few iterations: the frame's pose
// is output, never fed back into the window. Needs Ceres.
#pragma once

#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/window_problem.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/preintegration.h>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <memory>

namespace rgbdvio {

struct FrameRefinementLimits {
  /// Gauss-Newton steps: the prediction is a few millimetres off, and the output of a
  /// non-keyframe is not worth a keyframe's solve.
  int max_iterations = 4;
  /// A refined position further than this from the prediction is a failed solve: the
  /// prediction stands.
  double max_correction_m = 0.5;
};

/// `predicted` refined with `features` (the frame's, placed with the t_d in force) and
/// `preint` (newest keyframe → the frame); `num_used` gets the landmarks used. Fewer than
/// min_tracked_landmarks: the prediction.
inline NavState refineFrame(SlidingWindow& window, const FrameFeatures& features, const NavState& predicted,
                            const std::shared_ptr<Preintegration>& preint, const WindowResiduals& residuals,
                            CalibrationBlocks& calibration, ceres::Manifold* pose_manifold,
                            const EstimatorOptions& o, int* num_used, const FrameRefinementLimits& limits = {}) {
  Keyframe& last = window.back();
  double pose[kPoseSize];
  double sb[kSpeedBiasSize];
  packState(predicted, pose, sb);
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::CauchyLoss loss(o.robust_loss_scale);
  problem.AddParameterBlock(pose, kPoseSize, pose_manifold);
  problem.AddParameterBlock(sb, kSpeedBiasSize);
  problem.AddParameterBlock(last.pose, kPoseSize, pose_manifold);
  problem.AddParameterBlock(last.speed_bias, kSpeedBiasSize);
  problem.SetParameterBlockConstant(last.pose);
  problem.SetParameterBlockConstant(last.speed_bias);
  problem.AddResidualBlock(new ImuFactor(preint, gravityVector(o.g_norm)), nullptr, last.pose, last.speed_bias, pose,
                           sb);
  residuals.addCalibrationBlocks(problem, pose_manifold, CalibrationEstimates{}, Transform());
  int used = 0;
  for (const TrackedFeature& f : features.features) {
    Landmark* lm = window.landmarks().find(f.id);
    if (lm == nullptr || lm->state == LambdaState::unknown) continue;
    const Keyframe* anchor = window.keyframeById(lm->anchorKeyframe());
    if (anchor == nullptr) continue;
    // This frame's state was placed with the current t_d.
    const AnchoredObservation ao =
        WindowResiduals::anchoredObservation(*lm, *anchor, calibration.td[0], f.xy, f.velocity_xy_s);
    double* pose_i = const_cast<double*>(anchor->pose);
    problem.AddParameterBlock(pose_i, kPoseSize, pose_manifold);
    problem.SetParameterBlockConstant(pose_i);
    problem.AddParameterBlock(&lm->inverse_depth, 1);
    problem.SetParameterBlockConstant(&lm->inverse_depth);
    const bool depth_in_range = f.depth_m >= o.min_depth_m && f.depth_m <= o.max_depth_m;
    residuals.addObservation(ao, depth_in_range ? f.depth_m : 0.0, f.depth_gradient_xy, &loss, pose_i, pose,
                             &lm->inverse_depth, addTo(problem));
    ++used;
  }
  *num_used = used;
  if (used < o.min_tracked_landmarks) return predicted;
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = limits.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  NavState out = unpackState(pose, sb, predicted.t_ns);
  if (!out.p_w_b.allFinite() || (out.p_w_b - predicted.p_w_b).norm() > limits.max_correction_m) return predicted;
  return out;
}

}  // namespace rgbdvio
