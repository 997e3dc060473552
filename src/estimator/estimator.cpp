// The estimator: an orchestrator over the window's parts (docs/architecture.md). Each frame
// goes IMU interval → front end → initialization or tracking; a keyframe is solved with its
// window, checked, and the oldest keyframe marginalized.
#include <rgbdvio/estimator/estimator.h>

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/depth_policy.h>
#include <rgbdvio/estimator/frame_refiner.h>
#include <rgbdvio/estimator/health_monitor.h>
#include <rgbdvio/estimator/keyframe.h>
#include <rgbdvio/estimator/map_reuse.h>
#include <rgbdvio/estimator/outlier_rejection.h>
#include <rgbdvio/estimator/session_frame.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/window_gauge.h>
#include <rgbdvio/estimator/window_initializer.h>
#include <rgbdvio/estimator/window_marginalizer.h>
#include <rgbdvio/estimator/window_problem.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/factors/marginalization.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/vision_factors.h>
#include <rgbdvio/frontend/keyframe_selector.h>
#include <rgbdvio/frontend/rolling_shutter.h>
#include <rgbdvio/imu/imu_interval_buffer.h>
#include <rgbdvio/imu/propagation.h>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

namespace rgbdvio {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

ImuIntervalOptions imuIntervalOptions(const EstimatorOptions& o) {
  ImuIntervalOptions io;
  io.noise = o.imu_noise;
  io.max_gap_s = o.imu_max_gap_s;
  io.gap_step_s = o.imu_gap_step_s;
  io.gap_accel_std = o.imu_gap_accel_std;
  io.gap_gyro_std = o.imu_gap_gyro_std;
  return io;
}

/// Tracking status of a frame with a pose: depth makes it `ok`, five readings at least.
constexpr int kMinDepthReadingsForOk = 5;
/// A sample is checked for NaN and order only: gaps are the IMU intervals' to measure
/// (imu_max_gap_s), so the check's own gap limit is out of reach.
constexpr double kNoSampleGapLimit_s = 1e9;
/// The first visual-inertial solve gets this many times max_iterations: it starts from the
/// initializer's linear estimate, further from the optimum than a predicted keyframe.
constexpr int kFirstSolveIterationFactor = 2;

}  // namespace

class Estimator::Impl {
 public:
  Impl(const PinholeCamera& camera, const Transform& T_b_c, const EstimatorOptions& options)
      : options_(options),
        camera_(camera),
        T_b_c_calibration_(T_b_c),
        T_b_c_(T_b_c),
        tracker_(camera, options.trackerOptions()),
        selector_(camera.focalLength(), options.keyframes),
        depth_policy_(options_),
        imu_(imuIntervalOptions(options_)),
        residuals_(options_, calibration_),
        gauge_(options_),
        noise_(options_.pixel_sigma_px, camera.focalLength(), options_.adapt_pixel_sigma,
               options_.pixel_sigma_per_speed_s, options_.adapt_pixel_sigma_per_speed),
        health_(options_),
        map_reuse_(camera, options_.map, options_.min_depth_m, options_.max_depth_m),
        initializer_(camera, options_) {
    options_.validate();
    calibration_.td[0] = options_.td_s;
    calibration_.setExtrinsic(T_b_c_);
    residuals_.setSigmaNormalized(noise_.sigmaNormalized());
    residuals_.setSigmaPerSpeed(noise_.kappaS());
  }

  std::optional<NavState> addImu(const ImuSample& s);
  EstimatorResult addFrame(const RgbdFrame& frame);
  void reset(const std::string& why);
  std::vector<LandmarkEstimate> windowLandmarks() const {
    if (!initialized_) return {};
    return window_.landmarkEstimates(T_b_c_, session_.worldFromSession());
  }

  EstimatorStats stats_;
  EstimatorOptions options_;
  Estimator::FeatureHook feature_hook_;  ///< setFeatureHook's, or empty

