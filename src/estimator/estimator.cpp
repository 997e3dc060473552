#include <rgbdvio/estimator/estimator.h>

#include <rgbdvio/estimator/feature_map.h>
#include <rgbdvio/estimator/keyframe_map.h>
#include <rgbdvio/factors/heading_position_prior.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/factors/marginalization.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/pose_prior.h>
#include <rgbdvio/factors/scalar_prior.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/factors/vision_factors.h>
#include <rgbdvio/frontend/binary_descriptor.h>
#include <rgbdvio/frontend/rolling_shutter.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/init/epnp_ransac.h>
#include <rgbdvio/init/hybrid_pnp.h>
#include <rgbdvio/init/image_stillness.h>
#include <rgbdvio/init/initializer.h>
#include <rgbdvio/init/static_init.h>

#include <ceres/loss_function.h>
#include <ceres/ordered_groups.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace rgbdvio {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// A keyframe of the window; its parameter blocks stay at a fixed address for its whole life
/// (the marginalization prior refers to them by address).
struct Keyframe {
  uint64_t id = 0;
  int64_t t_ns = 0;  ///< IMU clock
  /// t_d that placed the state: t_ns = camera stamp + td_reference_s (the estimate of the time).
  double td_reference_s = 0.0;
  double pose[kPoseSize] = {0, 0, 0, 0, 0, 0, 1};
  double speed_bias[kSpeedBiasSize] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  /// IMU from the previous keyframe to this one (null for the first of the window).
  std::shared_ptr<Preintegration> preint;
  int num_with_depth = 0;
  /// While re-initializing after a loss: the last output state dead-reckoned with the IMU to
  /// this keyframe's time, output frame. Ties the new session to the old one at the same time.
  std::optional<NavState> dead_reckoned;
  /// Map reuse: this keyframe's features with their descriptors (stored in the map when the
  /// keyframe leaves the window), and the stored landmarks it was matched to.
  std::vector<MapQueryFeature> described;
  struct MapObservation {
    Eigen::Vector3d p_w;
    Eigen::Vector2d xy;
  };
  std::vector<MapObservation> map_observations;

  NavState state() const { return unpackState(pose, speed_bias, t_ns); }
  void setState(const NavState& s) { packState(s, pose, speed_bias); }
  Transform T_w_b() const {
    return Transform(Eigen::Quaterniond(poseRotation(pose)), Eigen::Vector3d(posePosition(pose)));
  }
};

/// Keyframes further apart than this get no IMU factor (only across a long outage: keyframes
/// otherwise come at least every keyframes.max_interval_s): the preintegration's first-order
/// bias correction and its covariance do not hold over so long an interval.
constexpr double kMaxImuFactorInterval_s = 10.0;

ImuSample heldSample(const ImuSample& s, int64_t t_ns) {
  ImuSample h = s;
  h.t_ns = t_ns;
  return h;
}

// One mid-point step of a state with its own biases from sample `a` to sample `b`.
void propagateMidpoint(const ImuSample& a, const ImuSample& b, const Eigen::Vector3d& g, NavState* x) {
  const double dt = 1e-9 * static_cast<double>(b.t_ns - std::max(a.t_ns, x->t_ns));
  const Eigen::Vector3d w = 0.5 * (a.gyro + b.gyro) - x->gyro_bias;
  const Eigen::Quaterniond q1 = (x->q_w_b * expQuaternion(w * dt)).normalized();
  const Eigen::Vector3d acc = 0.5 * (x->q_w_b * (a.accel - x->accel_bias) + q1 * (b.accel - x->accel_bias)) + g;
  x->p_w_b += x->v_w_b * dt + 0.5 * acc * dt * dt;
  x->v_w_b += acc * dt;
  x->q_w_b = q1;
  x->t_ns = b.t_ns;
}

// The heading change about the vertical that turns attitude `from` into `to`, well defined for
// every attitude (see closestYawAngle).
double headingChange(const Eigen::Quaterniond& to, const Eigen::Quaterniond& from) {
  return closestYawAngle((to * from.conjugate()).toRotationMatrix());
}

bool depthInRange(double z, const EstimatorOptions& o) {
  return z >= o.min_depth_m && z <= o.max_depth_m;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
class Estimator::Impl {
 public:
  Impl(const PinholeCamera& camera, const Transform& T_b_c, const EstimatorOptions& options)
      : options_(options),
        camera_(camera),
        T_b_c_calibration_(T_b_c),
        T_b_c_(T_b_c),
        tracker_(camera, options.trackerOptions()),
        selector_(camera.focalLength(), options.keyframes),
        keyframe_map_(camera, options.map) {
    options_.validate();
    td_[0] = options_.td_s;
    packExtrinsic();
    pixel_sigma_px_ = options_.pixel_sigma_px;
    sigma_normalized_ = options_.pixel_sigma_px / camera_.focalLength();
  }

  std::optional<NavState> addImu(const ImuSample& s);
  EstimatorResult addFrame(const RgbdFrame& frame);
  void reset(const std::string& why);
  std::vector<LandmarkEstimate> windowLandmarks() const;

  EstimatorStats stats_;
  EstimatorOptions options_;
  Estimator::FeatureHook feature_hook_;  ///< setFeatureHook's, or empty

 private:
  // ---- IMU bookkeeping ----
  std::shared_ptr<Preintegration> integrateUpTo(int64_t t_state, std::string* problem, double* imu_gap_s);
  void closeKeyframeInterval(int64_t t_state);

  /// Resets, and finishes `result` as the `lost` frame that continues from the last pose.
  EstimatorResult resetAndReport(const std::string& why, Clock::time_point t0, EstimatorResult* result);
  AnchoredObservation anchoredObservation(const Landmark& lm, const Keyframe& anchor, double td_reference_j_s,
                                          const Eigen::Vector2d& xy_j,
                                          const Eigen::Vector2d& velocity_j) const;

  // ---- window management ----
  void addKeyframe(const FrameFeatures& features, int64_t t_state, const NavState& state,
                   std::shared_ptr<Preintegration> preint);
  void applyDepthPolicy(Landmark& lm) const;
  void initializeLandmarks();
  bool triangulate(Landmark& lm) const;
  const Keyframe* keyframeById(uint64_t id) const;
  Transform T_w_c(const Keyframe& kf) const { return kf.T_w_b() * T_b_c_; }
  /// extrinsic_ ← T_b_c_, coefficient for coefficient (no renormalization).
  void packExtrinsic() {
    Eigen::Map<Eigen::Vector3d>{extrinsic_} = T_b_c_.translation();
    Eigen::Map<Eigen::Quaterniond>{extrinsic_ + 3} = T_b_c_.rotation();
  }

  // ---- optimization ----
  void addVisualResiduals(const Landmark& lm, ceres::Problem* problem, ceres::LossFunction* loss,
                          Marginalizer* marginalizer, std::vector<std::unique_ptr<ceres::CostFunction>>* keep);
  /// dr_kj for an observation with depth, handed to add(cost, loss): the paper's one 3-d factor
  /// under `loss`, or (option split_depth_edges) the factor that puts its bearing rows under the
  /// visual Cauchy and its depth row under its own (depth_edge_loss_scale), with no loss outside.
  /// `blocks`: pose_i, pose_j, λ, t_d, T_b_c; add(cost, loss, blocks) gets them with the depth
  /// scale appended where the factor reads it.
  template <typename Add>
  void addDepthEdge(const AnchoredObservation& ao, double depth_m, ceres::LossFunction* loss,
                    std::vector<double*> blocks, Add&& add) const {
    if (!options_.split_depth_edges) {
      add(new DepthEdgeFactor(ao, depth_m, sigma_normalized_, options_.depth_noise), loss, blocks);
      return;
    }
    blocks.push_back(const_cast<double*>(depth_scale_));
    add(new RobustDepthEdgeFactor(ao, depth_m, sigma_normalized_, options_.depth_noise, options_.robust_loss_scale,
                                  options_.depth_edge_loss_scale),
        nullptr, blocks);
  }
  bool useDepthEdges() const { return options_.use_depth_edges && options_.modeReadsEveryDepth(); }
  void optimizeWindow(int max_iterations, EstimatorTiming* timing);
  /// Per-axis reprojection errors (px) of the landmarks rejectOutliers keeps, and how many of
  /// those have a free λ: what measureImageNoise reads, gathered in the outlier test's pass.
  struct KeptReprojections {
    std::vector<double> abs_errors_px;
    int free_lambdas = 0;
    int multi_view_inliers = 0;  ///< landmarks seen from two keyframes or more that agree with the window
    int rejected = 0;            ///< landmarks removed as outliers
  };
  void rejectOutliers(KeptReprojections* kept = nullptr);
  /// The solution keeps at least min_tracked_landmarks landmarks seen from two keyframes or
  /// more, and no fewer than it rejects.
  bool windowAgreesWithTracks(const KeptReprojections& kept) const {
    return kept.multi_view_inliers >= options_.min_tracked_landmarks && kept.multi_view_inliers >= kept.rejected;
  }
  void measureImageNoise(KeptReprojections& kept);
  void marginalizeOldest();
  void projectGaugeOutOfPrior(LinearizedPrior& prior) const;
  // ---- map reuse ----
  void describeKeyframe(Keyframe& kf, const FrameFeatures& features);
  void matchToMap(Keyframe& kf);
  StoredKeyframe storedKeyframe(const Keyframe& kf) const;
  std::string detectFailure() const;
  double imuChi2PerDof() const;
  NavState refineFrame(const FrameFeatures& features, const NavState& predicted,
                       const std::shared_ptr<Preintegration>& preint, int* num_used);
  int countUsableLandmarks(const FrameFeatures& features) const;

  // ---- initialization ----
  bool tryInitialize(std::string* why);
  bool tryStaticInitialize(const FrameFeatures& features, int64_t t_state,
                           const std::shared_ptr<Preintegration>& preint, std::string* why);
  /// The camera's motion from the first frame at or after `since_ns` to `features`, fitted to
  /// the tracks both hold (image_stillness.h); also the raw gyro's rotation over that time.
  std::optional<CameraMotionFit> cameraMotionSince(int64_t since_ns, const FrameFeatures& features,
                                                   Eigen::Quaterniond* q_b0_b1_gyro, double* seconds) const;
  void tieToPreviousSession();

  PinholeCamera camera_;
  Transform T_b_c_calibration_;  ///< as given; the prior of online calibration (estimate_extrinsic)
  Transform T_b_c_;              ///< in force: the calibration, or its online estimate
  /// T_b_c_ as the optimizer's parameter block (pose layout); constant unless estimate_extrinsic.
  double extrinsic_[kPoseSize] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0};
  FeatureTracker tracker_;
  KeyframeSelector selector_;
  PoseManifold pose_manifold_;
  double pixel_sigma_px_ = 1.0;    ///< σ_τ in force (adapt_pixel_sigma), pixels
  double sigma_normalized_ = 0.0;  ///< the same over the focal length
  double td_[1] = {0.0};
  /// The depth camera's scale s (a reading is s times the true depth); constant 1 unless
  /// estimate_depth_scale.
  double depth_scale_[1] = {1.0};

  // IMU stream
  std::deque<ImuSample> imu_pending_;            ///< accepted samples after the last frame's time
  std::deque<ImuSample> recent_imu_;             ///< the last ~2 s of accepted samples (static start)
  struct TrackStart {
    Eigen::Vector2d xy;  ///< normalized
    double depth_m;      ///< 0 = none
  };
  /// The tracks of the last ~2 s of frames before initialization, by track id (static start:
  /// is the image as still as the IMU?).
  std::deque<std::pair<int64_t, std::unordered_map<uint64_t, TrackStart>>> recent_tracks_;
  std::optional<ImuSample> last_imu_;            ///< last accepted sample
  std::optional<ImuSample> last_real_sample_;    ///< last sample integrated
  bool previous_frame_in_imu_gap_ = false;     ///< the last frame was placed across an IMU gap
  std::optional<ImuSample> kf_boundary_sample_;  ///< last real sample at the last keyframe
  int64_t kf_boundary_t_ns_ = 0;                 ///< state time of the last keyframe
  std::shared_ptr<Preintegration> preint_kf_;    ///< last keyframe → last frame (real samples)
  Eigen::Quaterniond dq_kf_prev_frame_ = Eigen::Quaterniond::Identity();
  std::string pending_message_;

  // window
  std::deque<std::unique_ptr<Keyframe>> window_;
  FeatureMap map_;
  std::shared_ptr<LinearizedPrior> prior_;
  /// The prior holds marginalized map observations: position and heading are observed, so
  /// the gauge is held softly (HeadingPositionPrior), not reset after each solve.
  bool prior_anchored_to_map_ = false;
  int64_t session_start_t_ns_ = 0;  ///< state time of the last initialization
  KeyframeMap keyframe_map_;
  uint64_t next_kf_id_ = 0;
  bool initialized_ = false;
  int64_t last_frame_t_ns_ = -1;
  int64_t last_state_t_ns_ = -1;
  int64_t last_vision_t_ns_ = -1;
  /// The last keyframe whose window agreed with its tracks (windowAgreesWithTracks).
  int64_t last_window_agreement_t_ns_ = -1;

  // outputs
  NavState latest_;     ///< state at the last frame (session frame)
  NavState imu_state_;  ///< IMU-rate propagation from latest_
  bool has_latest_ = false;
  /// Maps the current session's world frame (re-initializations start new ones) onto the frame
  /// of the first session, so that the output stays continuous across resets.
  Transform world_from_session_;
  bool has_continuity_anchor_ = false;
  NavState continuity_anchor_;  ///< last output pose before a reset (output frame)
  NavState dead_reckoned_;      ///< continuity_anchor_ propagated with the IMU since the reset
};

