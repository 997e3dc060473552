// The visual front end (paper section V): Shi-Tomasi corners tracked frame to frame by pyramidal
// KLT, a forward-backward check, fundamental-matrix RANSAC, and a robust depth for each feature.
#pragma once

#include <rgbdvio/frontend/depth_association.h>
#include <rgbdvio/frontend/patch_template.h>
#include <rgbdvio/frontend/shi_tomasi_detector.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/io/rgbd_frame.h>

#include <opencv2/core/mat.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace rgbdvio {

struct FeatureTrackerOptions {
  // ---- detection (Shi-Tomasi, shi_tomasi_detector.h: cv::goodFeaturesToTrack's corners) ----
  int max_features = 150;         ///< features kept per frame; new corners fill up to this
  double min_distance_px = 30.0;  ///< minimum spacing between features (tracked and new)
  double quality_level = 0.01;    ///< corner response relative to the frame's best corner
  int detector_block_size = 3;    ///< window of the structure tensor, pixels
  /// Drop the shorter of two tracks closer than min_distance_px (keeps the spread uniform).
  bool thin_tracks = true;
  /// Detect only when at least this many features are missing (max_features − tracked): the
  /// corner response over the whole image is the front end's largest cost, and topping up a
  /// few features per frame buys the estimator nothing. 1 = detect whenever one is missing.
  /// 15 rather than 10: on the suite's sequences the detector then runs on about half the
  /// frames instead of two thirds, at the same mean ATE (docs/experiments/frontend_tracking.md, "Cheaper tracking").
  int detect_min_missing = 15;
  /// No new corners in a frame whose grey-level standard deviation is below this (a blank wall
  /// or darkness, where corners would be sensor noise); 0 disables the check.
  double min_contrast_stddev = 2.0;
  // ---- tracking (cv::calcOpticalFlowPyrLK) ----
  /// Side of the KLT window, odd. 17 rather than VINS' 21: the front end costs a third less
  /// and the suite's mean ATE was 10 % lower (docs/experiments/frontend_tracking.md, "KLT window").
  int klt_window_px = 17;
  int klt_pyramid_levels = 3;   ///< pyramid levels above full resolution
  int klt_max_iterations = 30;  ///< per level
  /// Stop when the update is below this, pixels. 0.05 rather than 0.01: the template
  /// refinement corrects every track after KLT, so KLT's last hundredths of a pixel are bought
  /// twice; KLT costs a sixth fewer instructions, at the same accuracy (docs/experiments/frontend_tracking.md,
  /// "KLT's tolerance").
  double klt_epsilon = 0.05;
  /// Track back from the current frame; drop a track whose round trip misses by more than this.
  double forward_backward_max_px = 0.5;
  /// Pyramid levels of the backward pass; −1: as many as the forward pass. The backward pass
  /// starts at the previous pixel, where a good track must return, so it needs no coarse
  /// levels to find a large motion: full resolution alone (0) costs a quarter of the
  /// forward pass and rejects the same bad tracks (docs/experiments/frontend_tracking.md, "Cheaper tracking").
  int klt_backward_levels = 0;
  /// Gain compensation of the forward-backward KLT (whose cost, unlike the template
  /// refinement's, is not invariant to the image's brightness): the gain between the previous
  /// and the current frame is the median, over the tracked features, of the ratio of the mean
  /// grey level of a (klt_window_px)² patch at the feature's first guess in the current image to
  /// that at its pixel in the previous one. When it differs from 1 by more than
  /// klt_gain_min_change (relative), KLT runs on the previous image multiplied by it (an
  /// exposure or gain step of the camera's auto-exposure); otherwise on the images as they are.
  bool klt_gain_compensation = false;
  double klt_gain_min_change = 0.02;
  int border_px = 2;  ///< features closer to the image border are dropped
  /// Rotate previous points by R_cprev_ccur (when track() is given one) as KLT's first guess.
  bool use_gyro_prediction = true;
  /// A feature new in this frame has no track to measure its image velocity from; with this
  /// (and a rotation R_cprev_ccur given to track()) it gets the velocity of its ray under that
  /// rotation, (x − π(R_cprev_ccur [x; 1])) / Δt, instead of zero. Whatever reads the velocity
  /// then treats a new feature as it treats a tracked one: the rolling-shutter correction of
  /// its coordinates (rolling_shutter.h, the first sight of a landmark included) and the
  /// depth lookup at the depth's capture time. Without it a new feature's first sight stays at
  /// its row's time, up to half the readout of image motion off the stamp's.
  bool new_feature_gyro_velocity = true;
  // ---- drift correction (patch_template.h) ----
  /// Refine every KLT result against the patch the track started with, so that the errors of
  /// frame-to-frame tracking do not add up along the track. On the suite's ten sequences the
  /// tracks' median error after 20-39 frames fell from 0.49 to 0.19 px and the mean ATE by a
  /// seventh, figure_eight's by half (docs/experiments/frontend_tracking.md, "Track drift").
  bool refine_against_template = true;
  int template_radius_px = 7;  ///< the patch is (2r + 1)² pixels
  /// Below this normalized cross-correlation the patch has changed too much (scale, rotation,
  /// perspective) to stand for the feature: the track takes a new template where it is.
  double template_min_zncc = 0.9;
  /// A refinement that moves the KLT result further than this is not trusted: the track keeps
  /// the KLT result and takes a new template there.
  double template_max_correction_px = 1.0;
  /// Align under an affine warp (the patch may grow, shrink, turn and shear) rather than a shift.
  bool template_affine = true;
  /// The alignment has converged when no template pixel moves by more than this in a step;
  /// it gives up (and the track takes a new template) after template_max_iterations steps.
  /// 0.03 px takes 22 % fewer steps than 0.01 px, with the same track errors against the truth
  /// (docs/experiments/frontend_tracking.md, "The refinement's cost").
  double template_epsilon_px = 0.03;
  int template_max_iterations = 15;
  /// track() leaves the refinement to refineTracks(), for the caller to ask for it on the
  /// frames whose observations it keeps: the estimator does on keyframes, the only frames in
  /// its window. Between two of them the tracks follow KLT alone, and the next refinement
  /// pulls them back onto their first patch (docs/experiments/frontend_tracking.md, "Refining keyframes only").
  bool defer_template_refinement = false;
  // ---- outlier rejection (cv::findFundamentalMat, FM_RANSAC) ----
  double ransac_threshold_px = 1.0;  ///< epipolar distance, pixels of the virtual camera below
  double ransac_confidence = 0.99;
  int ransac_max_iterations = 200;
  /// Focal length of the virtual undistorted camera the RANSAC works in; 0 = the camera's
  /// mean focal length, so the threshold is in (undistorted) image pixels.
  double ransac_virtual_focal_px = 0.0;
  // ---- depth ----
  DepthAssociationOptions depth;
  /// When the depth image was captured, relative to the colour frame's stamp (negative:
  /// earlier), and the colour camera's rolling-shutter readout (rolling_shutter.h). A feature's
  /// depth is read where the feature was at the depth's capture time, uv + u̇ (t_depth − t_row):
  /// while the camera turns at 1 rad/s a 20 ms offset is 10 px at f = 517 px, across edges.
  double depth_time_offset_s = 0.0;
  double rolling_shutter_readout_s = 0.0;