 private:
  /// The front end's answer for one frame.
  struct TrackedFrame {
    FrameFeatures features;
    bool image_ok = false;
    KeyframeDecision decision;
  };
  TrackedFrame trackFrame(const RgbdFrame& frame, int64_t t_state, const ImuInterval& imu, EstimatorResult* result);
  /// Before initialization: a static start, else the keyframes the visual-inertial
  /// initialization needs, and its attempt.
  void initializeSession(const TrackedFrame& tracked, int64_t t_state, const ImuInterval& imu,
                         EstimatorResult* result);
  bool startStatic(const FrameFeatures& features, int64_t t_state, const std::shared_ptr<Preintegration>& preint,
                   std::string* why);
  /// Once initialized; returns false when the frame ended in a reset (`result` is then final).
  bool track(const TrackedFrame& tracked, int64_t t_state, const ImuInterval& imu, Clock::time_point t0,
             EstimatorResult* result);
  void solveKeyframe(const FrameFeatures& features, int64_t t_state, const NavState& predicted,
                     const std::shared_ptr<Preintegration>& preint, EstimatorResult* result, std::string* failure);
  /// Starts the next keyframe interval at the keyframe time.
  void closeKeyframeInterval(int64_t t_state) {
    imu_.closeInterval(t_state);
    dq_kf_prev_frame_.setIdentity();
  }
  void addKeyframe(const FrameFeatures& features, int64_t t_state, const NavState& state,
                   std::shared_ptr<Preintegration> preint) {
    Keyframe& kf = window_.addKeyframe(features, t_state, state, std::move(preint), options_.min_depth_m,
                                       options_.max_depth_m);
    if (!initialized_ && session_.reinitializing()) kf.dead_reckoned = session_.deadReckoned();
    ++stats_.keyframes;
  }
  void initializeLandmarks() {
    window_.initializeLandmarks(depth_policy_, calibration_.depth_scale[0], T_b_c_, assumedDepthOf(options_));
  }
  void optimizeWindow(int max_iterations, EstimatorTiming* timing);
  void marginalizeOldest();
  bool windowOverfull() const {
    return window_.overfull(options_.window_size, options_.window_min_span_s, options_.window_max_size);
  }
  /// A new session has its first pose at `t_state`.
  void beginSession(int64_t t_state) {
    initialized_ = true;
    accel_bias_prior_ = window_.front().state().accel_bias;
    keyframes_in_session_ = 0;
    health_.startSession(t_state);
    if (stats_.first_pose_t_ns < 0) stats_.first_pose_t_ns = t_state;
  }
  /// Resets, and finishes `result` as the `lost` frame that continues from the last pose.
  EstimatorResult resetAndReport(const std::string& why, Clock::time_point t0, EstimatorResult* result);

  PinholeCamera camera_;
  Transform T_b_c_calibration_;  ///< as given; the prior of online calibration (estimate_extrinsic)
  Transform T_b_c_;              ///< in force: the calibration, or its online estimate
  /// t_d, T_b_c_ (pose layout; constant unless extrinsicEstimated()) and the depth scale as the
  /// optimizer's parameter blocks.
  CalibrationBlocks calibration_;
  FeatureTracker tracker_;
  KeyframeSelector selector_;
  PoseManifold pose_manifold_;
  DepthPolicy depth_policy_;
  ImuIntervalBuffer imu_;
  SlidingWindow window_;
  WindowResiduals residuals_;
  WindowGauge gauge_;
  TrackNoiseEstimator noise_;
  HealthMonitor health_;
  MapReuse map_reuse_;
  WindowInitializer initializer_;
  SessionFrame session_;
  std::shared_ptr<LinearizedPrior> prior_;
  /// The prior holds marginalized map observations: position and heading are observed, so
  /// the gauge is held softly, not reset after each solve.
  bool prior_anchored_to_map_ = false;
  /// The session's first accelerometer bias, which accel_bias_prior_sigma holds it near.
  Eigen::Vector3d accel_bias_prior_ = Eigen::Vector3d::Zero();

