// Options of the sliding-window estimator: the mode (the paper's method and its ablations),
// the window, the depth policy, the solver budget and the failure thresholds.
#pragma once

#include <rgbdvio/estimator/keyframe_map.h>
#include <rgbdvio/factors/depth_noise_model.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/frontend/keyframe_selector.h>
#include <rgbdvio/imu/imu_noise.h>
#include <rgbdvio/init/static_init_options.h>
#include <rgbdvio/io/calibration.h>

#include <string>

namespace rgbdvio {

/// The method and its ablations, one switch each (docs/architecture.md, "Ablation modes").
enum class EstimatorMode {
  rgbdvio,      ///< the paper: near λ from depth, far λ free with a prior, depth edges dr_kj
  fixed_depth,  ///< VINS-RGBD: depth fixes λ where available, no depth residuals
  no_depth,     ///< VINS-Mono-style monocular VIO: depth ignored, scale from the IMU
  epnp_init,    ///< the full method, initialized by 3D-2D EPnP instead of HPnP
};

const char* toString(EstimatorMode mode);
/// "rgbdvio", "fixed_depth", "no_depth" or "epnp_init"; throws ConfigError otherwise.
EstimatorMode parseEstimatorMode(const std::string& name);

/// What an anchor depth measurement does to a landmark's inverse depth λ.
enum class DepthUse {
  fixed,   ///< λ = 1/Z, held constant (VINS-RGBD, and the paper for near landmarks)
  prior,   ///< λ free, with the prior dr_k = (1/Z − λ)/σ_λ
  ignore,  ///< λ free, the depth unused
};

struct EstimatorOptions {
  EstimatorMode mode = EstimatorMode::rgbdvio;
  int window_size = 10;  ///< keyframes in the sliding window (the paper's n)
  /// > 0: the window keeps more than window_size keyframes (up to window_max_size) while those
  /// after its oldest span less than this. A camera that makes keyframes fast (a real one in
  /// fast turns) then keeps a window as long in time as a slower one; 0: window_size decides alone.
  double window_min_span_s = 0.0;
  int window_max_size = 30;  ///< with window_min_span_s: the most keyframes the window holds

  /// The front end, with one default of its own: the template refinement is deferred to the
  /// keyframes (tracker.defer_template_refinement), the only frames that enter the window. It
  /// costs a fifth fewer instructions per frame than refining every frame, and over twenty
  /// sequences not used to tune the defaults the mean ATE was 0.940× (docs/experiments/frontend_tracking.md,
  /// "Refining keyframes only"). FeatureTracker alone still refines every frame.
  FeatureTrackerOptions tracker = [] {
    FeatureTrackerOptions o;
    o.defer_template_refinement = true;
    return o;
  }();
  KeyframeSelectorOptions keyframes;

