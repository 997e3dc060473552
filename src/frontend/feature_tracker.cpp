// KLT feature tracker with forward-backward check and fundamental-matrix RANSAC (see feature_tracker.h).
#include <rgbdvio/error.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/frontend/rolling_shutter.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace rgbdvio {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw ConfigError("FeatureTrackerOptions." + field + ": expected " + expected);
}

/// At least 8 correspondences: OpenCV's RANSAC runs the 7-point solver but needs 8 to refine.
constexpr int kMinRansacPoints = 8;

}  // namespace

void FeatureTrackerOptions::validate() const {
  require(std::isfinite(depth_time_offset_s) && std::abs(depth_time_offset_s) < 1.0, "depth_time_offset_s",
          "a finite offset below 1 s, got " + std::to_string(depth_time_offset_s));
  require(rolling_shutter_readout_s >= 0.0 && rolling_shutter_readout_s < 1.0, "rolling_shutter_readout_s",
          "in [0, 1) s, got " + std::to_string(rolling_shutter_readout_s));
  require(max_features > 0, "max_features", "> 0, got " + std::to_string(max_features));
  require(min_distance_px >= 0.0 && std::isfinite(min_distance_px), "min_distance_px",
          ">= 0, got " + std::to_string(min_distance_px));
  require(quality_level > 0.0 && quality_level < 1.0, "quality_level",
          "in (0, 1), got " + std::to_string(quality_level));
  require(detector_block_size >= 3 && detector_block_size <= 31 && detector_block_size % 2 == 1, "detector_block_size",
          "odd, 3..31, got " + std::to_string(detector_block_size));
  require(detect_min_missing >= 1 && detect_min_missing <= max_features, "detect_min_missing",
          "1..max_features, got " + std::to_string(detect_min_missing));
  require(min_contrast_stddev >= 0.0 && std::isfinite(min_contrast_stddev), "min_contrast_stddev",
          ">= 0, got " + std::to_string(min_contrast_stddev));
  require(klt_window_px >= 5 && klt_window_px % 2 == 1, "klt_window_px",
          "odd and >= 5, got " + std::to_string(klt_window_px));
  require(klt_pyramid_levels >= 0 && klt_pyramid_levels <= 8, "klt_pyramid_levels",
          "0..8, got " + std::to_string(klt_pyramid_levels));
  require(klt_backward_levels >= -1 && klt_backward_levels <= klt_pyramid_levels, "klt_backward_levels",
          "-1..klt_pyramid_levels, got " + std::to_string(klt_backward_levels));
  require(klt_max_iterations > 0, "klt_max_iterations", "> 0, got " + std::to_string(klt_max_iterations));
  require(klt_epsilon > 0.0 && std::isfinite(klt_epsilon), "klt_epsilon", "> 0, got " + std::to_string(klt_epsilon));
  require(klt_gain_min_change >= 0.0 && klt_gain_min_change < 1.0, "klt_gain_min_change",
          "in [0, 1), got " + std::to_string(klt_gain_min_change));
  require(forward_backward_max_px > 0.0 && std::isfinite(forward_backward_max_px), "forward_backward_max_px",
          "> 0, got " + std::to_string(forward_backward_max_px));
  require(border_px >= 0, "border_px", ">= 0, got " + std::to_string(border_px));
  require(ransac_threshold_px > 0.0 && std::isfinite(ransac_threshold_px), "ransac_threshold_px",
          "> 0, got " + std::to_string(ransac_threshold_px));
  require(ransac_confidence > 0.0 && ransac_confidence < 1.0, "ransac_confidence",
          "in (0, 1), got " + std::to_string(ransac_confidence));
  require(ransac_max_iterations > 0, "ransac_max_iterations", "> 0, got " + std::to_string(ransac_max_iterations));
  require(ransac_virtual_focal_px >= 0.0 && std::isfinite(ransac_virtual_focal_px), "ransac_virtual_focal_px",
          ">= 0 (0 = the camera's focal length), got " + std::to_string(ransac_virtual_focal_px));
  require(template_radius_px >= 2 && template_radius_px <= 15, "template_radius_px",
          "in [2, 15], got " + std::to_string(template_radius_px));
  require(template_min_zncc >= -1.0 && template_min_zncc <= 1.0, "template_min_zncc",
          "in [-1, 1], got " + std::to_string(template_min_zncc));
  require(template_epsilon_px > 0.0 && template_epsilon_px <= 1.0, "template_epsilon_px",
          "in (0, 1], got " + std::to_string(template_epsilon_px));
  require(template_max_iterations >= 1 && template_max_iterations <= 100, "template_max_iterations",
          "in [1, 100], got " + std::to_string(template_max_iterations));
  require(template_max_correction_px > 0.0 && std::isfinite(template_max_correction_px), "template_max_correction_px",
          "> 0, got " + std::to_string(template_max_correction_px));
  depth.validate();
}