  std::optional<ImuSample> last_imu_;         ///< last accepted sample
  bool previous_frame_in_imu_gap_ = false;    ///< the last frame was placed across an IMU gap
  /// Gyro rotation from the last keyframe to the previous frame (the front end's prediction).
  Eigen::Quaterniond dq_kf_prev_frame_ = Eigen::Quaterniond::Identity();
  std::string pending_message_;
  bool initialized_ = false;
  int keyframes_in_session_ = 0;  ///< keyframes solved since the session's initialization
  int64_t last_frame_t_ns_ = -1;
  int64_t last_state_t_ns_ = -1;
  int64_t last_vision_t_ns_ = -1;

  NavState latest_;     ///< state at the last frame (session frame)
  NavState imu_state_;  ///< IMU-rate propagation from latest_
  bool has_latest_ = false;
};

// ---- IMU ----------------------------------------------------------------------------------

std::optional<NavState> Estimator::Impl::addImu(const ImuSample& s) {
  const ImuSampleStatus status = checkImuSample(s, last_imu_ ? &*last_imu_ : nullptr, kNoSampleGapLimit_s);
  if (status != ImuSampleStatus::ok) {
    ++stats_.imu_rejected;
    pending_message_ += describeImuProblem(status, s, last_imu_ ? &*last_imu_ : nullptr) + "; ";
    return std::nullopt;
  }
  if (imu_.lastIntegratedSample() && s.t_ns <= last_state_t_ns_) {
    // Before the last frame's state time (a positive t_d): that interval is integrated
    // already, with a held sample in place of this one.
    ++stats_.imu_late;
    last_imu_ = s;
    return std::nullopt;
  }
  imu_.push(s);
  if (!initialized_ && options_.static_start) initializer_.addImu(s);
  const ImuSample prev = last_imu_.value_or(s);
  last_imu_ = s;
  const Eigen::Vector3d g = gravityVector(options_.g_norm);
  // Re-initializing after a loss: dead-reckon the last output state (internal only).
  if (!initialized_) session_.propagate(prev, s, g, options_.imu_gap_step_s);
  if (!has_latest_ || !initialized_) return std::nullopt;
  // IMU-rate output: one mid-point step of the latest state with its biases.
  const double dt = midpointStepSeconds(prev, s, imu_state_);
  if (dt <= 0.0 || dt > options_.imu_gap_step_s) return std::nullopt;  // no straight line across a gap
  propagateMidpoint(prev, s, g, &imu_state_);
  return session_.toOutput(imu_state_);
}

// ---- frames -------------------------------------------------------------------------------

EstimatorResult Estimator::Impl::addFrame(const RgbdFrame& frame) {
  const auto t0 = Clock::now();
  EstimatorResult result;
  ++stats_.frames;
  const int64_t t_state = frame.t_ns + static_cast<int64_t>(std::llround(calibration_.td[0] * 1e9));
  result.t_ns = t_state;
  result.td_s = calibration_.td[0];
  result.depth_scale = calibration_.depth_scale[0];

  if (last_frame_t_ns_ >= 0 && frame.t_ns <= last_frame_t_ns_) {
    ++stats_.frames_rejected;
    result.status = initialized_ ? EstimatorStatus::imu_only : EstimatorStatus::initializing;
    result.message = "frame at t_ns=" + std::to_string(frame.t_ns) +
                     " is not after the previous frame (t_ns=" + std::to_string(last_frame_t_ns_) + "): skipped";
    result.has_pose = has_latest_;
    result.state = latest_;
    return result;
  }
  last_frame_t_ns_ = frame.t_ns;
  last_state_t_ns_ = t_state;

  const NavState bias_source = window_.empty() ? NavState{} : window_.back().state();
  const ImuInterval imu = imu_.integrateUpTo(t_state, bias_source, !initialized_);
  if (!imu) {
    // Once reset, the frames of the same gap only report it.
    if (initialized_ || !window_.empty()) {
      reset("IMU: " + imu.problem);
    } else {
      pending_message_ += "IMU: " + imu.problem + "; ";
    }
    result.status = stats_.resets > 0 ? EstimatorStatus::lost : EstimatorStatus::initializing;
    result.message = pending_message_;
    pending_message_.clear();
    return result;
  }

  const TrackedFrame tracked = trackFrame(frame, t_state, imu, &result);
  if (!initialized_) {
    initializeSession(tracked, t_state, imu, &result);
  } else if (!track(tracked, t_state, imu, t0, &result)) {
    return result;
  }

  if (result.has_pose) {
    result.state = session_.toOutput(latest_);
    result.state.t_ns = t_state;
  }
  for (const auto& [id, lm] : window_.landmarks().landmarks()) {
    result.num_landmarks += lm.state != LambdaState::unknown ? 1 : 0;
  }
  result.td_s = calibration_.td[0];
  result.depth_scale = calibration_.depth_scale[0];
  result.T_b_c = T_b_c_;
  result.message += pending_message_;
  pending_message_.clear();
  result.timing.total_ms = msSince(t0);
  return result;
}

