// rgbdvio::Estimator: the tightly-coupled RGB-D-inertial sliding-window estimator (paper
// section V). Synchronous and deterministic: feed IMU samples and frames in time order, get a
// result per frame. No Ceres or OpenCV internals in this header.
#pragma once

#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/io/rgbd_frame.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rgbdvio {

enum class EstimatorStatus {
  initializing,  ///< collecting keyframes / initialization not yet accepted
  ok,            ///< tracking with vision and depth
  degraded_vio,  ///< tracking with vision but no depth (monocular VIO)
  imu_only,      ///< no usable vision: IMU propagation from the last good state
  lost,          ///< reset after a failure; re-initializing
};

const char* toString(EstimatorStatus status);

/// Wall-clock time of each stage of one addFrame() call, milliseconds.
struct EstimatorTiming {
  double frontend_ms = 0.0;
  double init_ms = 0.0;
  double optimization_ms = 0.0;  ///< keyframe window optimization
  double marginalization_ms = 0.0;
  double refinement_ms = 0.0;  ///< non-keyframe motion-only refinement
  double map_ms = 0.0;         ///< map reuse: describing the keyframe and matching it to the map
  double total_ms = 0.0;
};

/// The estimator's answer for one frame.
struct EstimatorResult {
  int64_t t_ns = 0;
  EstimatorStatus status = EstimatorStatus::initializing;
  bool has_pose = false;  ///< false while initializing
  NavState state;         ///< body state in W (gravity along −z) at t_ns
  bool is_keyframe = false;
  int num_features = 0;  ///< tracked by the front end in this frame
  int num_features_with_depth = 0;
  int num_landmarks = 0;  ///< landmarks in the window with an estimate
  double td_s = 0.0;      ///< current time offset estimate
  Transform T_b_c;        ///< camera → body extrinsic in force (the online estimate with estimate_extrinsic)
  double depth_scale = 1.0;  ///< the depth camera's scale in force (reading / true depth; estimate_depth_scale)
  /// After a keyframe's solve: the window's IMU residuals, whitened, squared and averaged per
  /// degree of freedom (about 1 when the motion agrees with the IMU's noise model; 0 on other
  /// frames). A diagnostic of the IMU's weight against vision, in rgbdvio_run --timing-csv.
  double imu_chi2 = 0.0;
  /// After a keyframe's solve, its outlier test (0 on other frames): landmarks seen from two
  /// keyframes or more that agree with the window, of them those whose λ is free (not fixed
  /// by a depth reading), the landmarks removed as outliers, of them those whose λ the depth
  /// fixed, and σ_τ in force (pixels). A window that keeps only free λ while it rejects the
  /// fixed ones follows a motion the depth contradicts.
  int landmarks_kept = 0;
  int landmarks_kept_free = 0;
  int landmarks_rejected = 0;
  int landmarks_rejected_fixed = 0;
  double sigma_tau_px = 0.0;
  double kappa_s = 0.0;  ///< κ in force after the keyframe's solve (EstimatorStats::pixel_sigma_per_speed_s)
  EstimatorTiming timing;
  std::string message;  ///< why a reset happened, why initialization failed, what was skipped
};

/// Counters over the whole run.
struct EstimatorStats {
  int64_t frames = 0;
  int64_t keyframes = 0;
  int64_t resets = 0;
  int64_t init_attempts = 0;
  int64_t imu_rejected = 0;      ///< samples refused (NaN, duplicate, out of order)
  int64_t imu_late = 0;          ///< samples before the last frame's state time (t_d > 0)
  int64_t frames_rejected = 0;   ///< frames refused (empty, out of order, wrong size)
  int64_t frames_in_imu_gap = 0; ///< frames placed by vision across an IMU gap (imu_max_gap_s)
  int64_t first_pose_t_ns = -1;  ///< time of the first initialized pose
  int64_t window_solves = 0;              ///< sliding-window optimizations
  int64_t window_solves_unconverged = 0;  ///< of which stopped by max_iterations or max_solver_time_s
  /// Solves after which the window was moved back to hold its gauge (hold_window_gauge), and
  /// what the solves had moved the oldest keyframe by: summed distance, summed (signed) turn.
  int64_t gauge_holds = 0;
  double gauge_hold_shift_m = 0.0;
  double gauge_hold_turn_rad = 0.0;
  /// Image noise σ_τ the window shows (robust spread of its reprojection errors after each
  /// keyframe, smoothed over keyframes), px; 0 before the first.
  double measured_pixel_sigma_px = 0.0;
  /// σ_τ the factors use after the last keyframe, px: the measured noise, not below
  /// EstimatorOptions::pixel_sigma_px (that floor alone without adapt_pixel_sigma).
  double pixel_sigma_px = 0.0;
  /// κ the factors use after the last keyframe, s (EstimatorOptions::pixel_sigma_per_speed_s,
  /// or the measured one with adapt_pixel_sigma_per_speed).
  double pixel_sigma_per_speed_s = 0.0;
  // Map reuse (EstimatorOptions::reuse_map).
  int64_t map_keyframes = 0;              ///< keyframes the map holds now
  int64_t map_points = 0;                 ///< their landmarks
  int64_t map_queries = 0;                ///< keyframes with stored keyframes near enough to search
  int64_t map_recognitions = 0;           ///< keyframes tied to the map
  int64_t map_matches = 0;                ///< map points observed by them, in all
};

/// A landmark of the window and where the estimator puts it.
struct LandmarkEstimate {
  uint64_t id = 0;  ///< the front end's track id (ids start again after a reset)
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  ///< in the output world frame, as EstimatorResult::state
};

class Estimator {
 public:
  /// `T_b_c`: camera → IMU body. Throws ConfigError on invalid options.
  Estimator(const PinholeCamera& camera, const Transform& T_b_c, const EstimatorOptions& options = {});
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Adds one IMU sample (must come before the frames it precedes). Returns the IMU-rate
  /// propagated state once initialized. A bad sample (NaN, duplicate or earlier timestamp) is
  /// refused, counted, and reported in the next result's message; never thrown.
  std::optional<NavState> addImu(const ImuSample& sample);

  /// Processes one frame whose timestamp is on the camera clock (t_imu = t + t_d).
  EstimatorResult addFrame(const RgbdFrame& frame);

  /// Drops all state (the next frames re-initialize).
  void reset();

  /// Called with every frame's features after the front end, before the back end sees them
  /// (t_ns: the frame's stamp plus the t_d in force). A seam for diagnostics: rgbdvio_run
  /// --oracle-tracks replaces them with true projections (eval/oracle_tracks.h). Empty: none.
  using FeatureHook = std::function<void(int64_t t_ns, FrameFeatures& features)>;
  void setFeatureHook(FeatureHook hook);

  const EstimatorStats& stats() const;
  const EstimatorOptions& options() const;

  /// The window's landmarks that have an estimate, in id order, each at its anchor keyframe's
  /// ray scaled by 1/λ. What a viewer or a ROS point cloud draws as the map; one pass over the
  /// window, not for the hot path.
  std::vector<LandmarkEstimate> windowLandmarks() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rgbdvio