FeatureTracker::FeatureTracker(const PinholeCamera& camera, const FeatureTrackerOptions& options)
    : camera_(camera), options_(options), klt_window_(options.klt_window_px, options.klt_window_px) {
  camera_.validate();
  options_.validate();
  detector_ = ShiTomasiDetector(
      ShiTomasiOptions{options_.quality_level, options_.min_distance_px, options_.detector_block_size});
  ransac_focal_px_ = options_.ransac_virtual_focal_px > 0.0 ? options_.ransac_virtual_focal_px : camera_.focalLength();
  // Tracks never exceed max_features, and one frame's detections fill at most that many.
  const size_t n = static_cast<size_t>(options_.max_features);
  for (auto* v : {&prev_pts_, &cur_pts_, &back_pts_, &corners_, &ransac_prev_, &ransac_cur_}) v->reserve(n);
  for (auto* v : {&prev_xy_, &cur_xy_}) v->reserve(n);
  for (auto* v : {&status_, &back_status_, &keep_, &inlier_mask_}) v->reserve(n);
  for (auto* v : {&order_, &ransac_index_}) v->reserve(n);
  ids_.reserve(n);
  lengths_.reserve(n);
  err_.reserve(n);
}

void FeatureTracker::reset() {
  has_previous_ = false;
  prev_pts_.clear();
  prev_xy_.clear();
  ids_.clear();
  lengths_.clear();
  templates_.clear();
  template_warps_.clear();
}

void FeatureTracker::compact() {
  const size_t n = ids_.size();
  const bool has_cur_xy = cur_xy_.size() == n;
  const bool has_templates = templates_.size() == n;
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!keep_[i]) continue;
    prev_pts_[k] = prev_pts_[i];
    prev_xy_[k] = prev_xy_[i];
    cur_pts_[k] = cur_pts_[i];
    if (has_cur_xy) cur_xy_[k] = cur_xy_[i];
    ids_[k] = ids_[i];
    lengths_[k] = lengths_[i];
    if (has_templates && k != i) {
      templates_[k] = std::move(templates_[i]);
      template_warps_[k] = template_warps_[i];
    }
    ++k;
  }
  prev_pts_.resize(k);
  prev_xy_.resize(k);
  cur_pts_.resize(k);
  if (has_cur_xy) cur_xy_.resize(k);
  ids_.resize(k);
  lengths_.resize(k);
  if (has_templates) {
    templates_.resize(k);
    template_warps_.resize(k);
  }
}