Estimator::Impl::TrackedFrame Estimator::Impl::trackFrame(const RgbdFrame& frame, int64_t t_state,
                                                          const ImuInterval& imu, EstimatorResult* result) {
  // Gyro prediction of the camera rotation since the previous frame, and since the keyframe:
  // none in an IMU gap, where the held sample says nothing about the rotation, nor on the
  // first frame after one (the previous frame's rotation came from the held sample).
  const bool in_imu_gap = imu.gap_s > 0.0;
  const bool gyro_predicts = !in_imu_gap && !previous_frame_in_imu_gap_;
  previous_frame_in_imu_gap_ = in_imu_gap;
  const Eigen::Vector3d bg = window_.empty() ? Eigen::Vector3d::Zero() : window_.back().state().gyro_bias;
  const Eigen::Quaterniond dq_kf = imu.preint->correctedDeltaQ(bg);
  const Eigen::Matrix3d R_bc = T_b_c_.rotationMatrix();
  const Eigen::Matrix3d R_cprev_ccur =
      R_bc.transpose() * (dq_kf_prev_frame_.conjugate() * dq_kf).toRotationMatrix() * R_bc;
  const Eigen::Matrix3d R_ckf_ccur = R_bc.transpose() * dq_kf.toRotationMatrix() * R_bc;
  dq_kf_prev_frame_ = dq_kf;

  const auto tf = Clock::now();
  TrackedFrame out;
  FrameFeatures& features = out.features;
  features.t_ns = frame.t_ns;
  bool image_ok = !frame.image.empty() && frame.image.cols == camera_.width() && frame.image.rows == camera_.height();
  if (!frame.image.empty() && !image_ok) {
    ++stats_.frames_rejected;
    pending_message_ += "frame at t_ns=" + std::to_string(frame.t_ns) + " has the wrong size; ";
  }
  RgbdFrame tracked = frame;
  if (image_ok) {
    try {
      if (tracked.hasDepth() &&
          (tracked.depth.cols != tracked.image.cols || tracked.depth.rows != tracked.image.rows)) {
        tracked.depth = cv::Mat();
        pending_message_ += "depth of the wrong size ignored; ";
      }
      features = tracker_.track(tracked, gyro_predicts ? &R_cprev_ccur : nullptr);
    } catch (const Error& e) {
      ++stats_.frames_rejected;
      pending_message_ += std::string(e.what()) + "; ";
      image_ok = false;
    }
  }
  out.decision = selector_.decide(features, gyro_predicts ? &R_ckf_ccur : nullptr);
  // Only keyframes enter the window: with tracker.defer_template_refinement their tracks alone
  // are refined against their templates (the decision above saw the KLT pixels).
  if (image_ok && out.decision.is_keyframe) tracker_.refineTracks(tracked, &features);
  if (image_ok) compensateRollingShutter(&features, camera_.height(), options_.rolling_shutter_readout_s);
  if (image_ok && feature_hook_) feature_hook_(t_state, features);
  result->timing.frontend_ms = msSince(tf);
  result->num_features = static_cast<int>(features.features.size());
  result->num_features_with_depth = features.num_with_depth;
  out.image_ok = image_ok;
  return out;
}