  // ---- visual measurement model ----
  /// σ_τ, pixels. The paper's 1.5 px was this project's default until the tracks were refined
  /// against their first patch (tracker.refine_against_template): their error no longer grows
  /// along a track, and 1.0 px lowered the suite's mean ATE by a further sixth (0.843×, better on
  /// 8 of 10; docs/experiments/frontend_tracking.md, "Track drift").
  double pixel_sigma_px = 1.0;
  /// The σ_τ in force is max(pixel_sigma_px, the image noise the window's tracks show), in the
  /// factors and the outlier gate alike: pixel_sigma_px is a floor, not a claim about the
  /// camera. Rendered images track to a few tenths of a pixel, below the floor, so it rarely acts on the
  /// simulator; a real Kinect's tracks show 2.3-2.9 px (docs/estimator.md, "Real cameras").
  bool adapt_pixel_sigma = true;
  /// A track's error grows with the image's speed along its motion (motion blur): each visual
  /// factor's bearing has Σ = σ_τ² I + κ² (u̇_i u̇_iᵀ + u̇_j u̇_jᵀ), κ this many seconds and u̇
  /// the image velocity of the anchor's and the observing keyframe's sight (BearingNoise), no
  /// direction below σ_τ. With adapt_pixel_sigma_per_speed, the floor of the measured κ. 0: one
  /// σ_τ for every observation.
  double pixel_sigma_per_speed_s = 0.0;
  /// κ measured online from the window's reprojection errors (TrackNoiseEstimator): σ_τ is then
  /// the noise across the sights' motion, κ the growth along it, pixel_sigma_per_speed_s a floor.
  /// With td_sigma_s it is better than without on fr1_rpy and on rendered sequences (it needs
  /// the prior: a time offset run away in a still start reads as blur; docs/experiments/
  /// real_camera.md, "The time offset in a still start").
  bool adapt_pixel_sigma_per_speed = true;
  /// Rolling-shutter readout time (SensorCalibration::rolling_shutter_tr_s): each track is moved
  /// along its image velocity to the middle row's time (frontend/rolling_shutter.h). 0: off.
  double rolling_shutter_readout_s = 0.0;
  DepthNoiseModel depth_noise;
  /// Depth readings outside [min, max] are ignored, by the estimator and by its front end
  /// (trackerOptions() gives tracker.depth this range; tracker.depth's own is not read).
  double min_depth_m = 0.3;
  double max_depth_m = 5.0;
  /// The paper's near/far split: λ from depth at most this far is `near_depth_use`, farther
  /// `far_depth_use` (mode rgbdvio and epnp_init; fixed_depth fixes every depth).
  double near_depth_m = 3.0;
  DepthUse near_depth_use = DepthUse::fixed;
  DepthUse far_depth_use = DepthUse::prior;
  /// Depth edges dr_kj for observations with depth in non-anchor keyframes (mode rgbdvio).
  bool use_depth_edges = true;
  /// dr_kj with its bearing rows and its inverse-depth row each under its own Cauchy loss (the
  /// depth row's scale depth_edge_loss_scale; RobustDepthEdgeFactor), instead of the paper's one
  /// 3-d factor under one loss, whose weight 1/(1 + s) lets the depth row's noise discount the
  /// observation's bearing. Why it is the default: with depth noise 2 and 4 times the
  /// simulator's the paper's factor costs 23 % and 48 % of ATE, the split 7 % at most (0.931 and
  /// 1.072 against the defaults at the simulator's noise, where the two do not differ
  /// measurably: 1.068, 0.924–1.234); docs/experiments/depth_margin.md, "Depth noise and the depth edges'
  /// robust loss".
  bool split_depth_edges = true;
  /// The depth row's Cauchy scale (whitened units). 3 did better where the estimator knows the
  /// depth noise (0.972 at 4 times it) but far worse where it underestimates it (1.631 against
  /// 1.191 for 1), so 1.
  double depth_edge_loss_scale = 1.0;
  /// A depth reading's σ_z also holds the depth image's slope at it times the track's error:
  /// a feature tracked δu off reads Z + ∇Z·δu, so σ_z² = σ_depth_noise(Z)² + ∇Zᵀ Σ_τ ∇Z with Σ_τ
  /// the bearing noise in force (σ_τ, and κ along the sight's motion). For the depth edges and
  /// the depth priors of free λ. The Kinect's depth error at fr1_rpy's tracks grows from 4 mm
  /// where the depth image is flat to 29 mm where it falls 10–30 mm per pixel; over the model's
  /// σ_z it has a robust σ of 2.47, with the slope's share at the run's σ_τ (2.56 px) 1.13.
  /// Median ATE over twelve conversions 0.0271 → 0.0242 m, over six rendered sequences
  /// 0.0139 → 0.0119 m (docs/experiments/real_camera.md, "The depth error at the tracks").
  bool depth_noise_from_slope = true;
  /// Mode no_depth: a landmark seen in two keyframes or more that the window's parallax cannot
  /// triangulate yet enters the window at an assumed depth, the median depth of the landmarks
  /// placed so far (assumed_depth_m while fewer than ten are), held by a prior of σ =
  /// assumed_inverse_depth_sigma × λ₀ on its inverse depth about λ₀, until its parallax reaches
  /// assumed_depth_release_parallax_deg. The initialization's points keep the same prior at
  /// their own depth. Without it a camera that turns more than it moves leaves the window with
  /// few landmarks, whose λ can all shrink together while the velocity runs away: on fr1_rpy
  /// the median ATE over twelve conversions was 12.4 m (nine reset), with it 0.050 m (none);
  /// docs/experiments/real_camera.md, "no_depth: assumed depths". 0: such landmarks wait.
  double assumed_depth_m = 2.0;
  /// σ of the assumed depth's prior on λ as a fraction of λ₀: 0.5 keeps the depth between 2/3
  /// and 2 times the assumed within one σ. At 1.0 (infinity within one σ) the λ shrink again:
  /// fr1_rpy's median 6.0 m; at 0.25 the rendered sequences lose (0.069 against 0.056 m).
  double assumed_inverse_depth_sigma = 0.5;
  /// The assumed depth's prior goes once the landmark's rays are this far apart (their depth is
  /// then measured; the window's triangulation itself needs 1°). 0: the prior stays.
  double assumed_depth_release_parallax_deg = 3.0;
  /// Assumed depths also in the modes that read depth, for the landmarks without a reading:
  /// fr1_rpy 0.0192 against 0.0195 m, rendered sequences 0.0121 against 0.0106 m.
  bool assumed_depth_with_readings = false;
  /// assumed_depth_m where the mode uses it (no_depth, or any with assumed_depth_with_readings), else 0.
  double assumedDepthInForce() const {
    return mode == EstimatorMode::no_depth || assumed_depth_with_readings ? assumed_depth_m : 0.0;
  }
  double robust_loss_scale = 1.0;  ///< Cauchy scale on whitened visual residuals