void FeatureTracker::trackPrevious(const Eigen::Matrix3d* R_cprev_ccur, FrameFeatures& out) {
  const size_t n = prev_pts_.size();
  cur_pts_.resize(n);
  // First guess: the previous pixel, or with a rotation the pixel of the same ray at infinity,
  // uv_cur = π(R_ccur_cprev · [xy_prev; 1]), where R_ccur_cprev = R_cprev_ccurᵀ.
  const bool predict = R_cprev_ccur != nullptr && options_.use_gyro_prediction;
  for (size_t i = 0; i < n; ++i) {
    cur_pts_[i] = prev_pts_[i];
    if (!predict) continue;
    const Eigen::Vector3d p = R_cprev_ccur->transpose() * prev_xy_[i].homogeneous();
    if (p.z() <= 1e-3) continue;
    const Eigen::Vector2d uv = camera_.project(p);
    if (camera_.isInImage(uv)) cur_pts_[i] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  }
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options_.klt_max_iterations,
                                  options_.klt_epsilon);
  if (options_.klt_gain_compensation && !prev_grey_.empty()) {
    const double gain = estimateGain();
    if (std::abs(gain - 1.0) > options_.klt_gain_min_change) {
      prev_grey_.convertTo(scaled_grey_, CV_8U, gain);
      cv::buildOpticalFlowPyramid(scaled_grey_, prev_pyramid_, klt_window_, options_.klt_pyramid_levels, true);
      out.klt_gain = gain;
    }
  }
  cv::calcOpticalFlowPyrLK(prev_pyramid_, cur_pyramid_, prev_pts_, cur_pts_, status_, err_, klt_window_,
                           options_.klt_pyramid_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  keep_.assign(n, 1);
  const double border = options_.border_px;
  for (size_t i = 0; i < n; ++i) {
    if (!status_[i]) {
      keep_[i] = 0;
      ++out.num_lost_klt;
    } else if (!camera_.isInImage(Eigen::Vector2d(cur_pts_[i].x, cur_pts_[i].y), border)) {
      keep_[i] = 0;
      ++out.num_rejected_border;
    }
  }
  compact();

  // Backward pass from the current pixels, started at the previous ones: a correct track
  // returns to its origin; a drift or an occlusion does not.
  const size_t m = cur_pts_.size();
  if (m == 0) return;
  back_pts_.assign(prev_pts_.begin(), prev_pts_.end());
  const int back_levels = options_.klt_backward_levels < 0 ? options_.klt_pyramid_levels : options_.klt_backward_levels;
  cv::calcOpticalFlowPyrLK(cur_pyramid_, prev_pyramid_, cur_pts_, back_pts_, back_status_, err_, klt_window_,
                           back_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  keep_.assign(m, 1);
  const double fb2 = options_.forward_backward_max_px * options_.forward_backward_max_px;
  for (size_t i = 0; i < m; ++i) {
    if (!back_status_[i]) {
      keep_[i] = 0;
      ++out.num_lost_klt;
      continue;
    }
    const double dx = back_pts_[i].x - prev_pts_[i].x;
    const double dy = back_pts_[i].y - prev_pts_[i].y;
    if (dx * dx + dy * dy > fb2) {
      keep_[i] = 0;
      ++out.num_rejected_fb;
    }
  }
  compact();
}

double FeatureTracker::estimateGain() const {
  const int r = options_.klt_window_px / 2;
  const cv::Rect image(0, 0, grey_.cols, grey_.rows);
  std::vector<double> ratios;
  ratios.reserve(prev_pts_.size());
  for (size_t i = 0; i < prev_pts_.size(); ++i) {
    const cv::Rect a = cv::Rect(static_cast<int>(std::lround(prev_pts_[i].x)) - r,
                                static_cast<int>(std::lround(prev_pts_[i].y)) - r, 2 * r + 1, 2 * r + 1) &
                       image;
    const cv::Rect b = cv::Rect(static_cast<int>(std::lround(cur_pts_[i].x)) - r,
                                static_cast<int>(std::lround(cur_pts_[i].y)) - r, 2 * r + 1, 2 * r + 1) &
                       image;
    if (a.area() < (r + 1) * (r + 1) || b.area() < (r + 1) * (r + 1)) continue;
    const double before = cv::mean(prev_grey_(a))[0];
    const double after = cv::mean(grey_(b))[0];
    // Dark or saturated patches do not scale with the exposure.
    if (before < 10.0 || after < 10.0 || before > 245.0 || after > 245.0) continue;
    ratios.push_back(after / before);
  }
  if (ratios.size() < 10) return 1.0;
  const auto mid = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
  std::nth_element(ratios.begin(), mid, ratios.end());
  return *mid;
}

// Each KLT result aligned to its track's first patch: the error of one alignment instead of the
// sum of every frame-to-frame step's. A patch that no longer matches (the view has changed) or
// a refinement that disagrees with KLT gives the track a new template where it stands.
void FeatureTracker::refineAgainstTemplates(std::vector<cv::Point2f>& pts, int min_length, FrameFeatures& out) {
  const size_t n = pts.size();
  if (templates_.size() != n) return;
  const double max_shift2 = options_.template_max_correction_px * options_.template_max_correction_px;
  for (size_t i = 0; i < n; ++i) {
    if (lengths_[i] < min_length) continue;
    const Eigen::Vector2d klt(pts[i].x, pts[i].y);
    Eigen::Vector2d here = klt;
    bool renew = !templates_[i].valid();
    if (!renew) {
      const PatchRefinement r = templates_[i].refine(grey_, klt, template_warps_[i], options_.template_affine,
                                                     options_.template_max_iterations, options_.template_epsilon_px);
      out.num_refine_iterations += r.iterations;
      if (r.converged && (r.uv - klt).squaredNorm() <= max_shift2 && camera_.isInImage(r.uv, options_.border_px)) {
        here = r.uv;
        template_warps_[i] = r.A;
        pts[i] = cv::Point2f(static_cast<float>(here.x()), static_cast<float>(here.y()));
        ++out.num_refined;
        renew = r.zncc < options_.template_min_zncc;
      } else {
        renew = true;
      }
    }
    if (renew) {
      templates_[i] = PatchTemplate(grey_, here, options_.template_radius_px);
      template_warps_[i].setIdentity();
      ++out.num_retemplated;
    }
  }
}

void FeatureTracker::rejectWithRansac(FrameFeatures& out) {
  const size_t n = cur_pts_.size();
  cur_xy_.resize(n);
  for (size_t i = 0; i < n; ++i) cur_xy_[i] = camera_.pixelToNormalized(Eigen::Vector2d(cur_pts_[i].x, cur_pts_[i].y));
  if (static_cast<int>(n) < kMinRansacPoints) return;
  // Undistorted points in a virtual pinhole camera of focal f: the epipolar threshold is then
  // in pixels whatever the real lens distortion. The principal point is irrelevant to F's fit.
  ransac_prev_.resize(n);
  ransac_cur_.resize(n);
  const float f = static_cast<float>(ransac_focal_px_);
  double mean_flow_px = 0.0;
  for (size_t i = 0; i < n; ++i) {
    ransac_prev_[i] = cv::Point2f(f * static_cast<float>(prev_xy_[i].x()), f * static_cast<float>(prev_xy_[i].y()));
    ransac_cur_[i] = cv::Point2f(f * static_cast<float>(cur_xy_[i].x()), f * static_cast<float>(cur_xy_[i].y()));
    mean_flow_px += std::hypot(ransac_cur_[i].x - ransac_prev_[i].x, ransac_cur_[i].y - ransac_prev_[i].y);
  }
  mean_flow_px /= static_cast<double>(n);
  // Without image motion F is undefined (every skew-symmetric F fits) and the RANSAC would
  // reject at random; nothing can be told apart then.
  if (mean_flow_px < options_.ransac_threshold_px) return;
  const cv::Mat F = cv::findFundamentalMat(ransac_prev_, ransac_cur_, cv::FM_RANSAC, options_.ransac_threshold_px,
                                           options_.ransac_confidence, options_.ransac_max_iterations, inlier_mask_);
  if (F.empty() || inlier_mask_.size() != n) return;
  keep_.assign(inlier_mask_.begin(), inlier_mask_.end());
  for (size_t i = 0; i < n; ++i) {
    if (!keep_[i]) ++out.num_rejected_ransac;
  }
  compact();
}

void FeatureTracker::thinAndDetect(FrameFeatures& out) {
  const int w = camera_.width();
  const int h = camera_.height();
  mask_.create(h, w, CV_8UC1);
  mask_.setTo(0);
  const int b = std::min({options_.border_px, w / 2 - 1, h / 2 - 1});
  mask_(cv::Rect(b, b, w - 2 * b, h - 2 * b)).setTo(255);

  // Longer tracks first (ties by id, so the order is deterministic): each claims a disc of
  // radius min_distance_px; a track inside a longer one's disc is dropped, new corners avoid them.
  const size_t n = cur_pts_.size();
  order_.resize(n);
  for (size_t i = 0; i < n; ++i) order_[i] = static_cast<int>(i);
  std::sort(order_.begin(), order_.end(), [this](int a, int b2) {
    return lengths_[a] != lengths_[b2] ? lengths_[a] > lengths_[b2] : ids_[a] < ids_[b2];
  });
  keep_.assign(n, 1);
  const int radius = static_cast<int>(std::lround(options_.min_distance_px));
  for (const int i : order_) {
    const cv::Point p(static_cast<int>(std::lround(cur_pts_[i].x)), static_cast<int>(std::lround(cur_pts_[i].y)));
    const bool free = p.x >= 0 && p.y >= 0 && p.x < w && p.y < h && mask_.at<uchar>(p) != 0;
    if (!free && options_.thin_tracks) {
      keep_[i] = 0;
      ++out.num_thinned;
      continue;
    }
    if (radius > 0) cv::circle(mask_, p, radius, cv::Scalar(0), cv::FILLED);
  }
  if (out.num_thinned > 0) compact();

  const int wanted = options_.max_features - static_cast<int>(cur_pts_.size());
  if (wanted <= 0 || (wanted < options_.detect_min_missing && has_previous_)) return;
  if (options_.min_contrast_stddev > 0.0) {
    cv::Scalar mean, stddev;
    cv::meanStdDev(grey_, mean, stddev);
    if (stddev[0] < options_.min_contrast_stddev) return;
  }
  detector_.detect(grey_, mask_, wanted, corners_);
  for (const cv::Point2f& c : corners_) {
    const Eigen::Vector2d xy = camera_.pixelToNormalized(Eigen::Vector2d(c.x, c.y));
    prev_pts_.push_back(c);
    prev_xy_.push_back(xy);
    cur_pts_.push_back(c);
    cur_xy_.push_back(xy);
    ids_.push_back(next_id_++);
    lengths_.push_back(0);  // becomes 1 below, with the +1 every surviving track gets
    if (options_.refine_against_template) {
      templates_.emplace_back(grey_, Eigen::Vector2d(c.x, c.y), options_.template_radius_px);
      template_warps_.push_back(Eigen::Matrix2d::Identity());
    }
  }
  out.num_new = static_cast<int>(corners_.size());
}

FrameFeatures FeatureTracker::track(const RgbdFrame& frame, const Eigen::Matrix3d* R_cprev_ccur) {
  const Clock::time_point t_start = Clock::now();
  const cv::Mat& image = frame.image;
  if (image.empty()) throw InputError("FeatureTracker::track: empty image at t_ns " + std::to_string(frame.t_ns));
  if (image.cols != camera_.width() || image.rows != camera_.height()) {
    throw InputError("FeatureTracker::track: image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + ", the camera is " + std::to_string(camera_.width()) + "x" +
                     std::to_string(camera_.height()));
  }
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    throw InputError("FeatureTracker::track: image must be CV_8UC1 or CV_8UC3 (BGR)");
  }
  if (frame.hasDepth() && (frame.depth.type() != CV_32FC1 || frame.depth.size() != image.size())) {
    throw InputError("FeatureTracker::track: depth must be CV_32FC1 and the image's size");
  }
  if (has_previous_ && frame.t_ns <= prev_t_ns_) {
    throw InputError("FeatureTracker::track: t_ns " + std::to_string(frame.t_ns) + " is not after the previous " +
                     std::to_string(prev_t_ns_));
  }

  FrameFeatures out;
  out.t_ns = frame.t_ns;
  out.features.reserve(static_cast<size_t>(options_.max_features));

  Clock::time_point t0 = Clock::now();
  // The previous image stays for the gain estimate (grey_ is refilled below).
  if (options_.klt_gain_compensation) std::swap(prev_grey_, grey_);
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey_, cv::COLOR_BGR2GRAY);
  } else {
    image.copyTo(grey_);  // a copy: the caller may reuse its buffer before the next frame
  }
  out.timing.detect_ms += msSince(t0);

  t0 = Clock::now();
  cv::buildOpticalFlowPyramid(grey_, cur_pyramid_, klt_window_, options_.klt_pyramid_levels, true);
  cur_pts_.clear();
  cur_xy_.clear();
  if (has_previous_ && !prev_pts_.empty()) trackPrevious(R_cprev_ccur, out);
  out.timing.track_ms = msSince(t0);

  t0 = Clock::now();
  if (options_.refine_against_template && !options_.defer_template_refinement) refineAgainstTemplates(cur_pts_, 1, out);
  out.timing.refine_ms = msSince(t0);

  t0 = Clock::now();
  rejectWithRansac(out);
  out.timing.ransac_ms = msSince(t0);
  out.num_tracked = static_cast<int>(cur_pts_.size());

  t0 = Clock::now();
  thinAndDetect(out);
  out.num_tracked -= out.num_thinned;
  out.timing.detect_ms += msSince(t0);

  t0 = Clock::now();
  const double dt_s = has_previous_ ? 1e-9 * static_cast<double>(frame.t_ns - prev_t_ns_) : 0.0;
  const bool rotation_velocity = options_.new_feature_gyro_velocity && R_cprev_ccur != nullptr;
  const size_t n = cur_pts_.size();
  for (size_t i = 0; i < n; ++i) {
    TrackedFeature f;
    f.id = ids_[i];
    f.track_length = ++lengths_[i];
    f.uv = Eigen::Vector2d(cur_pts_[i].x, cur_pts_[i].y);
    f.xy = cur_xy_[i];
    if (f.track_length > 1 && dt_s > 0.0) {
      f.velocity_px_s = (f.uv - Eigen::Vector2d(prev_pts_[i].x, prev_pts_[i].y)) / dt_s;
      f.velocity_xy_s = (f.xy - prev_xy_[i]) / dt_s;
    } else if (rotation_velocity && dt_s > 0.0) {
      // The ray's direction in the previous frame, if the camera only turned.
      const Eigen::Vector3d p = *R_cprev_ccur * f.xy.homogeneous();
      if (p.z() > 1e-3) {
        const Eigen::Vector2d xy_prev = p.head<2>() / p.z();
        f.velocity_xy_s = (f.xy - xy_prev) / dt_s;
        f.velocity_px_s = (f.uv - camera_.normalizedToPixel(xy_prev)) / dt_s;
      }
    }
    if (frame.hasDepth()) {
      readFeatureDepth(frame.depth, &f);
      if (f.depth_m > 0.0) ++out.num_with_depth;
    }
    out.features.push_back(f);
  }
  out.timing.depth_ms = msSince(t0);

  // This frame becomes the previous one.
  std::swap(prev_pyramid_, cur_pyramid_);
  std::swap(prev_pts_, cur_pts_);
  std::swap(prev_xy_, cur_xy_);
  prev_t_ns_ = frame.t_ns;
  last_dt_s_ = dt_s;
  has_previous_ = true;
  out.timing.total_ms = msSince(t_start);
  return out;
}