// ---- initialization -----------------------------------------------------------------------

void Estimator::Impl::initializeSession(const TrackedFrame& tracked, int64_t t_state, const ImuInterval& imu,
                                        EstimatorResult* result) {
  const FrameFeatures& features = tracked.features;
  const bool static_start = options_.static_start && options_.mode != EstimatorMode::no_depth && tracked.image_ok;
  std::string static_why;
  if (static_start) initializer_.addTracks(t_state, features);
  if (static_start && features.num_with_depth >= options_.min_tracked_landmarks) {
    const auto ti = Clock::now();
    if (startStatic(features, t_state, imu.preint, &static_why)) {
      beginSession(t_state);
      initializer_.clearImu();
      initializer_.clearTracks();
      optimizeWindow(options_.max_iterations, &result->timing);
      session_.tie(window_.front());
      result->is_keyframe = true;
      result->message += "initialized from a static start; ";
      latest_ = window_.back().state();
      imu_state_ = latest_;
      has_latest_ = true;
      last_vision_t_ns_ = t_state;
      result->has_pose = true;
      result->status = EstimatorStatus::ok;
    }
    result->timing.init_ms += msSince(ti);
  }
  if (initialized_) return;
  if (!static_why.empty()) result->message += static_why + "; ";

  result->status = stats_.resets > 0 ? EstimatorStatus::lost : EstimatorStatus::initializing;
  if (tracked.image_ok && tracked.decision.is_keyframe && !features.features.empty()) {
    addKeyframe(features, t_state, NavState{}, imu.preint);
    closeKeyframeInterval(t_state);
    result->is_keyframe = true;
    // Not initialized yet: the oldest keyframe is simply dropped.
    if (static_cast<int>(window_.size()) > options_.window_size) window_.dropOldest();
    if (static_cast<int>(window_.size()) >= options_.init_min_keyframes) {
      const auto ti = Clock::now();
      std::string why;
      ++stats_.init_attempts;
      if (initializer_.initialize(window_, T_b_c_, depth_policy_, calibration_.depth_scale[0], &why)) {
        beginSession(t_state);
        initializer_.clearTracks();
        optimizeWindow(options_.max_iterations * kFirstSolveIterationFactor, &result->timing);
        rejectOutliers(window_, T_b_c_, camera_.focalLength(), noise_.sigmaPx());
        session_.tie(window_.front());
        result->message += "initialized with " + std::to_string(window_.size()) + " keyframes; ";
      } else {
        result->message += "not initialized: " + why + "; ";
      }
      result->timing.init_ms = msSince(ti);
    }
  }
  if (initialized_) {
    latest_ = window_.back().state();
    imu_state_ = latest_;
    has_latest_ = true;
    result->has_pose = true;
    result->status = features.num_with_depth > 0 ? EstimatorStatus::ok : EstimatorStatus::degraded_vio;
  }
}

// Static start (RGB-D only, WindowInitializer::staticStart): the window restarts with this
// frame as its one keyframe, its landmarks metric from their depth. No parallax needed.
bool Estimator::Impl::startStatic(const FrameFeatures& features, int64_t t_state,
                                  const std::shared_ptr<Preintegration>& preint, std::string* why) {
  const std::optional<NavState> x = initializer_.staticStart(features, t_state, T_b_c_, why);
  if (!x) return false;
  window_.clear();
  prior_.reset();
  prior_anchored_to_map_ = false;
  addKeyframe(features, t_state, *x, preint);
  closeKeyframeInterval(t_state);
  selector_.reset();
  selector_.decide(features, nullptr);  // this frame is the keyframe parallax is measured from
  initializeLandmarks();
  if (window_.countUsableLandmarks(features) < options_.min_tracked_landmarks) {
    *why = "static start: too few features with depth";
    window_.clear();
    return false;
  }
  return true;
}