// ---- IMU ----------------------------------------------------------------------------------

std::optional<NavState> Estimator::Impl::addImu(const ImuSample& s) {
  const ImuSampleStatus status = checkImuSample(s, last_imu_ ? &*last_imu_ : nullptr, 1e9);
  if (status != ImuSampleStatus::ok) {
    ++stats_.imu_rejected;
    pending_message_ += describeImuProblem(status, s, last_imu_ ? &*last_imu_ : nullptr) + "; ";
    return std::nullopt;
  }
  if (last_real_sample_ && s.t_ns <= last_state_t_ns_) {
    // Before the last frame's state time (a positive t_d): that interval is integrated
    // already, with a held sample in place of this one.
    ++stats_.imu_late;
    last_imu_ = s;
    return std::nullopt;
  }
  imu_pending_.push_back(s);
  if (!initialized_ && options_.static_start) {
    recent_imu_.push_back(s);
    const int64_t keep_ns = static_cast<int64_t>((options_.static_init.window_s + 1.0) * 1e9);
    while (!recent_imu_.empty() && recent_imu_.front().t_ns < s.t_ns - keep_ns) recent_imu_.pop_front();
  }
  const ImuSample prev = last_imu_.value_or(s);
  last_imu_ = s;
  const Eigen::Vector3d g = gravityVector(options_.g_norm);
  if (!initialized_ && has_continuity_anchor_) {
    // Re-initializing after a loss: dead-reckon the last output state (internal only).
    const double dt = 1e-9 * static_cast<double>(s.t_ns - std::max(prev.t_ns, dead_reckoned_.t_ns));
    if (dt > 0.0 && dt <= options_.imu_gap_step_s) propagateMidpoint(prev, s, g, &dead_reckoned_);
  }
  if (!has_latest_ || !initialized_) return std::nullopt;
  // IMU-rate output: one mid-point step of the latest state with its biases.
  const double dt = 1e-9 * static_cast<double>(s.t_ns - std::max(prev.t_ns, imu_state_.t_ns));
  if (dt <= 0.0 || dt > options_.imu_gap_step_s) return std::nullopt;  // no straight line across a gap
  propagateMidpoint(prev, s, g, &imu_state_);
  NavState out = imu_state_;
  out.p_w_b = world_from_session_ * out.p_w_b;
  out.q_w_b = world_from_session_.rotation() * out.q_w_b;
  out.v_w_b = world_from_session_.rotation() * out.v_w_b;
  return out;
}