  /// Throws ConfigError naming the field and the expected range.
  void validate() const;
};

/// One feature in one frame.
struct TrackedFeature {
  uint64_t id = 0;                               ///< persistent over the track, unique over the tracker's life
  int track_length = 1;                          ///< frames this feature has been seen in, this one included
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< pixel (distorted image)
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  ///< undistorted normalized coordinates (x/z, y/z)
  Eigen::Vector2d velocity_px_s = Eigen::Vector2d::Zero();  ///< d(uv)/dt; zero on a new feature
  Eigen::Vector2d velocity_xy_s = Eigen::Vector2d::Zero();  ///< d(xy)/dt (for time-offset estimation)
  double depth_m = 0.0;                                     ///< robust depth from the aligned depth image; 0 = none
  /// The depth image's slope at the reading, ∂Z/∂(x, y) in metres per unit of the normalized
  /// plane (DepthReading::gradient_m_px times fx, fy); zero without a reading.
  Eigen::Vector2d depth_gradient_xy = Eigen::Vector2d::Zero();
};

/// Wall-clock time of each stage of one track() call (std::chrono::steady_clock), milliseconds.
struct FrontendTiming {
  double detect_ms = 0.0;  ///< grey conversion, mask, Shi-Tomasi detection
  double track_ms = 0.0;   ///< pyramid, forward and backward KLT, border check
  double refine_ms = 0.0;  ///< alignment to each track's first patch (refine_against_template)
  double ransac_ms = 0.0;  ///< undistortion and findFundamentalMat
  double depth_ms = 0.0;   ///< depth association of every feature
  double total_ms = 0.0;   ///< the whole call
};

/// The front end's output for one frame. `features` is sorted by ascending id.
struct FrameFeatures {
  int64_t t_ns = 0;
  std::vector<TrackedFeature> features;
  FrontendTiming timing;
  int num_tracked = 0;            ///< features carried over from the previous frame
  int num_new = 0;                ///< corners detected in this frame
  int num_lost_klt = 0;           ///< KLT failed (status 0) in the forward or backward pass
  int num_rejected_fb = 0;        ///< forward-backward round trip above the threshold
  int num_rejected_border = 0;    ///< left the image (border_px)
  int num_rejected_ransac = 0;    ///< outliers of the fundamental-matrix RANSAC
  int num_thinned = 0;            ///< dropped for crowding a longer track
  int num_with_depth = 0;         ///< features with depth_m > 0
  int num_refined = 0;            ///< tracks refined against their template (refine_against_template)
  int num_retemplated = 0;        ///< tracks that took a new template in this frame
  int num_refine_iterations = 0;  ///< Lucas-Kanade steps of this frame's refinements, summed
  double klt_gain = 1.0;          ///< gain applied to the previous image for KLT (klt_gain_compensation)
};