// ---- tracking -----------------------------------------------------------------------------

bool Estimator::Impl::track(const TrackedFrame& tracked, int64_t t_state, const ImuInterval& imu,
                            Clock::time_point t0, EstimatorResult* result) {
  const FrameFeatures& features = tracked.features;
  const std::shared_ptr<Preintegration>& preint = imu.preint;
  const NavState predicted = preint->predict(window_.back().state(), gravityVector(options_.g_norm));
  const int usable = tracked.image_ok ? window_.countUsableLandmarks(features) : 0;
  const bool vision_ok = usable >= options_.min_tracked_landmarks ||
                         (tracked.image_ok && tracked.decision.is_keyframe &&
                          features.num_with_depth >= options_.min_tracked_landmarks);
  if (vision_ok) last_vision_t_ns_ = t_state;
  const bool in_imu_gap = imu.gap_s > 0.0;
  if (in_imu_gap && !vision_ok) {
    resetAndReport("IMU gap of " + std::to_string(imu.gap_s) + " s without usable vision", t0, result);
    return false;
  }
  if (in_imu_gap) {
    ++stats_.frames_in_imu_gap;
    result->message += "IMU gap of " + std::to_string(imu.gap_s) + " s bridged by vision; ";
  }
  if (!vision_ok) {
    result->status = EstimatorStatus::imu_only;
    latest_ = predicted;
    if (1e-9 * static_cast<double>(t_state - last_vision_t_ns_) > options_.max_imu_only_s) {
      resetAndReport("no usable vision for more than " + std::to_string(options_.max_imu_only_s) + " s", t0, result);
      return false;
    }
  } else if (tracked.decision.is_keyframe) {
    std::string failure;
    solveKeyframe(features, t_state, predicted, preint, result, &failure);
    if (!failure.empty()) {
      latest_ = window_.back().state();
      resetAndReport(failure, t0, result);
      return false;
    }
    latest_ = window_.back().state();
  } else {
    const auto tr = Clock::now();
    int used = 0;
    latest_ = options_.refine_non_keyframes ? refineFrame(window_, features, predicted, preint, residuals_,
                                                          calibration_, &pose_manifold_, options_, &used)
                                            : predicted;
    result->timing.refinement_ms = msSince(tr);
  }
  if (result->status != EstimatorStatus::imu_only) {
    result->status = features.num_with_depth >= kMinDepthReadingsForOk && options_.mode != EstimatorMode::no_depth
                         ? EstimatorStatus::ok
                         : EstimatorStatus::degraded_vio;
  }
  imu_state_ = latest_;
  has_latest_ = true;
  result->has_pose = true;
  return true;
}