// Adds the pending IMU samples up to t_state to the keyframe preintegration (real samples
// only) and returns a copy that ends exactly at t_state, with a held copy of the last sample
// there (the next sample has not arrived yet). The next keyframe interval starts with the
// sample interpolated at the keyframe time once the following sample is known. imu_gap_s: the
// seconds since the last real sample when that is a gap (imu_gap_step_s), else 0.
std::shared_ptr<Preintegration> Estimator::Impl::integrateUpTo(int64_t t_state, std::string* problem,
                                                               double* imu_gap_s) {
  if (!preint_kf_) {
    PreintegrationOptions po;
    po.max_gap_s = options_.imu_max_gap_s;
    po.gap_step_s = options_.imu_gap_step_s;
    po.gap_accel_std = options_.imu_gap_accel_std;
    po.gap_gyro_std = options_.imu_gap_gyro_std;
    const NavState bias_src = window_.empty() ? NavState{} : window_.back()->state();
    preint_kf_ = std::make_shared<Preintegration>(bias_src.accel_bias, bias_src.gyro_bias, options_.imu_noise, po);
    if (kf_boundary_sample_) {
      ImuSample start = *kf_boundary_sample_;
      start.t_ns = kf_boundary_t_ns_;
      if (!imu_pending_.empty() && imu_pending_.front().t_ns > kf_boundary_t_ns_ &&
          imu_pending_.front().t_ns > kf_boundary_sample_->t_ns) {
        const ImuSample& a = *kf_boundary_sample_;
        const ImuSample& b = imu_pending_.front();
        const double s = static_cast<double>(kf_boundary_t_ns_ - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
        start.gyro = (1.0 - s) * a.gyro + s * b.gyro;
        start.accel = (1.0 - s) * a.accel + s * b.accel;
      }
      (void)preint_kf_->add(start);
    }
  }
  while (!imu_pending_.empty() && imu_pending_.front().t_ns <= t_state) {
    const ImuSample s = imu_pending_.front();
    imu_pending_.pop_front();
    if (!preint_kf_->empty() && s.t_ns <= preint_kf_->endTimeNs()) continue;  // the boundary sample
    const ImuSampleStatus st = preint_kf_->add(s);
    if (st == ImuSampleStatus::gap_too_large) {
      *problem = describeImuProblem(st, s, &preint_kf_->samples().back());
      return nullptr;
    }
    last_real_sample_ = s;
  }
  if (preint_kf_->empty() || !last_real_sample_) {
    *problem = "no IMU sample before the frame at t_ns=" + std::to_string(t_state);
    return nullptr;
  }
  // The gap is measured from the last real sample: the interval may start at a keyframe inside
  // a gap (a held sample), and keyframes every few frames would otherwise hide any gap.
  const double since_real_s = 1e-9 * static_cast<double>(t_state - last_real_sample_->t_ns);
  if (since_real_s > options_.imu_max_gap_s) {
    *problem = "no IMU sample for " + std::to_string(since_real_s) + " s before the frame at t_ns=" +
               std::to_string(t_state) + " (imu_max_gap_s " + std::to_string(options_.imu_max_gap_s) + ")";
    return nullptr;
  }
  // Before initialization nothing else places the frames: the alignment needs every interval
  // measured, so a gap restarts the initialization.
  if (!initialized_ && (since_real_s > options_.imu_gap_step_s || preint_kf_->gapTime() > 0.0)) {
    *problem = "IMU gap before initialization (no sample for " +
               std::to_string(std::max(since_real_s, preint_kf_->gapTime())) + " s before the frame at t_ns=" +
               std::to_string(t_state) + ")";
    return nullptr;
  }
  *imu_gap_s = since_real_s > options_.imu_gap_step_s ? since_real_s : 0.0;
  auto frame_preint = std::make_shared<Preintegration>(*preint_kf_);
  if (frame_preint->endTimeNs() < t_state) {
    // The next sample has not arrived: hold the last one up to the frame. Inside an IMU gap
    // this step is longer than imu_gap_step_s and carries the gap's covariance.
    (void)frame_preint->add(heldSample(frame_preint->samples().back(), t_state));
  }
  return frame_preint;
}

/// Starts the next keyframe interval at the keyframe time.
void Estimator::Impl::closeKeyframeInterval(int64_t t_state) {
  preint_kf_.reset();
  kf_boundary_sample_ = last_real_sample_;
  kf_boundary_t_ns_ = t_state;
  dq_kf_prev_frame_.setIdentity();
}

// ---- frames -------------------------------------------------------------------------------

EstimatorResult Estimator::Impl::addFrame(const RgbdFrame& frame) {
  const auto t0 = Clock::now();
  EstimatorResult result;
  ++stats_.frames;
  const int64_t t_state = frame.t_ns + static_cast<int64_t>(std::llround(td_[0] * 1e9));
  result.t_ns = t_state;
  result.td_s = td_[0];
  result.depth_scale = depth_scale_[0];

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

  std::string imu_problem;
  double imu_gap_s = 0.0;
  const std::shared_ptr<Preintegration> frame_preint = integrateUpTo(t_state, &imu_problem, &imu_gap_s);
  if (!frame_preint) {
    // Once reset, the frames of the same gap only report it.
    if (initialized_ || !window_.empty()) {
      reset("IMU: " + imu_problem);
    } else {
      pending_message_ += "IMU: " + imu_problem + "; ";
    }
    result.status = stats_.resets > 0 ? EstimatorStatus::lost : EstimatorStatus::initializing;
    result.message = pending_message_;
    pending_message_.clear();
    return result;
  }

  // Gyro prediction of the camera rotation since the previous frame, and since the keyframe:
  // none in an IMU gap, where the held sample says nothing about the rotation, nor on the
  // first frame after one (the previous frame's rotation came from the held sample).
  const bool in_imu_gap = imu_gap_s > 0.0;
  const bool gyro_predicts = !in_imu_gap && !previous_frame_in_imu_gap_;
  previous_frame_in_imu_gap_ = in_imu_gap;
  const Eigen::Vector3d bg = window_.empty() ? Eigen::Vector3d::Zero() : window_.back()->state().gyro_bias;
  const Eigen::Quaterniond dq_kf = frame_preint->correctedDeltaQ(bg);
  const Eigen::Matrix3d R_bc = T_b_c_.rotationMatrix();
  const Eigen::Matrix3d R_cprev_ccur =
      R_bc.transpose() * (dq_kf_prev_frame_.conjugate() * dq_kf).toRotationMatrix() * R_bc;
  const Eigen::Matrix3d R_ckf_ccur = R_bc.transpose() * dq_kf.toRotationMatrix() * R_bc;
  dq_kf_prev_frame_ = dq_kf;

  // Front end.
  const auto tf = Clock::now();
  FrameFeatures features;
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
  const KeyframeDecision decision = selector_.decide(features, gyro_predicts ? &R_ckf_ccur : nullptr);
  // Only keyframes enter the window: with tracker.defer_template_refinement their tracks alone
  // are refined against their templates (the decision above saw the KLT pixels).
  if (image_ok && decision.is_keyframe) tracker_.refineTracks(tracked, &features);
  if (image_ok) compensateRollingShutter(&features, camera_.height(), options_.rolling_shutter_readout_s);
  if (image_ok && feature_hook_) feature_hook_(t_state, features);
  result.timing.frontend_ms = msSince(tf);
  result.num_features = static_cast<int>(features.features.size());
  result.num_features_with_depth = features.num_with_depth;

  std::string static_why;
  if (!initialized_ && options_.static_start && options_.mode != EstimatorMode::no_depth && image_ok) {
    std::unordered_map<uint64_t, TrackStart> tracks;
    for (const TrackedFeature& f : features.features) tracks.emplace(f.id, TrackStart{f.xy, f.depth_m});
    recent_tracks_.emplace_back(t_state, std::move(tracks));
    const int64_t keep_ns = static_cast<int64_t>((options_.static_init.window_s + 1.0) * 1e9);
    while (recent_tracks_.front().first < t_state - keep_ns) recent_tracks_.pop_front();
  }
  if (!initialized_ && options_.static_start && options_.mode != EstimatorMode::no_depth && image_ok &&
      features.num_with_depth >= options_.min_tracked_landmarks) {
    const auto ti = Clock::now();
    if (tryStaticInitialize(features, t_state, frame_preint, &static_why)) {
      initialized_ = true;
      session_start_t_ns_ = t_state;
      recent_imu_.clear();
      recent_tracks_.clear();
      optimizeWindow(options_.max_iterations, &result.timing);
      if (stats_.first_pose_t_ns < 0) stats_.first_pose_t_ns = t_state;
      tieToPreviousSession();
      result.is_keyframe = true;
      result.message += "initialized from a static start; ";
      latest_ = window_.back()->state();
      imu_state_ = latest_;
      has_latest_ = true;
      last_vision_t_ns_ = t_state;
      result.has_pose = true;
      result.status = EstimatorStatus::ok;
    }
    result.timing.init_ms += msSince(ti);
  }

  if (!initialized_ && !static_why.empty()) result.message += static_why + "; ";
  const bool started_static_now = result.has_pose;
  if (!started_static_now && !initialized_) {
    result.status = stats_.resets > 0 ? EstimatorStatus::lost : EstimatorStatus::initializing;
    if (image_ok && decision.is_keyframe && !features.features.empty()) {
      addKeyframe(features, t_state, NavState{}, frame_preint);
      closeKeyframeInterval(t_state);
      result.is_keyframe = true;
      if (static_cast<int>(window_.size()) > options_.window_size) {
        // Not initialized yet: the oldest keyframe is simply dropped.
        const uint64_t old_id = window_.front()->id;
        map_.removeKeyframe(old_id, [](Landmark& lm) { lm.state = LambdaState::unknown; });
        window_.pop_front();
        window_.front()->preint.reset();
      }
      if (static_cast<int>(window_.size()) >= options_.init_min_keyframes) {
        const auto ti = Clock::now();
        std::string why;
        ++stats_.init_attempts;
        if (tryInitialize(&why)) {
          initialized_ = true;
          session_start_t_ns_ = t_state;
          recent_tracks_.clear();
          optimizeWindow(options_.max_iterations * 2, &result.timing);
          rejectOutliers();
          if (stats_.first_pose_t_ns < 0) stats_.first_pose_t_ns = t_state;
          tieToPreviousSession();
          result.message += "initialized with " + std::to_string(window_.size()) + " keyframes; ";
        } else {
          result.message += "not initialized: " + why + "; ";
        }
        result.timing.init_ms = msSince(ti);
      }
    }
    if (initialized_) {
      latest_ = window_.back()->state();
      imu_state_ = latest_;
      has_latest_ = true;
      result.has_pose = true;
      result.status = features.num_with_depth > 0 ? EstimatorStatus::ok : EstimatorStatus::degraded_vio;
    }
  } else if (!started_static_now) {
    const NavState kf_state = window_.back()->state();
    const std::shared_ptr<Preintegration>& preint = frame_preint;
    NavState predicted = preint->predict(kf_state, gravityVector(options_.g_norm));
    const int usable = image_ok ? countUsableLandmarks(features) : 0;
    const bool vision_ok =
        usable >= options_.min_tracked_landmarks ||
        (image_ok && decision.is_keyframe && features.num_with_depth >= options_.min_tracked_landmarks);
    if (vision_ok) last_vision_t_ns_ = t_state;
    if (in_imu_gap && !vision_ok) {
      return resetAndReport("IMU gap of " + std::to_string(imu_gap_s) + " s without usable vision", t0, &result);
    }
    if (in_imu_gap) {
      ++stats_.frames_in_imu_gap;
      result.message += "IMU gap of " + std::to_string(imu_gap_s) + " s bridged by vision; ";
    }
    if (!vision_ok) {
      result.status = EstimatorStatus::imu_only;
      latest_ = predicted;
      if (1e-9 * static_cast<double>(t_state - last_vision_t_ns_) > options_.max_imu_only_s) {
        return resetAndReport("no usable vision for more than " + std::to_string(options_.max_imu_only_s) + " s", t0,
                              &result);
      }
    } else if (decision.is_keyframe) {
      addKeyframe(features, t_state, predicted, preint);
      closeKeyframeInterval(t_state);
      result.is_keyframe = true;
      if (options_.reuse_map) {
        const auto tm = Clock::now();
        describeKeyframe(*window_.back(), features);
        result.timing.map_ms += msSince(tm);
      }
      initializeLandmarks();
      optimizeWindow(options_.max_iterations, &result.timing);
      KeptReprojections kept;
      rejectOutliers(&kept);
      measureImageNoise(kept);
      // A window that rejects the tracks it is given rests on the IMU alone, whatever the
      // front end tracks: after max_imu_only_s of that the state has left the images (a wrong
      // gravity, a runaway bias) and only a new initialization brings it back.
      if (windowAgreesWithTracks(kept)) {
        last_window_agreement_t_ns_ = t_state;
      } else if (1e-9 * static_cast<double>(t_state - std::max(last_window_agreement_t_ns_, session_start_t_ns_)) >
                 options_.max_imu_only_s) {
        latest_ = window_.back()->state();
        return resetAndReport("failure: the window rejected the tracks for more than " +
                                  std::to_string(options_.max_imu_only_s) + " s (" +
                                  std::to_string(kept.multi_view_inliers) + " landmarks kept, " +
                                  std::to_string(kept.rejected) + " rejected at the last keyframe)",
                              t0, &result);
      }
      if (options_.reuse_map) {
        // The matches act from the next solve on: a second solve now would double the cost
        // of this keyframe for a correction a few frames earlier.
        const auto tm = Clock::now();
        matchToMap(*window_.back());
        result.timing.map_ms += msSince(tm);
      }
      result.imu_chi2 = imuChi2PerDof();
      const std::string failure = detectFailure();
      if (!failure.empty()) {
        latest_ = window_.back()->state();
        return resetAndReport("failure: " + failure, t0, &result);
      }
      if (static_cast<int>(window_.size()) > options_.window_size) {
        const auto tm = Clock::now();
        marginalizeOldest();
        result.timing.marginalization_ms = msSince(tm);
      }
      latest_ = window_.back()->state();
    } else {
      const auto tr = Clock::now();
      int used = 0;
      latest_ = options_.refine_non_keyframes ? refineFrame(features, predicted, preint, &used) : predicted;
      result.timing.refinement_ms = msSince(tr);
    }
    if (result.status != EstimatorStatus::imu_only) {
      result.status = features.num_with_depth >= 5 && options_.mode != EstimatorMode::no_depth
                          ? EstimatorStatus::ok
                          : EstimatorStatus::degraded_vio;
    }
    imu_state_ = latest_;
    has_latest_ = true;
    result.has_pose = true;
  }

  if (result.has_pose) {
    NavState out = latest_;
    out.p_w_b = world_from_session_ * latest_.p_w_b;
    out.q_w_b = world_from_session_.rotation() * latest_.q_w_b;
    out.v_w_b = world_from_session_.rotation() * latest_.v_w_b;
    out.t_ns = t_state;
    result.state = out;
  }
  for (const auto& [id, lm] : map_.landmarks()) result.num_landmarks += lm.state != LambdaState::unknown ? 1 : 0;
  result.td_s = td_[0];
  result.depth_scale = depth_scale_[0];
  result.T_b_c = T_b_c_;
  result.message += pending_message_;
  pending_message_.clear();
  result.timing.total_ms = msSince(t0);
  return result;
}

void Estimator::Impl::reset(const std::string& why) {
  ++stats_.resets;
  if (has_latest_) {
    continuity_anchor_ = latest_;
    continuity_anchor_.p_w_b = world_from_session_ * latest_.p_w_b;
    continuity_anchor_.q_w_b = world_from_session_.rotation() * latest_.q_w_b;
    continuity_anchor_.v_w_b = world_from_session_.rotation() * latest_.v_w_b;
    dead_reckoned_ = continuity_anchor_;
    has_continuity_anchor_ = true;
  }
  pending_message_ += "reset: " + why + "; ";
  window_.clear();
  map_.clear();
  prior_.reset();
  prior_anchored_to_map_ = false;
  // The map stays: it is kept in the output frame, which continues across sessions.
  preint_kf_.reset();
  kf_boundary_sample_.reset();
  dq_kf_prev_frame_.setIdentity();
  initialized_ = false;
  has_latest_ = false;
  tracker_.reset();
  selector_.reset();
  td_[0] = options_.td_s;
  recent_tracks_.clear();
  // A new session starts from the calibration again: an online extrinsic learned by the old
  // one may be what failed.
  T_b_c_ = T_b_c_calibration_;
  packExtrinsic();
  depth_scale_[0] = 1.0;
}

EstimatorResult Estimator::Impl::resetAndReport(const std::string& why, Clock::time_point t0, EstimatorResult* result) {
  reset(why);
  result->status = EstimatorStatus::lost;
  result->has_pose = true;
  result->state = continuity_anchor_;
  result->message += pending_message_;
  pending_message_.clear();
  result->timing.total_ms = msSince(t0);
  return *result;
}

// ---- window -------------------------------------------------------------------------------

void Estimator::Impl::addKeyframe(const FrameFeatures& features, int64_t t_state, const NavState& state,
                                  std::shared_ptr<Preintegration> preint) {
  auto kf = std::make_unique<Keyframe>();
  kf->id = next_kf_id_++;
  kf->t_ns = t_state;
  kf->td_reference_s = 1e-9 * static_cast<double>(t_state - features.t_ns);
  kf->setState(state);
  kf->preint = window_.empty() ? nullptr : std::move(preint);
  kf->num_with_depth = features.num_with_depth;
  if (!initialized_ && has_continuity_anchor_) kf->dead_reckoned = dead_reckoned_;
  std::vector<LandmarkObservation> obs;
  std::vector<uint64_t> ids;
  obs.reserve(features.features.size());
  ids.reserve(features.features.size());
  // Depth is stored in every mode: no_depth ignores it in the window (applyDepthPolicy,
  // useDepthEdges) but its initializer still needs it (there is no monocular SfM here).
  for (const TrackedFeature& f : features.features) {
    LandmarkObservation o;
    o.xy = f.xy;
    o.velocity = f.velocity_xy_s;
    o.depth_m = depthInRange(f.depth_m, options_) ? f.depth_m : 0.0;
    obs.push_back(o);
    ids.push_back(f.id);
  }
  map_.addKeyframeObservations(kf->id, obs, ids);
  window_.push_back(std::move(kf));
  ++stats_.keyframes;
}

const Keyframe* Estimator::Impl::keyframeById(uint64_t id) const {
  for (const auto& kf : window_) {
    if (kf->id == id) return kf.get();
  }
  return nullptr;
}

std::vector<LandmarkEstimate> Estimator::Impl::windowLandmarks() const {
  std::vector<LandmarkEstimate> out;
  if (!initialized_) return out;
  out.reserve(map_.size());
  for (const auto& [id, lm] : map_.landmarks()) {
    if (lm.state == LambdaState::unknown || !(lm.inverse_depth > 0.0)) continue;
    const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
    if (anchor == nullptr) continue;
    const Eigen::Vector3d ray(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0);
    out.push_back({id, world_from_session_ * (T_w_c(*anchor) * (ray / lm.inverse_depth))});
  }
  return out;
}

// The paper's policy (and its ablations) for a landmark whose anchor has a depth reading.
void Estimator::Impl::applyDepthPolicy(Landmark& lm) const {
  lm.has_depth_prior = false;
  const double z = lm.anchor().depth_m;
  if (z <= 0.0) return;
  DepthUse use = DepthUse::ignore;
  switch (options_.mode) {
    case EstimatorMode::no_depth:
      use = DepthUse::ignore;
      break;
    case EstimatorMode::fixed_depth:
      use = DepthUse::fixed;
      break;
    case EstimatorMode::rgbdvio:
    case EstimatorMode::epnp_init:
      use = z <= options_.near_depth_m ? options_.near_depth_use : options_.far_depth_use;
      break;
  }
  if (use == DepthUse::ignore) return;
  if (use == DepthUse::fixed && options_.depthScaleEstimated()) use = DepthUse::prior;  // a fixed λ cannot follow s
  lm.inverse_depth = depth_scale_[0] / z;
  lm.state = use == DepthUse::fixed ? LambdaState::fixed : LambdaState::free;
  lm.has_depth_prior = use == DepthUse::prior;
}

// Linear two-view triangulation (midpoint of the rays) of a landmark without depth, from the
// anchor and the observation with the widest baseline.
bool Estimator::Impl::triangulate(Landmark& lm) const {
  const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
  if (anchor == nullptr || lm.observations.size() < 2) return false;
  const Transform T_w_ci = T_w_c(*anchor);
  const Eigen::Vector3d ray_i = T_w_ci.rotation() * Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0);
  double best_baseline = 0.0;
  double best_depth = 0.0;
  for (size_t k = 1; k < lm.observations.size(); ++k) {
    const Keyframe* kf = keyframeById(lm.observations[k].keyframe_id);
    if (kf == nullptr) continue;
    const Transform T_w_cj = T_w_c(*kf);
    const Eigen::Vector3d b = T_w_cj.translation() - T_w_ci.translation();
    const Eigen::Vector3d ray_j =
        T_w_cj.rotation() * Eigen::Vector3d(lm.observations[k].xy.x(), lm.observations[k].xy.y(), 1.0);
    // Solve s ray_i − u ray_j = b in least squares; s is the depth along the anchor ray (z = s).
    Eigen::Matrix<double, 3, 2> A;
    A << ray_i, -ray_j;
    const Eigen::Matrix2d AtA = A.transpose() * A;
    if (std::abs(AtA.determinant()) < 1e-12) continue;
    const Eigen::Vector2d su = AtA.inverse() * (A.transpose() * b);
    if (su.x() <= 0.0 || su.y() <= 0.0) continue;
    // Parallax angle guard: below ~1° the depth is noise.
    const double cos_par = ray_i.normalized().dot(ray_j.normalized());
    if (cos_par > std::cos(1.0 * M_PI / 180.0)) continue;
    if (b.norm() > best_baseline) {
      best_baseline = b.norm();
      best_depth = su.x();
    }
  }
  if (best_depth < 0.1 || best_depth > 60.0) return false;
  lm.inverse_depth = 1.0 / best_depth;
  lm.state = LambdaState::free;
  return true;
}