class FeatureTracker {
 public:
  /// Throws ConfigError on invalid options.
  FeatureTracker(const PinholeCamera& camera, const FeatureTrackerOptions& options = {});

  /// Tracks the previous frame's features into `frame`, rejects outliers, tops up with new
  /// corners and associates depth. R_cprev_ccur (optional, e.g. the gyroscope's rotation mapped
  /// through T_b_c) is the rotation of the current camera in the previous one; with
  /// use_gyro_prediction it predicts KLT's starting points. Throws InputError on an empty image,
  /// a size or type other than the camera's (CV_8UC1 or CV_8UC3 image, CV_32FC1 depth) or a
  /// timestamp not after the previous frame's.
  FrameFeatures track(const RgbdFrame& frame, const Eigen::Matrix3d* R_cprev_ccur = nullptr);

  /// With defer_template_refinement (else nothing): refines the tracks of the frame track() has
  /// just returned against their templates, as track() does otherwise. `features` must be that
  /// result, and `frame` the same frame: the refined features get their new pixel, normalized
  /// coordinates, velocity and depth (num_with_depth and the refinement's counts and timing
  /// too), and the next frame's KLT starts from the refined pixels. Throws InputError when
  /// `features` is not the last frame's.
  void refineTracks(const RgbdFrame& frame, FrameFeatures* features);

  /// Forgets all tracks (the next frame starts afresh); ids keep increasing.
  void reset();

  const PinholeCamera& camera() const { return camera_; }
  const FeatureTrackerOptions& options() const { return options_; }
  /// The grey image of the last frame tracked (empty before the first), until the next track().
  const cv::Mat& lastGreyImage() const { return grey_; }

 private:
  void trackPrevious(const Eigen::Matrix3d* R_cprev_ccur, FrameFeatures& out);
  /// klt_gain_compensation: the gain from the previous image to grey_ at the first guesses
  /// cur_pts_ (1 when too few patches are bright enough to tell).
  double estimateGain() const;
  void rejectWithRansac(FrameFeatures& out);
  void thinAndDetect(FrameFeatures& out);
  /// Aligns each pts[i] of the grey image (parallel to templates_) whose track is at least
  /// min_length frames long to its template; a track whose template no longer holds gets a new
  /// one where it stands.
  void refineAgainstTemplates(std::vector<cv::Point2f>& pts, int min_length, FrameFeatures& out);
  /// Where the depth image saw the feature (depth_time_offset_s, rolling_shutter_readout_s).
  Eigen::Vector2d depthPixel(const TrackedFeature& f) const;
  /// f's depth_m and depth_gradient_xy from the depth image, read at depthPixel(f).
  void readFeatureDepth(const cv::Mat& depth, TrackedFeature* f) const;
  /// Keeps entries i with keep_[i] != 0 in every per-track array, in order.
  void compact();

  PinholeCamera camera_;
  FeatureTrackerOptions options_;
  cv::Size klt_window_;
  double ransac_focal_px_ = 0.0;
  ShiTomasiDetector detector_;

  // State carried from the previous frame (parallel arrays, ascending id).
  bool has_previous_ = false;
  int64_t prev_t_ns_ = 0;
  std::vector<cv::Mat> prev_pyramid_;
  cv::Mat prev_grey_;  ///< the previous image, kept with klt_gain_compensation
  std::vector<cv::Point2f> prev_pts_;
  std::vector<Eigen::Vector2d> prev_xy_;
  std::vector<uint64_t> ids_;
  std::vector<int> lengths_;
  std::vector<PatchTemplate> templates_;         ///< with refine_against_template, else empty
  std::vector<Eigen::Matrix2d> template_warps_;  ///< each template's last affine deformation
  uint64_t next_id_ = 0;
  double last_dt_s_ = 0.0;  ///< the last frame's time since the one before (velocities), seconds

  // Per-frame work buffers, reserved once.
  cv::Mat grey_;
  cv::Mat scaled_grey_;  ///< the previous image times the gain (klt_gain_compensation)
  cv::Mat mask_;
  std::vector<cv::Mat> cur_pyramid_;
  std::vector<cv::Point2f> cur_pts_;
  std::vector<Eigen::Vector2d> cur_xy_;
  std::vector<cv::Point2f> back_pts_;
  std::vector<cv::Point2f> corners_;
  std::vector<cv::Point2f> ransac_prev_;
  std::vector<cv::Point2f> ransac_cur_;
  std::vector<uchar> status_;
  std::vector<uchar> back_status_;
  std::vector<uchar> keep_;
  std::vector<uchar> inlier_mask_;
  std::vector<float> err_;
  std::vector<int> order_;
  std::vector<int> ransac_index_;
};

}  // namespace rgbdvio