void FeatureTracker::refineTracks(const RgbdFrame& frame, FrameFeatures* features) {
  if (!options_.refine_against_template || !options_.defer_template_refinement) return;
  const Clock::time_point t0 = Clock::now();
  // After track() the last frame's tracks are prev_pts_, in the order of its features.
  const size_t n = prev_pts_.size();
  bool same = has_previous_ && features->t_ns == prev_t_ns_ && features->features.size() == n;
  for (size_t i = 0; same && i < n; ++i) same = features->features[i].id == ids_[i];
  if (!same) {
    throw InputError("FeatureTracker::refineTracks: the features are not those track() returned last (t_ns " +
                     std::to_string(features->t_ns) + ")");
  }
  if (frame.t_ns != prev_t_ns_) {
    throw InputError("FeatureTracker::refineTracks: frame t_ns " + std::to_string(frame.t_ns) +
                     " is not the last tracked one, " + std::to_string(prev_t_ns_));
  }
  // Tracks new in this frame took their template here: nothing to refine.
  refineAgainstTemplates(prev_pts_, 2, *features);
  const bool depth = frame.hasDepth() && frame.depth.type() == CV_32FC1 && frame.depth.size() == grey_.size();
  for (size_t i = 0; i < n; ++i) {
    TrackedFeature& f = features->features[i];
    const Eigen::Vector2d uv(prev_pts_[i].x, prev_pts_[i].y);
    if (uv == f.uv) continue;  // not refined (f.uv holds the same float pixel)
    prev_xy_[i] = camera_.pixelToNormalized(uv);
    if (last_dt_s_ > 0.0) {
      f.velocity_px_s += (uv - f.uv) / last_dt_s_;
      f.velocity_xy_s += (prev_xy_[i] - f.xy) / last_dt_s_;
    }
    f.uv = uv;
    f.xy = prev_xy_[i];
    if (depth) {
      const bool had = f.depth_m > 0.0;
      readFeatureDepth(frame.depth, &f);
      features->num_with_depth += (f.depth_m > 0.0 ? 1 : 0) - (had ? 1 : 0);
    }
  }
  const double ms = msSince(t0);
  features->timing.refine_ms += ms;
  features->timing.total_ms += ms;
}

void FeatureTracker::readFeatureDepth(const cv::Mat& depth, TrackedFeature* f) const {
  const DepthReading reading = readDepth(depth, depthPixel(*f), options_.depth);
  f->depth_m = reading.depth_m;
  // Per unit of the normalized plane: u = fx x + cx, v = fy y + cy (the distortion's share of
  // the Jacobian left out).
  f->depth_gradient_xy = reading.gradient_m_px.cwiseProduct(Eigen::Vector2d(camera_.fx(), camera_.fy()));
}

Eigen::Vector2d FeatureTracker::depthPixel(const TrackedFeature& f) const {
  if (options_.depth_time_offset_s == 0.0 && options_.rolling_shutter_readout_s == 0.0) return f.uv;
  const double dt = options_.depth_time_offset_s -
                    rollingShutterRowTime(f.uv.y(), camera_.height(), options_.rolling_shutter_readout_s);
  return f.uv + f.velocity_px_s * dt;
}

}  // namespace rgbdvio