void Estimator::Impl::initializeLandmarks() {
  for (auto& [id, lm] : map_.landmarks()) {
    if (lm.state != LambdaState::unknown) continue;
    applyDepthPolicy(lm);
    if (lm.state == LambdaState::unknown && lm.anchor().depth_m > 0.0 && options_.mode != EstimatorMode::no_depth) {
      // Depth ignored by the policy but available: a good starting value for a free λ.
      lm.inverse_depth = depth_scale_[0] / lm.anchor().depth_m;
      lm.state = LambdaState::free;
    }
    if (lm.state == LambdaState::unknown) triangulate(lm);
  }
}

int Estimator::Impl::countUsableLandmarks(const FrameFeatures& features) const {
  int n = 0;
  for (const TrackedFeature& f : features.features) {
    const auto it = map_.landmarks().find(f.id);
    if (it != map_.landmarks().end() && it->second.state != LambdaState::unknown) ++n;
  }
  return n;
}

// ---- optimization -------------------------------------------------------------------------

AnchoredObservation Estimator::Impl::anchoredObservation(const Landmark& lm, const Keyframe& anchor,
                                                         double td_reference_j_s, const Eigen::Vector2d& xy_j,
                                                         const Eigen::Vector2d& velocity_j) const {
  AnchoredObservation ao;
  ao.xy_i = lm.anchor().xy;
  ao.velocity_i = lm.anchor().velocity;
  ao.xy_j = xy_j;
  ao.velocity_j = velocity_j;
  ao.td_reference_i_s = anchor.td_reference_s;
  ao.td_reference_j_s = td_reference_j_s;
  return ao;
}