  // ---- IMU ----
  ImuNoise imu_noise;
  /// m/s², for the window and both initializers (staticInitOptions() gives static_init this
  /// value; static_init.g_norm is not read).
  double g_norm = 9.81;
  /// IMU gaps up to this long are bridged by vision once initialized (a keyframe interval
  /// over a gap carries the gap's motion uncertainty, below, so the images place the frames:
  /// with depth they are metric on their own); longer gaps, a gap without usable vision, and
  /// any gap before initialization reset. Measured: 1.5 and 4 s gaps cost 0–2.6 mm of ATE
  /// (docs/robustness.md); with 1 s (the value before 29455f5) a 1.5 s gap resets.
  double imu_max_gap_s = 5.0;
  /// Steps between IMU samples longer than this are gaps (a 200 Hz IMU steps 5 ms, so a few
  /// dropped samples are not a gap; raise it for IMUs slower than about 50 Hz). In a gap the
  /// gyro does not predict the KLT start.
  double imu_gap_step_s = 0.03;
  double imu_gap_accel_std = 2.0;  ///< m/s², unknown mean acceleration over a gap (hand-held motion)
  double imu_gap_gyro_std = 1.0;   ///< rad/s, unknown mean rate over a gap
  /// Repropagate a preintegration when the bias estimate moved more than this from its
  /// linearization point (first-order correction beyond).
  double repropagate_accel_bias = 0.1;
  double repropagate_gyro_bias = 0.01;
  /// σ (m/s²) of a prior that holds each session's first keyframe's accelerometer bias near the
  /// value it was initialized with (zero unless the initialization estimated it), carried
  /// into the marginalization prior with that keyframe; 0: none. A young window that turns
  /// more than it moves lets the bias trade with gravity and the velocities almost freely: on
  /// fr1_rpy it reached 2.9 m/s² three keyframes after the first pose and reset the window
  /// twice. 0.1 m/s² is the σ OKVIS's configurations give the first bias; at 0.5 m/s² (the
  /// order of a BMI055's largest offset, ±70 mg) a start ten seconds into fr1_rpy lets the bias
  /// trade with the window's tilt up to 1.6 m/s² and the window diverges
  /// (docs/experiments/real_camera.md, "Starts within the sequence"). Raise it for an
  /// accelerometer whose offset is known to be larger.
  double accel_bias_prior_sigma = 0.1;

  // ---- time offset camera − IMU ----
  double td_s = 0.0;  ///< initial (or fixed) t_d
  /// Estimate t_d online. On by default: a real rig's camera and IMU clocks are rarely
  /// matched to a millisecond, and an untold 10 ms costs far more than estimating an exact
  /// offset (docs/estimator.md, "Online calibration, on by default").
  bool estimate_td = true;
  /// With estimate_td, t_d stays where it is for this many keyframes after each
  /// initialization, while the young window's biases settle (the two trade there); 0:
  /// estimated from the first solve.
  int td_hold_keyframes = 0;
  /// With estimate_td, a prior of this σ holds t_d near td_s in every solve (0: none). Where
  /// the image barely moves, t_d has next to no information and a solve can move it far;
  /// it then trades against the biases once the motion starts.
  double td_sigma_s = 0.01;

  // ---- camera-IMU extrinsic T_b_c ----
  /// Calibrate T_b_c online: it becomes a parameter block of every visual factor, held near
  /// the calibration by a prior of extrinsic_sigma_m / extrinsic_sigma_deg. For rigs whose
  /// calibration is not trusted to a fraction of a degree. A session that resets starts from
  /// the calibration again; one whose estimate leaves five sigmas of it resets.
  bool estimate_extrinsic = false;
  double extrinsic_sigma_m = 0.02;
  /// The prior's σ on the rotation: what a careful calibration of a real rig is good to. At
  /// 3° the online rotation could trade attitude against drift on an exact calibration.
  double extrinsic_sigma_deg = 1.0;
  /// Calibrate only the rotation R_b_c online: the translation stays exactly the
  /// calibration's (the extrinsic block moves on a rotation-only manifold), the rotation is
  /// held near the calibration by the prior's extrinsic_sigma_deg. A hand-held motion observes
  /// the rotation within seconds but the lever arm hardly at all. On by default, for the
  /// degree or so by which real calibrations are off; estimate_extrinsic, which estimates
  /// the whole T_b_c, takes its place when both are set.
  bool estimate_extrinsic_rotation = true;
  /// With estimate_extrinsic_rotation, the rotation stays the calibration's for this many
  /// keyframes after each initialization, while the window's gravity, velocities and biases
  /// settle; 0: estimated from the first solve.
  int extrinsic_rotation_hold_keyframes = 0;