// A keyframe: into the window, solved, its outliers removed and its noise measured, checked
// (a failure is returned in `failure`), matched to the map, and the oldest keyframe out.
void Estimator::Impl::solveKeyframe(const FrameFeatures& features, int64_t t_state, const NavState& predicted,
                                    const std::shared_ptr<Preintegration>& preint, EstimatorResult* result,
                                    std::string* failure) {
  addKeyframe(features, t_state, predicted, preint);
  closeKeyframeInterval(t_state);
  result->is_keyframe = true;
  ++keyframes_in_session_;
  if (options_.reuse_map) {
    const auto tm = Clock::now();
    map_reuse_.describe(window_.back(), features, tracker_.lastGreyImage(), T_b_c_);
    result->timing.map_ms += msSince(tm);
  }
  initializeLandmarks();
  optimizeWindow(options_.max_iterations, &result->timing);
  KeptReprojections kept;
  kept.collect_speed_components = noise_.measuresKappa();
  OutlierTest outlier_test;
  outlier_test.bearing = residuals_.bearingNoise();
  rejectOutliers(window_, T_b_c_, camera_.focalLength(), noise_.sigmaPx(), &kept, outlier_test);
  noise_.update(kept, window_.size());
  stats_.measured_pixel_sigma_px = noise_.measuredPx();
  stats_.pixel_sigma_px = noise_.sigmaPx();
  stats_.pixel_sigma_per_speed_s = noise_.kappaS();
  residuals_.setSigmaNormalized(noise_.sigmaNormalized());
  residuals_.setSigmaPerSpeed(noise_.kappaS(), noise_.modelSigmaNormalized());
  result->landmarks_kept = kept.multi_view_inliers;
  result->landmarks_kept_free = kept.free_lambdas;
  result->landmarks_rejected = kept.rejected;
  result->landmarks_rejected_fixed = kept.rejected_fixed;
  result->sigma_tau_px = noise_.sigmaPx();
  result->kappa_s = noise_.kappaS();
  if (health_.rejectedTracksTooLong(kept, t_state)) {
    *failure = "failure: the window rejected the tracks for more than " + std::to_string(options_.max_imu_only_s) +
               " s (" + std::to_string(kept.multi_view_inliers) + " landmarks kept, " +
               std::to_string(kept.rejected) + " rejected at the last keyframe)";
    return;
  }
  if (options_.reuse_map) {
    // The matches act from the next solve on: a second solve now would double the cost of
    // this keyframe for a correction a few frames earlier.
    const auto tm = Clock::now();
    map_reuse_.match(window_.back(), window_, T_b_c_, session_.worldFromSession(), noise_.sigmaPx(), &stats_);
    result->timing.map_ms += msSince(tm);
  }
  result->imu_chi2 = HealthMonitor::imuChi2PerDof(window_, gravityVector(options_.g_norm));
  const std::string problem = health_.detectFailure(window_, T_b_c_, T_b_c_calibration_, calibration_.depth_scale[0],
                                                    calibration_.td[0]);
  if (!problem.empty()) {
    *failure = "failure: " + problem;
    return;
  }
  // More than one goes when the keyframes slow down after a fast stretch grew the window.
  if (windowOverfull()) {
    const auto tm = Clock::now();
    while (windowOverfull()) marginalizeOldest();
    result->timing.marginalization_ms = msSince(tm);
  }
}

// ---- the window solve ---------------------------------------------------------------------

void Estimator::Impl::optimizeWindow(int max_iterations, EstimatorTiming* timing) {
  const auto t0 = Clock::now();
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::CauchyLoss loss(options_.robust_loss_scale);
  addKeyframeBlocks(problem, window_, &pose_manifold_);
  CalibrationEstimates estimates = CalibrationEstimates::ofWindow(options_);
  // The rotation-only calibration and t_d wait for the window to settle after initialization.
  if (keyframes_in_session_ < options_.extrinsic_rotation_hold_keyframes) estimates.extrinsic_rotation = false;
  if (keyframes_in_session_ < options_.td_hold_keyframes) estimates.td = false;
  residuals_.addCalibrationBlocks(problem, &pose_manifold_, estimates, T_b_c_calibration_);
  gauge_.fixWithoutPrior(problem, window_, prior_ != nullptr);
  addPriorFactor(problem, prior_);
  // The session's first keyframe holds the accelerometer-bias prior until its
  // marginalization puts it into prior_.
  if (auto bias_prior = firstAccelBiasPrior(options_, prior_, &accel_bias_prior_)) {
    problem.AddResidualBlock(bias_prior.release(), nullptr, window_[0].speed_bias);
  }
  addImuFactors(problem, window_, options_);
  addLandmarkFactors(problem, window_, residuals_, &loss);
  bool anchored_to_map = prior_anchored_to_map_;
  for (size_t k = 0; k < window_.size(); ++k) {
    Keyframe& kf = window_[k];
    for (const Keyframe::MapObservation& m : kf.map_observations) {
      problem.AddResidualBlock(new MapPointFactor(m.p_w, m.xy, residuals_.sigmaNormalized()), &loss, kf.pose,
                               calibration_.extrinsic);
      anchored_to_map = true;
    }
  }
  gauge_.addSoftPrior(problem, window_, prior_ != nullptr, anchored_to_map);

  ceres::Solver::Summary summary;
  ceres::Solve(windowSolverOptions(options_, max_iterations), &problem, &summary);
  ++stats_.window_solves;
  if (options_.extrinsicEstimated()) T_b_c_ = calibration_.extrinsicTransform();
  if (summary.termination_type == ceres::NO_CONVERGENCE) ++stats_.window_solves_unconverged;
  gauge_.restoreAfterSolve(window_, prior_ != nullptr, anchored_to_map, &stats_);
  timing->optimization_ms += msSince(t0);
}