void Estimator::Impl::addVisualResiduals(const Landmark& lm, ceres::Problem* problem, ceres::LossFunction* loss,
                                         Marginalizer* marginalizer,
                                         std::vector<std::unique_ptr<ceres::CostFunction>>* keep) {
  const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
  if (anchor == nullptr) return;
  double* lambda = const_cast<double*>(&lm.inverse_depth);
  const auto add = [&](ceres::CostFunction* cost, ceres::LossFunction* l, const std::vector<double*>& blocks) {
    if (problem != nullptr) {
      problem->AddResidualBlock(cost, l, blocks);
    } else {
      keep->emplace_back(cost);
      marginalizer->addResidualBlock(cost, l, blocks);
    }
  };
  if (lm.has_depth_prior) {
    add(new InverseDepthPrior(lm.anchor().depth_m, options_.depth_noise.sigmaInverseDepth(lm.anchor().depth_m)),
        nullptr, {lambda, const_cast<double*>(depth_scale_)});
  }
  double* pose_i = const_cast<double*>(anchor->pose);
  for (size_t k = 1; k < lm.observations.size(); ++k) {
    const LandmarkObservation& o = lm.observations[k];
    const Keyframe* kf = keyframeById(o.keyframe_id);
    if (kf == nullptr) continue;
    const AnchoredObservation ao = anchoredObservation(lm, *anchor, kf->td_reference_s, o.xy, o.velocity);
    double* pose_j = const_cast<double*>(kf->pose);
    if (useDepthEdges() && o.depth_m > 0.0) {
      addDepthEdge(ao, o.depth_m, loss, {pose_i, pose_j, lambda, td_, extrinsic_}, add);
    } else {
      add(new ReprojectionFactor(ao, sigma_normalized_), loss, {pose_i, pose_j, lambda, td_, extrinsic_});
    }
  }
}

void Estimator::Impl::optimizeWindow(int max_iterations, EstimatorTiming* timing) {
  const auto t0 = Clock::now();
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::CauchyLoss loss(options_.robust_loss_scale);
  const Eigen::Vector3d g = gravityVector(options_.g_norm);

  for (auto& kf : window_) {
    problem.AddParameterBlock(kf->pose, kPoseSize, &pose_manifold_);
    problem.AddParameterBlock(kf->speed_bias, kSpeedBiasSize);
  }
  problem.AddParameterBlock(td_, 1);
  if (!options_.estimate_td) problem.SetParameterBlockConstant(td_);
  problem.AddParameterBlock(extrinsic_, kPoseSize, &pose_manifold_);
  if (options_.estimate_extrinsic) {
    // The calibration's prior, in every solve and never marginalized: what the prior_ carries
    // of the extrinsic is only what the marginalized measurements said.
    problem.AddResidualBlock(new PosePrior(T_b_c_calibration_, options_.extrinsic_sigma_m,
                                           options_.extrinsic_sigma_deg * M_PI / 180.0),
                             nullptr, extrinsic_);
  } else {
    problem.SetParameterBlockConstant(extrinsic_);
  }
  problem.AddParameterBlock(depth_scale_, 1);
  if (options_.depthScaleEstimated()) {
    // As the extrinsic's: in every solve, never marginalized.
    problem.AddResidualBlock(new ScalarPrior(1.0, options_.depth_scale_sigma), nullptr, depth_scale_);
  } else {
    problem.SetParameterBlockConstant(depth_scale_);
  }
  if (!prior_) problem.SetParameterBlockConstant(window_.front()->pose);  // gauge

  if (prior_) problem.AddResidualBlock(new MarginalizationFactor(prior_), nullptr, prior_->blocks);
  for (size_t k = 1; k < window_.size(); ++k) {
    Keyframe& a = *window_[k - 1];
    Keyframe& b = *window_[k];
    if (!b.preint || b.preint->deltaTime() > kMaxImuFactorInterval_s) continue;
    const NavState sa = a.state();
    if ((sa.accel_bias - b.preint->linearizationAccelBias()).norm() > options_.repropagate_accel_bias ||
        (sa.gyro_bias - b.preint->linearizationGyroBias()).norm() > options_.repropagate_gyro_bias) {
      b.preint->repropagate(sa.accel_bias, sa.gyro_bias);
    }
    problem.AddResidualBlock(new ImuFactor(b.preint, g), nullptr, a.pose, a.speed_bias, b.pose, b.speed_bias);
  }
  for (auto& [id, lm] : map_.landmarks()) {
    if (lm.state == LambdaState::unknown || lm.observations.size() < 2) continue;
    problem.AddParameterBlock(&lm.inverse_depth, 1);
    addVisualResiduals(lm, &problem, &loss, nullptr, nullptr);
    if (lm.state == LambdaState::fixed) problem.SetParameterBlockConstant(&lm.inverse_depth);
  }
  bool anchored_to_map = prior_anchored_to_map_;
  for (auto& kf : window_) {
    for (const Keyframe::MapObservation& m : kf->map_observations) {
      problem.AddResidualBlock(new MapPointFactor(m.p_w, m.xy, sigma_normalized_), &loss, kf->pose, extrinsic_);
      anchored_to_map = true;
    }
  }

  const Eigen::Vector3d p0_before(posePosition(window_.front()->pose));
  const Eigen::Quaterniond q0_before(poseRotation(window_.front()->pose));
  const bool soft_gauge = options_.hold_window_gauge && options_.window_gauge_sigma_m > 0.0;
  if (prior_ && anchored_to_map) {
    problem.AddResidualBlock(new HeadingPositionPrior(window_.front()->T_w_b(), options_.map_gauge_sigma_m,
                                                      options_.map_gauge_sigma_deg * M_PI / 180.0),
                             nullptr, window_.front()->pose);
  } else if (prior_ && soft_gauge) {
    problem.AddResidualBlock(new HeadingPositionPrior(window_.front()->T_w_b(), options_.window_gauge_sigma_m,
                                                      options_.window_gauge_sigma_deg * M_PI / 180.0),
                             nullptr, window_.front()->pose);
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.trust_region_strategy_type = options_.levenberg_marquardt ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  so.max_num_iterations = max_iterations;
  so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = options_.num_threads;
  // No explicit elimination ordering: Ceres' own (stable in insertion order) eliminates the
  // landmarks just as well, while a ParameterBlockOrdering sorts each group by address, which
  // made the rounding, and through the outlier decisions the trajectory, differ run to run.
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  ++stats_.window_solves;
  if (options_.estimate_extrinsic) {
    T_b_c_ = Transform(Eigen::Quaterniond(poseRotation(extrinsic_)), Eigen::Vector3d(posePosition(extrinsic_)));
  }
  if (summary.termination_type == ceres::NO_CONVERGENCE) ++stats_.window_solves_unconverged;

  // Gauge: position and yaw of the oldest keyframe are unobservable; undo their drift so the
  // window does not wander along the prior's null space. Unless the map observes them.
  if (prior_ && !anchored_to_map && options_.hold_window_gauge && !soft_gauge) {
    const Eigen::Vector3d p0_after(posePosition(window_.front()->pose));
    const Eigen::Quaterniond q0_after(poseRotation(window_.front()->pose));
    const double psi = headingChange(q0_before, q0_after);
    ++stats_.gauge_holds;
    stats_.gauge_hold_shift_m += (p0_after - p0_before).norm();
    stats_.gauge_hold_turn_rad += psi;
    const Eigen::Quaterniond dyaw(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
    if (std::abs(psi) > 1e-9 || (p0_before - p0_after).norm() > 1e-9) {
      for (auto& kf : window_) {
        NavState s = kf->state();
        s.p_w_b = dyaw * (s.p_w_b - p0_after) + p0_before;
        s.q_w_b = dyaw * s.q_w_b;
        s.v_w_b = dyaw * s.v_w_b;
        kf->setState(s);
      }
    }
  }
  timing->optimization_ms += msSince(t0);
}

void Estimator::Impl::rejectOutliers(KeptReprojections* kept) {
  std::vector<uint64_t> bad;
  const double f = camera_.focalLength();
  const double max_err = 3.0 * pixel_sigma_px_ / f * 1.5;  // ≈ 4.5σ
  std::vector<double> errors_px;  // this landmark's, for `kept`
  for (auto& [id, lm] : map_.landmarks()) {
    if (lm.state == LambdaState::unknown) continue;
    if (!(lm.inverse_depth > 1.0 / 100.0) || lm.inverse_depth > 1.0 / 0.05) {
      bad.push_back(id);
      continue;
    }
    const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
    if (anchor == nullptr) continue;
    const Transform T_w_ci = T_w_c(*anchor);
    const Eigen::Vector3d P_w =
        T_w_ci * (Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0) / lm.inverse_depth);
    double sum = 0.0;
    int n = 0;
    errors_px.clear();
    for (size_t k = 1; k < lm.observations.size(); ++k) {
      const Keyframe* kf = keyframeById(lm.observations[k].keyframe_id);
      if (kf == nullptr) continue;
      const Eigen::Vector3d P_c = T_w_c(*kf).inverse() * P_w;
      if (P_c.z() <= 0.0) {
        sum += 1e3;
      } else {
        const Eigen::Vector2d e = P_c.head<2>() / P_c.z() - lm.observations[k].xy;
        sum += e.norm();
        errors_px.push_back(f * std::abs(e.x()));
        errors_px.push_back(f * std::abs(e.y()));
      }
      ++n;
    }
    if (n > 0 && sum / n > max_err) {
      bad.push_back(id);
    } else if (kept != nullptr && lm.observations.size() >= 2) {
      kept->abs_errors_px.insert(kept->abs_errors_px.end(), errors_px.begin(), errors_px.end());
      if (lm.state == LambdaState::free) ++kept->free_lambdas;
      if (n > 0) ++kept->multi_view_inliers;
    }
  }
  if (kept != nullptr) kept->rejected = static_cast<int>(bad.size());
  for (uint64_t id : bad) map_.erase(id);
}

// The image noise the window's tracks show: the robust spread (1.4826 · median |e|) of the
// reprojection errors at the solution (those of the landmarks rejectOutliers kept), per axis,
// corrected for the degrees of freedom the solution absorbed (free inverse depths, poses),
// smoothed over keyframes. A diagnostic of the measurement model: rendered images track to a
// few tenths of a pixel, against the σ_τ of 1.5 px the paper (and pixel_sigma_px) assumes for
// real ones.
void Estimator::Impl::measureImageNoise(KeptReprojections& kept) {
  std::vector<double>& errors = kept.abs_errors_px;
  const double n = static_cast<double>(errors.size());
  const double absorbed = kept.free_lambdas + 6.0 * (static_cast<double>(window_.size()) - 1.0);
  if (errors.size() < 100 || absorbed >= 0.5 * n) return;
  auto mid = errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2);
  std::nth_element(errors.begin(), mid, errors.end());
  const double measured = 1.4826 * *mid * std::sqrt(n / (n - absorbed));
  double& smoothed = stats_.measured_pixel_sigma_px;
  smoothed = smoothed > 0.0 ? smoothed + 0.2 * (measured - smoothed) : measured;
  if (options_.adapt_pixel_sigma && smoothed > options_.pixel_sigma_px) {
    pixel_sigma_px_ = smoothed;
    sigma_normalized_ = smoothed / camera_.focalLength();
  } else {
    pixel_sigma_px_ = options_.pixel_sigma_px;
    sigma_normalized_ = options_.pixel_sigma_px / camera_.focalLength();
  }
}

