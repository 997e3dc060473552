// A user's own sliding window, built from rgbdvio's public window classes without
// rgbdvio::Estimator: the library's front end, IMU intervals, landmarks, factors,
// initialization, gauge and marginalization, composed under a policy of the user's own:
//   - VINS-RGBD's depth use (every depth reading fixes its landmark's inverse depth);
//   - a short window of 6 keyframes;
//   - non-keyframes dead-reckoned with the IMU from the newest keyframe (no refinement).
// It runs on a sequence simulated in memory and prints the ATE against the simulator's
// ground truth; it exits 1 when the ATE is above the bound (its second argument).
//
//   custom_window [SECONDS=12] [MAX_ATE_M=0.05]
#include <rgbdvio/estimator/depth_policy.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/outlier_rejection.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/window_gauge.h>
#include <rgbdvio/estimator/window_initializer.h>
#include <rgbdvio/estimator/window_marginalizer.h>
#include <rgbdvio/estimator/window_problem.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/frontend/keyframe_selector.h>
#include <rgbdvio/imu/imu_interval_buffer.h>
#include <rgbdvio/sim/simulated_dataset.h>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

using namespace rgbdvio;

namespace {

/// The user's window: keyframes, landmarks and the calibration blocks, with the solve.
struct MyWindow {
  MyWindow(const SensorCalibration& cal, const EstimatorOptions& o)
      : options(o), T_b_c(cal.T_b_c), policy(o), residuals(options, calibration), gauge(options) {
    calibration.setExtrinsic(T_b_c);
    residuals.setSigmaNormalized(o.pixel_sigma_px / cal.camera.focalLength());
  }

  void solve(int iterations) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::CauchyLoss loss(options.robust_loss_scale);
    addKeyframeBlocks(problem, window, &manifold);
    residuals.addCalibrationBlocks(problem, &manifold, CalibrationEstimates{}, T_b_c);  // calibration fixed
    gauge.fixWithoutPrior(problem, window, prior != nullptr);
    addPriorFactor(problem, prior);
    addImuFactors(problem, window, options);
    addLandmarkFactors(problem, window, residuals, &loss);
    gauge.addSoftPrior(problem, window, prior != nullptr, false);
    ceres::Solver::Summary summary;
    ceres::Solve(windowSolverOptions(options, iterations), &problem, &summary);
    gauge.restoreAfterSolve(window, prior != nullptr, false, &stats);
  }

  /// The oldest keyframe into the prior, then out of the window.
  void marginalizeOldest() {
    bool on_map = false;
    prior = marginalizeOldestKeyframe(window, prior, residuals, calibration, options, &on_map);
    window.removeOldest(T_b_c, policy, 1.0);
  }

  EstimatorOptions options;
  Transform T_b_c;
  DepthPolicy policy;
  CalibrationBlocks calibration;
  WindowResiduals residuals;
  WindowGauge gauge;
  PoseManifold manifold;
  SlidingWindow window;
  std::shared_ptr<LinearizedPrior> prior;
  EstimatorStats stats;
};

}  // namespace

int main(int argc, char** argv) try {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 12.0;
  const double max_ate_m = argc > 2 ? std::stod(argv[2]) : 0.05;

  sim::SimConfig config;
  config.builtin = "handheld_loop";
  config.sequence.duration_s = seconds;
  sim::SimulatedDataset data(config);
  const SensorCalibration& cal = *data.calibration();

  EstimatorOptions o = EstimatorOptions::fromCalibration(cal);
  o.mode = EstimatorMode::fixed_depth;
  o.window_size = 6;
  o.validate();

  FeatureTracker tracker(cal.camera, o.trackerOptions());
  KeyframeSelector selector(cal.camera.focalLength(), o.keyframes);
  ImuIntervalOptions imu_options;
  imu_options.noise = o.imu_noise;
  ImuIntervalBuffer imu(imu_options);
  WindowInitializer initializer(cal.camera, o);
  MyWindow my(cal, o);
  const Eigen::Vector3d g = gravityVector(o.g_norm);

  bool initialized = false;
  int64_t first_frame_t_ns = -1;
  Trajectory estimate;
  SensorEvent event;
  while (data.next(&event)) {
    if (event.kind == SensorEvent::Kind::imu) {
      imu.push(event.imu);
      continue;
    }
    const int64_t t = event.frame.t_ns;  // td = 0: the simulated camera and IMU share a clock
    if (first_frame_t_ns < 0) first_frame_t_ns = t;
    const NavState bias_source = my.window.empty() ? NavState{} : my.window.back().state();
    const ImuInterval interval = imu.integrateUpTo(t, bias_source, !initialized);
    if (!interval) continue;  // before the first IMU sample
    FrameFeatures features = tracker.track(event.frame);
    const KeyframeDecision decision = selector.decide(features);

    if (!initialized) {
      if (!decision.is_keyframe || features.features.empty()) continue;
      my.window.addKeyframe(features, t, NavState{}, interval.preint, o.min_depth_m, o.max_depth_m);
      imu.closeInterval(t);
      if (static_cast<int>(my.window.size()) > o.window_size) my.window.dropOldest();
      std::string why;
      if (static_cast<int>(my.window.size()) >= o.init_min_keyframes &&
          initializer.initialize(my.window, my.T_b_c, my.policy, 1.0, &why)) {
        initialized = true;
        my.solve(2 * o.max_iterations);
        std::cout << "initialized after " << 1e-9 * static_cast<double>(t - first_frame_t_ns) << " s with "
                  << my.window.size() << " keyframes\n";
      }
      if (!initialized) continue;
    } else {
      const NavState predicted = interval.preint->predict(my.window.back().state(), g);
      if (decision.is_keyframe) {
        my.window.addKeyframe(features, t, predicted, interval.preint, o.min_depth_m, o.max_depth_m);
        imu.closeInterval(t);
        my.window.initializeLandmarks(my.policy, 1.0, my.T_b_c);
        my.solve(o.max_iterations);
        rejectOutliers(my.window, my.T_b_c, cal.camera.focalLength(), o.pixel_sigma_px);
        if (static_cast<int>(my.window.size()) > o.window_size) my.marginalizeOldest();
      } else {
        estimate.push_back({t, Transform(predicted.q_w_b, predicted.p_w_b)});
        continue;
      }
    }
    const NavState s = my.window.back().state();
    estimate.push_back({t, Transform(s.q_w_b, s.p_w_b)});
  }

  const EvaluationResult r = evaluateTrajectory(*data.groundTruth(), estimate);
  std::cout << "custom window: " << estimate.size() << " poses of " << data.frameCount() << " frames, ATE rmse "
            << r.ate.position_m.rmse << " m over " << r.ate.gt_length_m << " m (bound " << max_ate_m << " m)\n";
  return r.ate.position_m.rmse <= max_ate_m ? 0 : 1;
} catch (const std::exception& e) {
  std::cerr << "custom_window: " << e.what() << "\n";
  return 2;
}