  /// Marginalizing the oldest keyframe: true (VINS-Mono's way) puts every landmark anchored
  /// there into the prior, though those still tracked are then re-anchored and their later
  /// observations used again, so the prior counts them a second time (and more, the longer
  /// they live). false leaves landmarks with two or more later observations out of the prior:
  /// only the oldest keyframe's observation of them is lost.
  bool marginalize_continuing_landmarks = true;
  /// After each window solve with a marginalization prior (and no map tie), move the window
  /// back so that the oldest keyframe keeps its position and heading (the directions no
  /// measurement observes). false leaves the solution where the prior put it: on forward walks
  /// that removes a lag of about 5 ms, but the window then drifts (lab_manual2: 0.0186 m against
  /// 0.0046; docs/experiments/scale_and_gauge.md, "Scale, a forward lag and the window's gauge").
  bool hold_window_gauge = true;
  /// > 0: hold them softly instead, by a prior of this many metres and degrees on the oldest
  /// keyframe at its value before the solve (as the map tie does, map_gauge_sigma_*); 5 mm /
  /// 0.1° measured 1.095× the ATE of the hard hold over eight of the suite's sequences.
  double window_gauge_sigma_m = 0.0;
  double window_gauge_sigma_deg = 0.1;
  /// Marginalizing: remove from the prior what it says about the window's position and heading
  /// (unobservable without the map; a prior assembled from factors linearized at different
  /// states otherwise claims information there and pulls the window along them). Off: 1.036×
  /// the ATE over the suite's ten sequences, and more help to fixed_depth than to the full mode.
  bool project_prior_gauge = false;

  // ---- depth camera scale ----
  /// Estimate the depth camera's scale s online (a reading Z is s times the true depth; depth
  /// cameras are often off by 1-2 %, which the IMU's metric scale then contradicts), held near
  /// 1 by a prior of depth_scale_sigma. Every depth λ is then free with its prior dr_k (the
  /// near policy `fixed` becomes `prior`, as a fixed λ could not follow s). Modes rgbdvio and
  /// epnp_init, with split_depth_edges. A session that resets starts from s = 1 again; one
  /// whose estimate leaves five sigmas of 1 resets. Off by default: with s free the metric
  /// comes from the IMU alone, which costs accuracy on a right sensor (handheld_loop 0.010 m
  /// against 0.005) and gains it on a wrong one (+2 %: 0.008 against 0.071 m; the suite at
  /// 0160888, docs/results.md table 5; docs/experiments/scale_and_gauge.md, "The depth camera's scale, online").
  bool estimate_depth_scale = false;
  double depth_scale_sigma = 0.03;  ///< the prior's σ on s about 1 (1 % measured no better)

  // ---- map reuse ----
  /// Keep the keyframes that leave the window, with their landmarks described (ORB), and tie
  /// a keyframe that returns to a stored place to the landmarks of the first visit
  /// (MapPointFactor): drift of position and heading stays bounded where the camera revisits.
  /// The map is kept in the output frame and outlives resets. false: a pure sliding window.
  bool reuse_map = true;
  KeyframeMapOptions map;
  /// While the map observes the window, the oldest keyframe's position and heading keep a soft
  /// prior at their value before each solve (HeadingPositionPrior) instead of being held: one
  /// view of the map pins those directions loosely (a plane seen at 2 m leaves a translation
  /// and a turn that nearly cancel), so a tie moves the window by what the map shows beyond
  /// this, and the map's noise averages out over the ties of successive keyframes.
  /// Keyframes of the first seconds after an initialization are not stored: the map keeps the
  /// first visit of each place for good, and the estimate (biases, scale) is still settling.
  double map_settle_s = 3.0;
  double map_gauge_sigma_m = 0.005;
  double map_gauge_sigma_deg = 0.1;