// The window's position and heading are the gauge: a shift t and a turn ψ about the vertical
// move every keyframe by δp = t + ψ ẑ × p, δθ = ψ Rᵀẑ (right perturbation), δv = ψ ẑ × v and
// leave the biases, inverse depths, t_d and T_b_c as they are. At the values the prior was
// linearized at, these are its four gauge directions.
void Estimator::Impl::projectGaugeOutOfPrior(LinearizedPrior& prior) const {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(prior.tangentSize(), 4);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  for (size_t k = 0; k < prior.blocks.size(); ++k) {
    const double* block = prior.blocks[k];
    const int col = prior.tangent_offsets[k];
    for (const auto& kf : window_) {
      if (block == kf->pose) {
        const Eigen::Vector3d p(posePosition(block));
        const Eigen::Quaterniond q(poseRotation(block));
        N.block<3, 3>(col, 0).setIdentity();
        N.block<3, 1>(col, 3) = z.cross(p);
        N.block<3, 1>(col + 3, 3) = q.conjugate() * z;
      } else if (block == kf->speed_bias) {
        N.block<3, 1>(col, 3) = z.cross(Eigen::Vector3d(block[0], block[1], block[2]));
      }
    }
  }
  projectOutOfPrior(&prior, N);
}

void Estimator::Impl::marginalizeOldest() {
  Keyframe& k0 = *window_.front();
  Keyframe& k1 = *window_[1];
  Marginalizer marginalizer;
  std::vector<std::unique_ptr<ceres::CostFunction>> keep;
  ceres::CauchyLoss loss(options_.robust_loss_scale);
  std::set<const double*> marg = {k0.pose, k0.speed_bias};
  std::set<const double*> constant;
  if (!options_.estimate_td) constant.insert(td_);
  if (!options_.estimate_extrinsic) constant.insert(extrinsic_);
  if (!options_.depthScaleEstimated()) constant.insert(depth_scale_);
  if (prior_) {
    keep.emplace_back(new MarginalizationFactor(prior_));
    marginalizer.addResidualBlock(keep.back().get(), nullptr, prior_->blocks);
  }
  if (k1.preint && k1.preint->deltaTime() <= kMaxImuFactorInterval_s) {
    keep.emplace_back(new ImuFactor(k1.preint, gravityVector(options_.g_norm)));
    marginalizer.addResidualBlock(keep.back().get(), nullptr, {k0.pose, k0.speed_bias, k1.pose, k1.speed_bias});
  }
  for (auto& [id, lm] : map_.landmarks()) {
    if (lm.state == LambdaState::unknown || lm.anchorKeyframe() != k0.id || lm.observations.size() < 2) continue;
    // A landmark that stays usable after re-anchoring (two observations or more left) brings
    // its later observations back into the window; in the prior as well, they count twice.
    if (!options_.marginalize_continuing_landmarks && lm.observations.size() >= 3) continue;
    addVisualResiduals(lm, nullptr, &loss, &marginalizer, &keep);
    if (lm.state == LambdaState::fixed) {
      constant.insert(&lm.inverse_depth);
    } else {
      marg.insert(&lm.inverse_depth);
    }
  }
  for (const Keyframe::MapObservation& m : k0.map_observations) {
    keep.emplace_back(new MapPointFactor(m.p_w, m.xy, sigma_normalized_));
    marginalizer.addResidualBlock(keep.back().get(), &loss, {k0.pose, extrinsic_});
    prior_anchored_to_map_ = true;
  }
  prior_ = marginalizer.marginalize(marg, constant);
  if (prior_ && !prior_anchored_to_map_ && options_.project_prior_gauge) projectGaugeOutOfPrior(*prior_);
  const bool settled = 1e-9 * static_cast<double>(k0.t_ns - session_start_t_ns_) >= options_.map_settle_s;
  if (options_.reuse_map && settled && keyframe_map_.add(storedKeyframe(k0))) {
    stats_.map_keyframes = static_cast<int64_t>(keyframe_map_.size());
    stats_.map_points = static_cast<int64_t>(keyframe_map_.numPoints());
  }

  // Re-anchor the landmarks of k0 at their next keyframe, carrying the current estimate.
  const Transform T_w_c0 = T_w_c(k0);
  map_.removeKeyframe(k0.id, [&](Landmark& lm) {
    const LandmarkObservation& next = lm.observations[1];
    const Keyframe* kf = keyframeById(next.keyframe_id);
    const bool had_estimate = lm.state != LambdaState::unknown && lm.inverse_depth > 0.0;
    lm.state = LambdaState::unknown;
    lm.has_depth_prior = false;
    if (kf == nullptr) return;
    if (had_estimate) {
      const Eigen::Vector3d P_w =
          T_w_c0 * (Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0) / lm.inverse_depth);
      const Eigen::Vector3d P_c = T_w_c(*kf).inverse() * P_w;
      if (P_c.z() > 0.05) {
        lm.inverse_depth = 1.0 / P_c.z();
        lm.state = LambdaState::free;
      }
    }
  });
  // The landmarks now anchored at k1 get the depth policy of their new anchor.
  window_.pop_front();
  window_.front()->preint.reset();
  for (auto& [id, lm] : map_.landmarks()) {
    if (lm.anchorKeyframe() != window_.front()->id) continue;
    if (lm.anchor().depth_m > 0.0) applyDepthPolicy(lm);
  }
}