void Estimator::Impl::marginalizeOldest() {
  prior_ = marginalizeOldestKeyframe(window_, prior_, residuals_, calibration_, options_, &prior_anchored_to_map_,
                                     &accel_bias_prior_);
  const Keyframe& k0 = window_.front();
  const bool settled = 1e-9 * static_cast<double>(k0.t_ns - health_.sessionStart()) >= options_.map_settle_s;
  if (options_.reuse_map && settled) map_reuse_.store(k0, window_, T_b_c_, session_.worldFromSession(), &stats_);
  window_.removeOldest(T_b_c_, depth_policy_, calibration_.depth_scale[0]);
}

// ---- reset --------------------------------------------------------------------------------

void Estimator::Impl::reset(const std::string& why) {
  ++stats_.resets;
  if (has_latest_) session_.lose(latest_);
  pending_message_ += "reset: " + why + "; ";
  window_.clear();
  prior_.reset();
  prior_anchored_to_map_ = false;
  // The map stays: it is kept in the output frame, which continues across sessions.
  imu_.restart();
  dq_kf_prev_frame_.setIdentity();
  initialized_ = false;
  has_latest_ = false;
  tracker_.reset();
  selector_.reset();
  calibration_.td[0] = options_.td_s;
  initializer_.clearTracks();
  // A new session starts from the calibration again: an online extrinsic learned by the old
  // one may be what failed.
  T_b_c_ = T_b_c_calibration_;
  calibration_.setExtrinsic(T_b_c_);
  calibration_.depth_scale[0] = 1.0;
}

EstimatorResult Estimator::Impl::resetAndReport(const std::string& why, Clock::time_point t0, EstimatorResult* result) {
  reset(why);
  result->status = EstimatorStatus::lost;
  result->has_pose = true;
  result->state = session_.lastOutput();
  result->message += pending_message_;
  pending_message_.clear();
  result->timing.total_ms = msSince(t0);
  return *result;
}

// ---- public wrappers ------------------------------------------------------------------------

Estimator::Estimator(const PinholeCamera& camera, const Transform& T_b_c, const EstimatorOptions& options)
    : impl_(std::make_unique<Impl>(camera, T_b_c, options)) {}
Estimator::~Estimator() = default;
std::optional<NavState> Estimator::addImu(const ImuSample& sample) {
  return impl_->addImu(sample);
}
EstimatorResult Estimator::addFrame(const RgbdFrame& frame) {
  return impl_->addFrame(frame);
}
void Estimator::setFeatureHook(FeatureHook hook) {
  impl_->feature_hook_ = std::move(hook);
}
void Estimator::reset() {
  impl_->reset("requested by the caller");
}
const EstimatorStats& Estimator::stats() const {
  return impl_->stats_;
}
const EstimatorOptions& Estimator::options() const {
  return impl_->options_;
}
std::vector<LandmarkEstimate> Estimator::windowLandmarks() const {
  return impl_->windowLandmarks();
}

}  // namespace rgbdvio