  // ---- solver ----
  int max_iterations = 8;
  /// The window solve's trust-region strategy: Levenberg-Marquardt instead of Ceres' dogleg.
  /// Dogleg's Gauss-Newton steps also move the window along its unobservable position and
  /// heading (the gauge hold undoes that afterwards); LM's damping moves it less (docs/experiments/scale_and_gauge.md,
  /// "Scale, a forward lag and the window's gauge").
  bool levenberg_marquardt = false;
  /// Wall-clock cap of one window solve: a safety net, not the budget (max_iterations is).
  /// A cap that binds makes the result depend on the machine's load; keep it above the
  /// p99 solve time so runs are reproducible.
  double max_solver_time_s = 0.25;
  int num_threads = 1;
  /// Refine the pose of non-keyframes against the window (motion-only optimization).
  bool refine_non_keyframes = true;

  // ---- initialization ----
  /// Static start: when the IMU has been still for static_init.window_s and the frame has
  /// depth, initialize at once (gravity, gyro bias, v = 0, landmarks from depth) instead of
  /// waiting for parallax. Not in no_depth mode (a monocular start needs motion).
  bool static_start = true;
  /// Looser than StaticInitOptions' defaults: a device held in a hand at rest trembles at a few
  /// °/s (the built-in static_start: σ_gyro ≈ 0.07 rad/s), which averages out over the window;
  /// walking gives σ_accel ≥ 0.5 m/s² and stays refused.
  StaticInitOptions static_init = [] {
    StaticInitOptions o;
    o.max_gyro_std = 0.12;
    o.max_accel_std = 0.25;
    return o;
  }();
  int init_min_keyframes = 6;        ///< keyframes collected before the first attempt
  double init_min_parallax_px = 15;  ///< mean parallax needed between the SfM pair
  /// The visual-inertial alignment fails while its gravity direction is uncertain by more
  /// than this, 1σ (VisualInertialAlignmentOptions::max_gravity_tilt_std_deg).
  double init_max_gravity_tilt_std_deg = 2.0;
  /// The calibration's uncertainty (1σ) that the alignment's scale check allows for: the
  /// camera–IMU rotation, degrees, and the time offset, seconds
  /// (VisualInertialAlignmentOptions::scale_check_rotation_std_deg, _time_offset_std_s). With an
  /// untold 1° and 10 ms (a real rig's hand-eye calibration, a Kinect's accelerometer stamps) the
  /// real-camera profile's failed attempts had free scales of 0.70–0.84, and with 0 and 0 its
  /// seed 23 never initializes (docs/experiments/real_camera.md).
  double init_scale_check_rotation_std_deg = 1.0;
  double init_scale_check_time_offset_std_s = 0.01;

  // ---- tracking quality and failure detection ----
  int min_tracked_landmarks = 8;     ///< fewer usable landmarks in a frame → IMU-only
  double max_imu_only_s = 2.0;       ///< longer without vision → reset and re-initialize
  double max_accel_bias = 2.5;       ///< m/s², above → failure
  double max_gyro_bias = 1.0;        ///< rad/s
  double max_speed = 10.0;           ///< m/s
  double max_keyframe_jump_m = 3.0;  ///< position change between consecutive keyframes
  double max_keyframe_jump_deg = 60.0;

  /// Throws ConfigError naming the field: a value outside its range in the option table
  /// (option_registry.h), or one of the rules that relate several fields.
  void validate() const;

  /// The front end as the estimator runs it: `tracker` with the depth range [min_depth_m, max_depth_m].
  FeatureTrackerOptions trackerOptions() const;
  /// The static start as the estimator runs it: `static_init` with g_norm.
  StaticInitOptions staticInitOptions() const;

  /// The defaults with what a calibration says of the sensor: IMU noise, |g|, the time offsets,
  /// the rolling shutter (estimator and tracker alike) and the depth's valid range.
  static EstimatorOptions fromCalibration(const SensorCalibration& calibration);

  /// The modes that read a depth at every observation into the window (depth edges dr_kj, and
  /// the depth scale when estimated): rgbdvio and epnp_init.
  bool modeReadsEveryDepth() const { return mode == EstimatorMode::rgbdvio || mode == EstimatorMode::epnp_init; }
  /// estimate_depth_scale in such a mode; the other modes keep the scale at 1.
  bool depthScaleEstimated() const { return estimate_depth_scale && modeReadsEveryDepth(); }
  /// Some of T_b_c is estimated online (estimate_extrinsic or estimate_extrinsic_rotation).
  bool extrinsicEstimated() const { return estimate_extrinsic || estimate_extrinsic_rotation; }
};

}  // namespace rgbdvio