// ---- map reuse ----------------------------------------------------------------------------

// Describes the keyframe's features in the image just tracked, every patch turned to the
// direction of gravity in the image (estimated attitude), so that a return to the place under
// another roll matches.
void Estimator::Impl::describeKeyframe(Keyframe& kf, const FrameFeatures& features) {
  const cv::Mat& grey = tracker_.lastGreyImage();
  if (grey.empty()) return;
  const Eigen::Quaterniond q_c_w = (kf.T_w_b() * T_b_c_).rotation().conjugate();
  const Eigen::Vector3d down_c = q_c_w * Eigen::Vector3d(0.0, 0.0, -1.0);
  const double angle_deg = std::atan2(down_c.y(), down_c.x()) * 180.0 / M_PI;
  std::vector<Eigen::Vector2d> uv;
  uv.reserve(features.features.size());
  for (const TrackedFeature& f : features.features) uv.push_back(f.uv);
  const std::vector<DescribedPixel> described = describePixels(grey, uv, angle_deg);
  kf.described.clear();
  kf.described.reserve(described.size());
  for (const DescribedPixel& d : described) {
    const TrackedFeature& f = features.features[d.index];
    kf.described.push_back({f.id, f.uv, f.xy, d.descriptor});
  }
}

// Matches a keyframe, at its estimated pose, to the stored keyframes; the landmarks the match
// confirms are observed by this keyframe from the next window solve on, and go into the prior
// with it.
void Estimator::Impl::matchToMap(Keyframe& kf) {
  if (kf.described.empty() || keyframe_map_.size() == 0) return;
  std::unordered_set<uint64_t> live;
  live.reserve(map_.landmarks().size());
  for (const auto& [id, lm] : map_.landmarks()) live.insert(id);
  // The map is in the output frame (world_from_session_ · session frame), so that it outlives
  // a reset: a re-initialized session is tied back to it.
  const MapQueryResult r = keyframe_map_.query(world_from_session_ * T_w_c(kf), kf.t_ns, kf.described, live);
  if (r.candidates > 0) ++stats_.map_queries;
  if (r.inliers.empty()) return;
  ++stats_.map_recognitions;
  stats_.map_matches += static_cast<int64_t>(r.inliers.size());
  kf.map_observations.clear();
  const Transform session_from_world = world_from_session_.inverse();
  for (const MapMatch& m : r.inliers) {
    kf.map_observations.push_back({session_from_world * m.p_w, kf.described[m.feature].xy});
  }
}

// The keyframe as the map keeps it: the world points of its landmarks that the window
// estimated well (depth fixed, a depth prior, or three observations or more), with the
// descriptors of its features.
StoredKeyframe Estimator::Impl::storedKeyframe(const Keyframe& kf) const {
  StoredKeyframe s;
  s.t_ns = kf.t_ns;
  s.T_w_c = world_from_session_ * T_w_c(kf);  // output frame
  s.points.reserve(kf.described.size());
  for (const MapQueryFeature& f : kf.described) {
    const Landmark* lm = map_.find(f.track_id);
    if (lm == nullptr || lm->state == LambdaState::unknown || lm->anchorKeyframe() != kf.id) continue;
    if (lm->state != LambdaState::fixed && !lm->has_depth_prior && lm->observations.size() < 3) continue;
    const double z = 1.0 / lm->inverse_depth;
    if (!(z >= options_.min_depth_m && z <= options_.max_depth_m)) continue;
    MapPoint p;
    p.p_w = s.T_w_c * (Eigen::Vector3d(lm->anchor().xy.x(), lm->anchor().xy.y(), 1.0) * z);
    p.descriptor = f.descriptor;
    p.track_id = f.track_id;
    s.points.push_back(p);
  }
  return s;
}

double Estimator::Impl::imuChi2PerDof() const {
  const Eigen::Vector3d g = gravityVector(options_.g_norm);
  double chi2 = 0.0;
  int factors = 0;
  for (size_t k = 1; k < window_.size(); ++k) {
    const Keyframe& a = *window_[k - 1];
    const Keyframe& b = *window_[k];
    if (!b.preint || b.preint->deltaTime() > kMaxImuFactorInterval_s) continue;
    const ImuFactor factor(b.preint, g);
    const double* blocks[4] = {a.pose, a.speed_bias, b.pose, b.speed_bias};
    Eigen::Matrix<double, 15, 1> r;
    if (!factor.Evaluate(blocks, r.data(), nullptr)) continue;
    chi2 += r.squaredNorm();
    ++factors;
  }
  return factors > 0 ? chi2 / (15.0 * factors) : 0.0;
}

std::string Estimator::Impl::detectFailure() const {
  const NavState s = window_.back()->state();
  std::ostringstream os;
  if (s.accel_bias.norm() > options_.max_accel_bias) os << "accelerometer bias " << s.accel_bias.norm() << " m/s²";
  if (s.gyro_bias.norm() > options_.max_gyro_bias) os << "gyroscope bias " << s.gyro_bias.norm() << " rad/s";
  if (s.v_w_b.norm() > options_.max_speed) os << "speed " << s.v_w_b.norm() << " m/s";
  if (window_.size() >= 2) {
    const NavState p = window_[window_.size() - 2]->state();
    const double jump = (s.p_w_b - p.p_w_b).norm();
    const double turn = rotationAngle(s.q_w_b, p.q_w_b) * 180.0 / M_PI;
    if (jump > options_.max_keyframe_jump_m) os << "position jump " << jump << " m";
    if (turn > options_.max_keyframe_jump_deg) os << "rotation jump " << turn << " deg";
  }
  if (!s.p_w_b.allFinite() || !s.q_w_b.coeffs().allFinite()) os << "non-finite state";
  if (options_.estimate_extrinsic) {
    // Five sigmas of the calibration's prior: the online extrinsic has run away.
    const double moved_m = (T_b_c_.translation() - T_b_c_calibration_.translation()).norm();
    const double turned_deg = rotationAngle(T_b_c_.rotation(), T_b_c_calibration_.rotation()) * 180.0 / M_PI;
    if (moved_m > 5.0 * options_.extrinsic_sigma_m || turned_deg > 5.0 * options_.extrinsic_sigma_deg) {
      os << "extrinsic estimate " << 1e3 * moved_m << " mm and " << turned_deg << " deg from the calibration";
    }
  }
  if (options_.depthScaleEstimated() && std::abs(depth_scale_[0] - 1.0) > 5.0 * options_.depth_scale_sigma) {
    os << "depth scale estimate " << depth_scale_[0];
  }
  return os.str();
}

NavState Estimator::Impl::refineFrame(const FrameFeatures& features, const NavState& predicted,
                                      const std::shared_ptr<Preintegration>& preint, int* num_used) {
  Keyframe& last = *window_.back();
  double pose[kPoseSize];
  double sb[kSpeedBiasSize];
  packState(predicted, pose, sb);
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::CauchyLoss loss(options_.robust_loss_scale);
  problem.AddParameterBlock(pose, kPoseSize, &pose_manifold_);
  problem.AddParameterBlock(sb, kSpeedBiasSize);
  problem.AddParameterBlock(last.pose, kPoseSize, &pose_manifold_);
  problem.AddParameterBlock(last.speed_bias, kSpeedBiasSize);
  problem.SetParameterBlockConstant(last.pose);
  problem.SetParameterBlockConstant(last.speed_bias);
  problem.AddResidualBlock(new ImuFactor(preint, gravityVector(options_.g_norm)), nullptr, last.pose, last.speed_bias,
                           pose, sb);
  problem.AddParameterBlock(td_, 1);
  problem.SetParameterBlockConstant(td_);
  problem.AddParameterBlock(extrinsic_, kPoseSize, &pose_manifold_);
  problem.SetParameterBlockConstant(extrinsic_);
  problem.AddParameterBlock(depth_scale_, 1);
  problem.SetParameterBlockConstant(depth_scale_);
  int used = 0;
  for (const TrackedFeature& f : features.features) {
    Landmark* lm = map_.find(f.id);
    if (lm == nullptr || lm->state == LambdaState::unknown) continue;
    const Keyframe* anchor = keyframeById(lm->anchorKeyframe());
    if (anchor == nullptr) continue;
    // This frame's state was placed with the current t_d.
    const AnchoredObservation ao = anchoredObservation(*lm, *anchor, td_[0], f.xy, f.velocity_xy_s);
    double* pose_i = const_cast<double*>(anchor->pose);
    problem.AddParameterBlock(pose_i, kPoseSize, &pose_manifold_);
    problem.SetParameterBlockConstant(pose_i);
    problem.AddParameterBlock(&lm->inverse_depth, 1);
    problem.SetParameterBlockConstant(&lm->inverse_depth);
    const bool depth = useDepthEdges() && depthInRange(f.depth_m, options_);
    if (depth) {
      addDepthEdge(ao, f.depth_m, &loss, {pose_i, pose, &lm->inverse_depth, td_, extrinsic_},
                   [&](ceres::CostFunction* cost, ceres::LossFunction* l, const std::vector<double*>& blocks) {
                     problem.AddResidualBlock(cost, l, blocks);
                   });
    } else {
      problem.AddResidualBlock(new ReprojectionFactor(ao, sigma_normalized_), &loss, pose_i, pose,
                               &lm->inverse_depth, td_, extrinsic_);
    }
    ++used;
  }
  *num_used = used;
  if (used < options_.min_tracked_landmarks) return predicted;
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 4;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  NavState out = unpackState(pose, sb, predicted.t_ns);
  if (!out.p_w_b.allFinite() || (out.p_w_b - predicted.p_w_b).norm() > 0.5) return predicted;
  return out;
}

// ---- initialization -----------------------------------------------------------------------

// After a re-initialization: the new session's oldest keyframe takes the position and heading
// dead-reckoned to its time from the last output, so the output continues in one frame.
void Estimator::Impl::tieToPreviousSession() {
  if (!has_continuity_anchor_) return;
  const Keyframe& kf = *window_.front();
  const NavState anchor = kf.dead_reckoned.value_or(continuity_anchor_);
  const NavState s = kf.state();
  const double psi = headingChange(anchor.q_w_b, s.q_w_b);
  const Eigen::Quaterniond R(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
  world_from_session_ = Transform(R, anchor.p_w_b - R * s.p_w_b);
  has_continuity_anchor_ = false;
}

std::optional<CameraMotionFit> Estimator::Impl::cameraMotionSince(int64_t since_ns,
                                                                  const FrameFeatures& features,
                                                                  Eigen::Quaterniond* q_b0_b1_gyro,
                                                                  double* seconds) const {
  const auto first = std::find_if(recent_tracks_.begin(), recent_tracks_.end(),
                                  [&](const auto& frame) { return frame.first >= since_ns; });
  if (first == recent_tracks_.end() || first->first >= recent_tracks_.back().first) return std::nullopt;
  // The raw gyro's rotation between the two frames: the bias is what is unknown here.
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const int64_t t1 = recent_tracks_.back().first;
  for (size_t k = 1; k < recent_imu_.size(); ++k) {
    const int64_t a = std::max(recent_imu_[k - 1].t_ns, first->first);
    const int64_t b = std::min(recent_imu_[k].t_ns, t1);
    if (b > a) q = q * expQuaternion(recent_imu_[k - 1].gyro * (1e-9 * static_cast<double>(b - a)));
  }
  *q_b0_b1_gyro = q;
  *seconds = 1e-9 * static_cast<double>(t1 - first->first);
  std::vector<StillnessTrack> tracks;
  for (const TrackedFeature& f : features.features) {
    const auto it = first->second.find(f.id);
    if (it == first->second.end()) continue;
    tracks.push_back({it->second.xy, it->second.depth_m, f.xy});
  }
  const Eigen::Quaterniond q_bc = T_b_c_.rotation();
  const Eigen::Matrix3d R_c1_c0_gyro = (q_bc.conjugate() * q.conjugate() * q_bc).toRotationMatrix();
  const CameraMotionFit fit = fitCameraMotion(tracks, R_c1_c0_gyro,
                                              options_.static_init.gyro_bias_std_radps * std::max(*seconds, 1e-3),
                                              camera_.focalLength());
  if (!fit.ok) return std::nullopt;
  return fit;
}

// Static start (RGB-D only): the IMU has been still for StaticInitOptions::window_s up to this
// frame and the images confirm it (their translation), so gravity gives roll and pitch, the
// raw gyro's turn beyond the images' the gyro bias, v = 0; the depth of this single frame makes
// its landmarks metric at once. No parallax needed.
bool Estimator::Impl::tryStaticInitialize(const FrameFeatures& features, int64_t t_state,
                                          const std::shared_ptr<Preintegration>& preint, std::string* why) {
  std::vector<ImuSample> samples(recent_imu_.begin(), recent_imu_.end());
  const StaticInitOptions so = options_.staticInitOptions();
  const StaticInitResult r = initializeStatic(samples, so);
  if (!r.ok) {
    *why = "static start: " + r.message;
    return false;
  }
  if (std::abs(static_cast<double>(r.end_ns - t_state)) > 0.05e9) {
    *why = "static start: the still segment ended before this frame";
    return false;
  }
  // The IMU is still; are the images? A cart pushed at a steady 0.4 m/s is as still as a
  // table to the IMU, and a hand at rest turns by degrees a second, which the IMU's mean rate
  // then takes for gyro bias.
  Eigen::Quaterniond q_b0_b1_gyro;
  double seconds = 0.0;
  const std::optional<CameraMotionFit> motion = cameraMotionSince(r.start_ns, features, &q_b0_b1_gyro, &seconds);
  if (!motion) {
    *why = "static start: too few tracks with depth span the still segment";
    return false;
  }
  if (motion->t_c1_c0.norm() > so.max_image_translation_m) {
    *why = "static start: the images moved " + std::to_string(motion->t_c1_c0.norm()) + " m in " +
           std::to_string(seconds) + " s of still IMU (constant velocity, not rest)";
    return false;
  }
  NavState x = r.state;
  if (seconds > 0.2) {
    // The gyro bias: what the raw gyro turned beyond the images' rotation, per second.
    const Eigen::Quaterniond q_bc = T_b_c_.rotation();
    const Eigen::Quaterniond q_b0_b1_images =
        q_bc * Eigen::Quaterniond(motion->R_c1_c0).conjugate() * q_bc.conjugate();
    x.gyro_bias = logQuaternion(q_b0_b1_images.conjugate() * q_b0_b1_gyro) / seconds;
  }
  window_.clear();
  map_.clear();
  prior_.reset();
  prior_anchored_to_map_ = false;
  x.t_ns = t_state;
  addKeyframe(features, t_state, x, preint);
  closeKeyframeInterval(t_state);
  selector_.reset();
  selector_.decide(features, nullptr);  // this frame is the keyframe parallax is measured from
  initializeLandmarks();
  if (countUsableLandmarks(features) < options_.min_tracked_landmarks) {
    *why = "static start: too few features with depth";
    window_.clear();
    map_.clear();
    return false;
  }
  return true;
}

bool Estimator::Impl::tryInitialize(std::string* why) {
  // The initializer's input: the window's keyframes with their features, and the IMU between them.
  std::vector<InitKeyframe> keyframes(window_.size());
  std::vector<Preintegration> preints;
  for (size_t k = 0; k < window_.size(); ++k) {
    keyframes[k].t_ns = window_[k]->t_ns;
    if (k > 0) preints.push_back(*window_[k]->preint);
  }
  for (const auto& [id, lm] : map_.landmarks()) {
    for (const LandmarkObservation& o : lm.observations) {
      for (size_t k = 0; k < window_.size(); ++k) {
        if (window_[k]->id != o.keyframe_id) continue;
        FeatureObservation fo;
        fo.id = id;
        fo.xy = o.xy;
        fo.depth_m = o.depth_m;
        keyframes[k].features.push_back(fo);
      }
    }
  }
  InitializerOptions io;
  io.sfm.focal_length_px = camera_.focalLength();
  io.sfm.min_parallax_px = options_.init_min_parallax_px;
  io.sfm.pixel_sigma_px = options_.pixel_sigma_px;
  io.sfm.depth_noise = options_.depth_noise;
  io.alignment.g_norm = options_.g_norm;
  io.alignment.max_gravity_tilt_std_deg = options_.init_max_gravity_tilt_std_deg;
  HybridPnPOptions hopt;
  hopt.focal_length_px = camera_.focalLength();
  hopt.pixel_sigma_px = options_.pixel_sigma_px;
  hopt.depth_noise = options_.depth_noise;
  EpnpRansacOptions eopt;
  eopt.focal_length_px = camera_.focalLength();
  const HybridPnP hpnp(hopt);
  const EpnpRansac epnp(eopt);
  const RelativePoseSolver& solver =
      options_.mode == EstimatorMode::epnp_init ? static_cast<const RelativePoseSolver&>(epnp) : hpnp;
  const InitializationResult init = initializeVisualInertial(keyframes, preints, T_b_c_, solver, io);
  if (!init.ok) {
    *why = init.message;
    return false;
  }
  for (size_t k = 0; k < window_.size(); ++k) window_[k]->setState(init.states[k]);
  // The keyframes' preintegrations relinearized at the estimated biases.
  for (size_t k = 1; k < window_.size(); ++k) {
    window_[k]->preint->repropagate(init.states[k - 1].accel_bias, init.states[k - 1].gyro_bias);
  }
  // Landmarks: the depth policy where the anchor has depth, else the SfM point.
  for (auto& [id, lm] : map_.landmarks()) {
    lm.state = LambdaState::unknown;
    lm.has_depth_prior = false;
    applyDepthPolicy(lm);
    if (lm.state != LambdaState::unknown) continue;
    const auto p = init.points_w.find(id);
    const Keyframe* anchor = keyframeById(lm.anchorKeyframe());
    if (p == init.points_w.end() || anchor == nullptr) continue;
    const Eigen::Vector3d P_c = T_w_c(*anchor).inverse() * p->second;
    if (P_c.z() > 0.1) {
      lm.inverse_depth = 1.0 / P_c.z();
      lm.state = LambdaState::free;
    }
  }
  initializeLandmarks();
  return true;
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
