// Front end on known geometry: textured planes rendered with exact homographies (no simulator),
// so every tracked pixel and depth has a ground truth.
#include "shared_data.h"
#include "test_frontend_scene.h"

#include <rgbdvio/error.h>
#include <rgbdvio/frontend/depth_association.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/frontend/keyframe_selector.h>
#include <rgbdvio/frontend/patch_template.h>
#include <rgbdvio/frontend/rolling_shutter.h>
#include <rgbdvio/geometry/so3.h>

#include <opencv2/calib3d.hpp>

#include <gtest/gtest.h>

#include "test_helpers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

namespace rgbdvio {
namespace {
using test::quantile;

using test::PlaneScene;
using test::TexturedPlane;

constexpr int64_t kFramePeriodNs = 33'333'333;  // 30 Hz

double deg(double d) {
  return d * M_PI / 180.0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// A slow hand-held sideways sweep: 1 cm and a little yaw and roll per frame.
Transform sweepPose(int k) {
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.0, deg(0.15) * k, deg(0.05) * k));
  return Transform(R, Eigen::Vector3d(0.01 * k, 0.002 * k, 0.0));
}

TEST(FeatureTrackerOptions, ValidateRejectsOutOfRangeFields) {
  FeatureTrackerOptions o;
  EXPECT_NO_THROW(o.validate());
  o.klt_window_px = 20;  // even
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.ransac_threshold_px = 0.0;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.depth.max_depth_m = 0.1;  // below min_depth_m
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.klt_backward_levels = o.klt_pyramid_levels + 1;  // more than the pyramid has
  EXPECT_THROW(o.validate(), ConfigError);
  o.klt_backward_levels = -2;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.template_radius_px = 1;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.template_min_zncc = 1.5;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.template_max_correction_px = 0.0;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.template_epsilon_px = 0.0;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.template_max_iterations = 0;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.max_features = 0;
  EXPECT_THROW(FeatureTracker(PinholeCamera(640, 480, 500, 500, 320, 240), o), ConfigError);
}

TEST(FeatureTracker, RejectsFramesThatBreakTheContract) {
  FeatureTracker tracker(PinholeCamera(640, 480, 500, 500, 320, 240));
  RgbdFrame f;
  f.t_ns = 10;
  EXPECT_THROW(tracker.track(f), InputError);  // empty image
  f.image = cv::Mat::zeros(240, 320, CV_8UC1);
  EXPECT_THROW(tracker.track(f), InputError);  // wrong size
  f.image = cv::Mat::zeros(480, 640, CV_16UC1);
  EXPECT_THROW(tracker.track(f), InputError);  // wrong type
  f.image = cv::Mat::zeros(480, 640, CV_8UC1);
  f.depth = cv::Mat::zeros(480, 640, CV_16UC1);
  EXPECT_THROW(tracker.track(f), InputError);  // depth not metres in float
  f.depth = cv::Mat();
  EXPECT_NO_THROW(tracker.track(f));
  EXPECT_THROW(tracker.track(f), InputError);  // same timestamp again
}

TEST(DepthAssociation, MedianWithinRangeAndRefusedOnEdgesAndHoles) {
  DepthAssociationOptions o;  // 5×5 window, [0.3, 5] m, ≥ 50 % valid, spread ≤ 8 %
  cv::Mat depth(100, 100, CV_32F, cv::Scalar(2.0f));
  depth(cv::Rect(50, 0, 50, 100)).setTo(3.0f);  // a step edge at u = 50
  depth.at<float>(20, 20) = 9.0f;               // one wild reading: the median ignores it...
  depth.at<float>(20, 21) = std::numeric_limits<float>::quiet_NaN();
  // ...but not the spread check, so place the outlier where the range check drops it (9 > 5 m).
  EXPECT_DOUBLE_EQ(associateDepth(depth, {20.0, 20.0}, o), 2.0);
  EXPECT_DOUBLE_EQ(associateDepth(depth, {75.0, 50.0}, o), 3.0);
  EXPECT_DOUBLE_EQ(associateDepth(depth, {50.0, 50.0}, o), 0.0);  // straddles the edge
  EXPECT_DOUBLE_EQ(associateDepth(depth, {48.0, 50.0}, o), 0.0);  // still within 2 px of it
  EXPECT_DOUBLE_EQ(associateDepth(depth, {47.0, 50.0}, o), 2.0);  // window clear of the edge

  cv::Mat holes(100, 100, CV_32F, cv::Scalar(0.0f));
  for (int v = 0; v < 100; v += 2) holes.row(v).setTo(1.0f);      // even rows valid
  EXPECT_DOUBLE_EQ(associateDepth(holes, {10.0, 11.0}, o), 0.0);  // 10/25 valid < 50 %
  EXPECT_DOUBLE_EQ(associateDepth(holes, {10.0, 10.0}, o), 1.0);  // 15/25 valid

  cv::Mat near(10, 10, CV_32F, cv::Scalar(0.2f));  // closer than the sensor's minimum
  EXPECT_DOUBLE_EQ(associateDepth(near, {5.0, 5.0}, o), 0.0);
  EXPECT_DOUBLE_EQ(associateDepth(cv::Mat(), {5.0, 5.0}, o), 0.0);
  EXPECT_DOUBLE_EQ(associateDepth(depth, {-3.0, 5.0}, o), 0.0);
}

// A slanted plane z = 2 + 0.01 u + 0.004 v m: the window's median is the depth at the centre
// pixel; with subpixel_slope the depth at the feature itself, also where readings are missing.
TEST(DepthAssociation, SubpixelSlopeGivesTheDepthAtTheFeatureOnASlantedSurface) {
  cv::Mat depth(60, 60, CV_32F);
  const auto plane = [](double u, double v) { return 2.0 + 0.01 * u + 0.004 * v; };
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) = static_cast<float>(plane(u, v));
  }
  DepthAssociationOptions o;
  const Eigen::Vector2d uv(20.4, 30.3);
  EXPECT_NEAR(associateDepth(depth, uv, o), plane(20.0, 30.0), 1e-6);  // the centre pixel's
  o.subpixel_slope = true;
  EXPECT_NEAR(associateDepth(depth, uv, o), plane(uv.x(), uv.y()), 1e-5);
  EXPECT_NEAR(associateDepth(depth, {29.6, 10.5}, o), plane(29.6, 10.5), 1e-5);  // rounds up
  depth.at<float>(29, 18) = 0.0f;  // holes make the window asymmetric
  depth.at<float>(31, 21) = std::numeric_limits<float>::quiet_NaN();
  depth.at<float>(28, 22) = 0.0f;
  EXPECT_NEAR(associateDepth(depth, uv, o), plane(uv.x(), uv.y()), 1e-5);
  // A single-pixel window has no slope to measure: the reading stands.
  o.window_radius_px = 0;
  EXPECT_NEAR(associateDepth(depth, uv, o), plane(20.0, 30.0), 1e-6);
}

// readDepth's slope is the window's least-squares plane, in metres per pixel, with or without
// subpixel_slope; none where the reading is refused or the window is one pixel.
TEST(DepthAssociation, ReadsTheDepthImagesSlopeAtTheFeature) {
  cv::Mat depth(60, 60, CV_32F);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) = static_cast<float>(2.0 + 0.01 * u - 0.004 * v);
  }
  DepthAssociationOptions o;
  DepthReading r = readDepth(depth, {20.4, 30.3}, o);
  EXPECT_NEAR(r.depth_m, 2.0 + 0.01 * 20 - 0.004 * 30, 1e-6);
  EXPECT_NEAR(r.gradient_m_px.x(), 0.01, 1e-6);
  EXPECT_NEAR(r.gradient_m_px.y(), -0.004, 1e-6);
  depth.at<float>(29, 18) = 0.0f;  // a hole: the plane still fits the others
  o.subpixel_slope = true;
  r = readDepth(depth, {20.4, 30.3}, o);
  EXPECT_NEAR(r.gradient_m_px.x(), 0.01, 1e-5);
  EXPECT_NEAR(r.gradient_m_px.y(), -0.004, 1e-5);
  EXPECT_DOUBLE_EQ(r.depth_m, associateDepth(depth, {20.4, 30.3}, o));
  depth(cv::Rect(40, 0, 20, 60)).setTo(4.0f);  // a step: refused, no slope
  r = readDepth(depth, {40.0, 30.0}, o);
  EXPECT_EQ(r.depth_m, 0.0);
  EXPECT_EQ(r.gradient_m_px, Eigen::Vector2d::Zero());
  o.window_radius_px = 0;
  r = readDepth(depth, {20.0, 30.0}, o);
  EXPECT_GT(r.depth_m, 0.0);
  EXPECT_EQ(r.gradient_m_px, Eigen::Vector2d::Zero());
}

struct SweepStats {
  std::vector<double> errors_px;
  std::vector<int> ages;  ///< track length of each entry of errors_px
  std::vector<bool> refined;  ///< whether refineTracks() ran on the frame of each entry
  std::vector<double> depth_errors_m;
  int num_with_depth = 0;
  int num_tracked_obs = 0;
  int initial_survivors = 0;
  int initial_count = 0;
};

/// Tracks the two-plane scene along the sweep and compares every feature with its ray-cast truth.
/// With refine_every > 0, refineTracks() runs on every refine_every-th frame.
SweepStats runSweep(const PlaneScene& scene, int num_frames, double depth_noise_m, bool colour,
                    const FeatureTrackerOptions& options = {}, int refine_every = 0) {
  FeatureTracker tracker(scene.camera, options);
  std::map<uint64_t, Eigen::Vector3d> X_w_of_id;
  std::map<uint64_t, int> last_length;
  SweepStats s;
  std::vector<uint64_t> initial_ids;
  FrameFeatures last;
  for (int k = 0; k < num_frames; ++k) {
    const Transform T_w_c = sweepPose(k);
    RgbdFrame frame = scene.render(T_w_c, k * kFramePeriodNs, depth_noise_m, 100 + k);
    if (colour) cv::cvtColor(frame.image, frame.image, cv::COLOR_GRAY2BGR);
    FrameFeatures ff = tracker.track(frame);
    const bool refined = refine_every > 0 && k % refine_every == 0;
    if (refined) tracker.refineTracks(frame, &ff);
    uint64_t prev_id = 0;
    for (size_t i = 0; i < ff.features.size(); ++i) {
      const TrackedFeature& f = ff.features[i];
      if (i > 0) {
        EXPECT_GT(f.id, prev_id) << "features must be sorted by unique id";
      }
      prev_id = f.id;
      if (f.track_length == 1) {
        EXPECT_EQ(X_w_of_id.count(f.id), 0u) << "a new feature reused id " << f.id;
        Eigen::Vector3d X;
        if (scene.raycast(T_w_c, f.uv, &X, nullptr)) X_w_of_id[f.id] = X;
      } else {
        EXPECT_EQ(f.track_length, last_length[f.id] + 1) << "id " << f.id << " skipped a frame";
        const auto it = X_w_of_id.find(f.id);
        if (it != X_w_of_id.end()) {
          const Eigen::Vector3d X_c = T_w_c.inverse() * it->second;
          s.errors_px.push_back((scene.camera.project(X_c) - f.uv).norm());
          s.ages.push_back(f.track_length);
          s.refined.push_back(refined);
          ++s.num_tracked_obs;
          if (f.depth_m > 0.0) s.depth_errors_m.push_back(std::abs(f.depth_m - X_c.z()));
        }
      }
      if (f.depth_m > 0.0) ++s.num_with_depth;
      // xy is the undistorted ray of uv.
      EXPECT_LT((scene.camera.normalizedToPixel(f.xy) - f.uv).norm(), 1e-6);
      last_length[f.id] = f.track_length;
    }
    if (k == 0) {
      for (const auto& f : ff.features) initial_ids.push_back(f.id);
    }
    last = ff;
  }
  s.initial_count = static_cast<int>(initial_ids.size());
  for (const auto& f : last.features) {
    if (std::find(initial_ids.begin(), initial_ids.end(), f.id) != initial_ids.end()) ++s.initial_survivors;
  }
  return s;
}

TEST(FeatureTracker, TracksAgreeWithTrueProjectionsAndIdsAreStable) {
  const PlaneScene scene = test::twoPlaneScene();
  const double sigma_depth = 0.01;
  const SweepStats s = runSweep(scene, 20, sigma_depth, false);
  const double med = median(s.errors_px);
  const double p95 = quantile(s.errors_px, 0.95);
  std::printf(
      "[ frontend ] sweep: %d tracked observations, error median %.3f px, p95 %.3f px; %d/%d frame-0 "
      "features alive at frame 19\n",
      s.num_tracked_obs, med, p95, s.initial_survivors, s.initial_count);
  ASSERT_GT(s.num_tracked_obs, 1000);
  // Frame-to-frame KLT on a sharp, noise-free texture is sub-pixel; 0.2 px median over tracks of
  // up to 19 frames allows the random-walk drift of ~0.03 px per step.
  EXPECT_LT(med, 0.2);
  // The tail holds the features at the near card's occlusion edge; 95 % must still be within 1 px.
  EXPECT_LT(p95, 1.0);
  // The sweep moves the view by ~40 px at 4 m and ~130 px at 1.5 m: most frame-0 features stay
  // in view and must keep their ids (thinning and edges lose a few).
  EXPECT_GT(s.initial_survivors, 0.6 * s.initial_count);

  // Depth: the median of ≥ 13 readings with σ = 1 cm has σ_med ≈ 1.25 σ / √13 ≈ 3.5 mm; 1.5 cm
  // is > 4 σ_med. Features whose window straddles the card edge are refused, not averaged.
  ASSERT_GT(s.depth_errors_m.size(), 0.9 * s.num_tracked_obs);
  const double depth_p99 = quantile(s.depth_errors_m, 0.99);
  std::printf("[ frontend ] depth: %zu with depth, error median %.4f m, p99 %.4f m (σ = %.3f m)\n",
              s.depth_errors_m.size(), median(s.depth_errors_m), depth_p99, sigma_depth);
  EXPECT_LT(median(s.depth_errors_m), sigma_depth);
  EXPECT_LT(depth_p99, 1.5 * sigma_depth);
}

// A smooth texture of w × h grey levels, magnified by `scale` about c and moved by d: a sum of
// sinusoids (wavelengths 7-30 px) evaluated at c + (x − c − d) / scale, so the motion is exact,
// free of any resampling error.
cv::Mat sinusoidTexture(int w, int h, uint64_t seed, const Eigen::Vector2d& d = Eigen::Vector2d::Zero(),
                        double scale = 1.0, const Eigen::Vector2d& c = Eigen::Vector2d::Zero()) {
  cv::RNG rng(seed);
  struct Wave {
    double kx, ky, phase, amplitude;
  };
  std::vector<Wave> waves;
  for (int k = 0; k < 12; ++k) {
    const double wavelength = rng.uniform(7.0, 30.0), angle = rng.uniform(0.0, M_PI);
    waves.push_back({2.0 * M_PI / wavelength * std::cos(angle), 2.0 * M_PI / wavelength * std::sin(angle),
                     rng.uniform(0.0, 2.0 * M_PI), rng.uniform(5.0, 15.0)});
  }
  cv::Mat out(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double sx = c.x() + (x - c.x() - d.x()) / scale, sy = c.y() + (y - c.y() - d.y()) / scale;
      double v = 128.0;
      for (const Wave& wv : waves) v += wv.amplitude * std::sin(wv.kx * sx + wv.ky * sy + wv.phase);
      out.at<uchar>(y, x) = cv::saturate_cast<uchar>(v);
    }
  }
  return out;
}

TEST(PatchTemplate, FindsASubPixelShiftUnderAnExposureChange) {
  const cv::Mat img = sinusoidTexture(200, 160, 3);
  const Eigen::Vector2d uv(100.0, 80.0);
  const PatchTemplate tpl(img, uv, 7);
  ASSERT_TRUE(tpl.valid());
  for (const Eigen::Vector2d& d : {Eigen::Vector2d(0.3, -0.6), Eigen::Vector2d(-1.7, 2.2), Eigen::Vector2d(0.0, 0.0)}) {
    cv::Mat moved = sinusoidTexture(200, 160, 3, d);
    moved.convertTo(moved, CV_8U, 1.3, -15.0);  // brighter, more contrast: ZNCC does not mind
    // Started 1 px off, as a KLT result with a full pixel of drift would be.
    const PatchRefinement r = tpl.refine(moved, uv + d + Eigen::Vector2d(0.8, -0.6));
    ASSERT_TRUE(r.converged) << d.transpose();
    EXPECT_LT((r.uv - (uv + d)).norm(), 0.03) << d.transpose() << " → " << (r.uv - uv).transpose();
    EXPECT_GT(r.zncc, 0.98);
  }
}

TEST(PatchTemplate, FollowsAPatchThatGrowsAsTheCameraApproaches) {
  // 15 % larger and moved, as a surface 2 m ahead looks after 0.3 m of walking towards it. A
  // shift alone aligns the patch's edges, not its centre; the affine warp finds both.
  const Eigen::Vector2d uv(100.0, 80.0), d(0.6, -0.4);
  const cv::Mat img = sinusoidTexture(200, 160, 5);
  const cv::Mat grown = sinusoidTexture(200, 160, 5, d, 1.15, uv);
  const PatchTemplate tpl(img, uv, 7);
  ASSERT_TRUE(tpl.valid());
  const PatchRefinement affine = tpl.refine(grown, uv + d + Eigen::Vector2d(0.5, 0.5));
  ASSERT_TRUE(affine.converged);
  EXPECT_LT((affine.uv - (uv + d)).norm(), 0.03) << (affine.uv - uv).transpose();
  EXPECT_LT((affine.A - 1.15 * Eigen::Matrix2d::Identity()).norm(), 0.02) << affine.A;
  EXPECT_GT(affine.zncc, 0.98);
  // Shift only: the scale change leaves the patch matching worse.
  const PatchRefinement shift = tpl.refine(grown, uv + d + Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Identity(), false);
  if (shift.converged) {
    EXPECT_LT(shift.zncc, affine.zncc);
  }
}

TEST(PatchTemplate, RefusesFlatPatchesAndDoesNotMatchAnotherTexture) {
  const cv::Mat flat(100, 100, CV_8UC1, cv::Scalar(128));
  EXPECT_FALSE(PatchTemplate(flat, {50.0, 50.0}, 7).valid());
  const cv::Mat img = sinusoidTexture(200, 160, 3);
  EXPECT_FALSE(PatchTemplate(img, {3.0, 80.0}, 7).valid());  // leaves the image
  EXPECT_FALSE(PatchTemplate(cv::Mat(100, 100, CV_32F, cv::Scalar(1.0f)), {50.0, 50.0}, 7).valid());  // not 8-bit
  const PatchTemplate tpl(img, {100.0, 80.0}, 7);
  ASSERT_TRUE(tpl.valid());
  const PatchRefinement r = tpl.refine(sinusoidTexture(200, 160, 99), {100.0, 80.0});
  EXPECT_TRUE(!r.converged || r.zncc < 0.5) << "zncc " << r.zncc;
  EXPECT_FALSE(tpl.refine(flat, {50.0, 50.0}).converged);
}

TEST(FeatureTracker, TemplateRefinementKeepsLongTracksFromDrifting) {
  const PlaneScene scene = test::twoPlaneScene();
  FeatureTrackerOptions frame_to_frame, refined;
  frame_to_frame.refine_against_template = false;
  refined.refine_against_template = true;
  const SweepStats plain = runSweep(scene, 60, 0.0, false, frame_to_frame);
  const SweepStats fixed = runSweep(scene, 60, 0.0, false, refined);
  const auto errorsOlderThan = [](const SweepStats& s, int lo, int hi) {
    std::vector<double> e;
    for (size_t i = 0; i < s.errors_px.size(); ++i) {
      if (s.ages[i] >= lo && s.ages[i] < hi) e.push_back(s.errors_px[i]);
    }
    return e;
  };
  for (const auto& [lo, hi] : {std::pair<int, int>{2, 3}, {3, 10}, {10, 30}, {30, 61}}) {
    std::printf("[ frontend ] track age %d-%d: median error %.3f px plain, %.3f px refined (%zu, %zu)\n", lo, hi - 1,
                median(errorsOlderThan(plain, lo, hi)), median(errorsOlderThan(fixed, lo, hi)),
                errorsOlderThan(plain, lo, hi).size(), errorsOlderThan(fixed, lo, hi).size());
  }
  // Frame-to-frame KLT drifts by some 0.03 px per frame (0.25 px median after 30-60 frames when
  // this was written); against the template the old tracks keep the error of a young one.
  const double plain_old = median(errorsOlderThan(plain, 30, 61));
  const double fixed_old = median(errorsOlderThan(fixed, 30, 61));
  ASSERT_GT(errorsOlderThan(fixed, 30, 61).size(), 1000u);
  EXPECT_LT(fixed_old, 0.5 * plain_old);
  EXPECT_LT(fixed_old, 1.5 * median(errorsOlderThan(fixed, 3, 10)));
}

TEST(FeatureTracker, DeferredRefinementCorrectsTheFramesItIsAskedFor) {
  // The estimator refines keyframes only (defer_template_refinement): between two refinements
  // the tracks follow KLT alone, and each refinement must bring the old tracks back onto their
  // templates, as refining every frame does.
  const PlaneScene scene = test::twoPlaneScene();
  FeatureTrackerOptions every, deferred, plain_options;
  deferred.defer_template_refinement = true;
  plain_options.refine_against_template = false;
  const SweepStats plain = runSweep(scene, 60, 0.01, false, plain_options);
  const SweepStats each = runSweep(scene, 60, 0.01, false, every);
  const SweepStats sparse = runSweep(scene, 60, 0.01, false, deferred, 6);
  const auto olderThan30 = [](const SweepStats& s, bool refined_only) {
    std::vector<double> e;
    for (size_t i = 0; i < s.errors_px.size(); ++i) {
      if (s.ages[i] >= 30 && (!refined_only || s.refined[i])) e.push_back(s.errors_px[i]);
    }
    return e;
  };
  const std::vector<double> e_plain = olderThan30(plain, false);
  const std::vector<double> e_each = olderThan30(each, false);
  const std::vector<double> e_sparse = olderThan30(sparse, true);
  const std::vector<double> e_between = olderThan30(sparse, false);
  std::printf(
      "[ frontend ] tracks 30-60 frames old: median error %.3f px KLT alone, %.3f refined every frame, "
      "%.3f on the frames refined every 6th (%zu), %.3f over all of that run's frames\n",
      median(e_plain), median(e_each), median(e_sparse), e_sparse.size(), median(e_between));
  ASSERT_GT(e_sparse.size(), 150u);
  EXPECT_LT(median(e_sparse), 0.5 * median(e_plain));
  EXPECT_LT(median(e_sparse), 1.3 * median(e_each));
  // The refined tracks' depth (read again at the refined pixel) keeps the sweep test's bound;
  // the pixel moves by under one, so this guards against a broken read, not a skipped one.
  EXPECT_LT(quantile(sparse.depth_errors_m, 0.99), 0.015);
}

TEST(FeatureTracker, RefineTracksRefusesAnotherFramesFeaturesAndIsANoOpUnlessDeferred) {
  const PlaneScene scene = test::twoPlaneScene();
  FeatureTrackerOptions deferred;
  deferred.defer_template_refinement = true;
  FeatureTracker tracker(scene.camera, deferred);
  const RgbdFrame f0 = scene.render(sweepPose(0), 0, 0.0, 1);
  const RgbdFrame f1 = scene.render(sweepPose(1), kFramePeriodNs, 0.0, 2);
  FrameFeatures first = tracker.track(f0);
  FrameFeatures second = tracker.track(f1);
  ASSERT_GT(second.features.size(), 50u);
  EXPECT_THROW(tracker.refineTracks(f1, &first), InputError);   // an older frame's features
  EXPECT_THROW(tracker.refineTracks(f0, &second), InputError);  // another frame
  FrameFeatures edited = second;
  edited.features.pop_back();
  EXPECT_THROW(tracker.refineTracks(f1, &edited), InputError);
  tracker.refineTracks(f1, &second);
  EXPECT_GT(second.num_refined, 0);

  // Without the option, track() has refined already and refineTracks() changes nothing.
  FeatureTracker eager(scene.camera);
  eager.track(f0);
  FrameFeatures e1 = eager.track(f1);
  const FrameFeatures before = e1;
  eager.refineTracks(f1, &e1);
  ASSERT_EQ(e1.features.size(), before.features.size());
  for (size_t i = 0; i < e1.features.size(); ++i) EXPECT_EQ(e1.features[i].uv, before.features[i].uv);
  EXPECT_EQ(e1.num_refined, before.num_refined);
}

TEST(FeatureTracker, BackwardPassAtFullResolutionOnlyKeepsTheSameGoodTracks) {
  // The forward-backward check with a one-level backward pass (klt_backward_levels = 0, the
  // default) must keep as many tracks as with the full pyramid (−1) and reject the bad ones at
  // the near card's occlusion edge just as well: the same bounds as the test above.
  const PlaneScene scene = test::twoPlaneScene();
  ASSERT_EQ(FeatureTrackerOptions{}.klt_backward_levels, 0);
  FeatureTrackerOptions full_pyramid;
  full_pyramid.klt_backward_levels = -1;
  const SweepStats full = runSweep(scene, 20, 0.0, false, full_pyramid);
  const SweepStats single = runSweep(scene, 20, 0.0, false);
  std::printf("[ frontend ] backward pass over %d / 1 levels: %d / %d tracked observations, p95 error %.3f / %.3f px\n",
              full_pyramid.klt_pyramid_levels + 1, full.num_tracked_obs, single.num_tracked_obs,
              quantile(full.errors_px, 0.95), quantile(single.errors_px, 0.95));
  EXPECT_GT(single.num_tracked_obs, 0.97 * full.num_tracked_obs);
  EXPECT_LT(median(single.errors_px), 0.2);
  EXPECT_LT(quantile(single.errors_px, 0.95), 1.0);
  EXPECT_GT(single.initial_survivors, 0.6 * single.initial_count);
}

TEST(FeatureTracker, EssentialMatrixFromTracksRecoversTheTrueRotation) {
  // The real clip has no baseline (see test_frontend_euroc.cpp), so the essential-matrix check
  // runs here: the sweep translates 10 cm between frames 0 and 10 in front of planes at 1.5 and 4 m.
  const PlaneScene scene = test::twoPlaneScene();
  FeatureTracker tracker(scene.camera);
  std::map<uint64_t, Eigen::Vector2d> xy0;
  std::vector<cv::Point2d> p0, p10;
  for (int k = 0; k <= 10; ++k) {
    const FrameFeatures ff = tracker.track(scene.render(sweepPose(k), k * kFramePeriodNs, 0.0, 1, false));
    for (const auto& f : ff.features) {
      if (k == 0) xy0[f.id] = f.xy;
      if (k == 10 && xy0.count(f.id) > 0) {
        p0.emplace_back(xy0[f.id].x(), xy0[f.id].y());
        p10.emplace_back(f.xy.x(), f.xy.y());
      }
    }
  }
  ASSERT_GT(p0.size(), 50u);
  cv::Mat mask;
  const double f = scene.camera.focalLength();
  const cv::Mat E = cv::findEssentialMat(p0, p10, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999, 1.0 / f, 1000, mask);
  ASSERT_EQ(E.rows, 3);
  cv::Mat R_cv, t_cv;
  cv::recoverPose(E, p0, p10, cv::Mat::eye(3, 3, CV_64F), R_cv, t_cv, mask);
  Eigen::Matrix3d R_c10_c0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_c10_c0(r, c) = R_cv.at<double>(r, c);
  const Eigen::Matrix3d R_c0_c10 = sweepPose(10).rotationMatrix();  // frame 0 is the world
  const double error_deg = logSO3(R_c10_c0 * R_c0_c10).norm() * 180.0 / M_PI;
  const Eigen::Vector3d t_true = -(R_c0_c10.transpose() * sweepPose(10).translation()).normalized();
  const Eigen::Vector3d t_est(t_cv.at<double>(0), t_cv.at<double>(1), t_cv.at<double>(2));
  const double t_error_deg = std::acos(std::clamp(t_est.normalized().dot(t_true), -1.0, 1.0)) * 180.0 / M_PI;
  std::printf(
      "[ frontend ] essential matrix over frames 0-10 (%zu tracks, true rotation %.2f deg): rotation error "
      "%.4f deg, translation direction error %.2f deg\n",
      p0.size(), logSO3(R_c0_c10).norm() * 180.0 / M_PI, error_deg, t_error_deg);
  // Measured 0.30° (rotation) and 1.2° (direction): with a 65° field of view and a 10 cm
  // baseline, yaw trades against sideways translation (the bas-relief ambiguity), so the
  // rotation error follows the direction error. 0.5° keeps margin; a transposed or inverted
  // convention would show 2 × 1.58° = 3.2°, outliers in the tracks several degrees.
  EXPECT_LT(error_deg, 0.5);
  EXPECT_LT(t_error_deg, 5.0);
}

TEST(FeatureTracker, ColourInputTracksLikeGrey) {
  const PlaneScene scene = test::twoPlaneScene();
  const SweepStats grey = runSweep(scene, 6, 0.0, false);
  const SweepStats colour = runSweep(scene, 6, 0.0, true);
  // BGR2GRAY of a grey image replicated in three channels returns the same grey image.
  EXPECT_EQ(grey.num_tracked_obs, colour.num_tracked_obs);
  EXPECT_DOUBLE_EQ(median(grey.errors_px), median(colour.errors_px));
}

TEST(FeatureTracker, RansacRejectsAPatchMovingAgainstTheScene) {
  // Three depths (4 m, 1.5 m, 2.2 m): with the background plane alone a patch that moves
  // coherently would fit F = [e']ₓ H_plane for a wrong epipole e'; the cards pin e' down.
  PlaneScene scene = test::twoPlaneScene();
  scene.planes[1] = TexturedPlane::frontoParallel(test::makeTexture(300, 300, 8), {-0.4, 0.0, 1.5}, 0.0025);
  scene.planes.push_back(TexturedPlane::frontoParallel(test::makeTexture(240, 240, 9), {0.5, 0.45, 2.2}, 0.0025));
  // A high-contrast random checkerboard (11 px cells, slightly blurred): strong corners that
  // goodFeaturesToTrack ranks with the scene's best.
  cv::Mat cells(10, 10, CV_8U);
  cv::RNG(99).fill(cells, cv::RNG::UNIFORM, 0, 2);
  cv::Mat patch;
  cv::resize(cells * 200 + 25, patch, cv::Size(110, 110), 0, 0, cv::INTER_NEAREST);
  cv::GaussianBlur(patch, patch, cv::Size(0, 0), 1.0);
  // Room for corners on the patch besides the scene's (the default 150 fill the view at frame 0).
  FeatureTrackerOptions o;
  o.max_features = 300;
  o.min_distance_px = 20.0;
  FeatureTracker tracker(scene.camera, o);
  int inside_new = 0;
  int inside_tracked = 0;
  int rejected = 0;
  for (int k = 0; k < 15; ++k) {
    RgbdFrame frame = scene.render(sweepPose(2 * k), k * kFramePeriodNs, 0.0, 1, false);
    // The camera moves right 2 cm per frame (scene flows left by 2-7 px, epipolar lines near
    // horizontal); the patch slides down 8 px per frame, far off every epipolar line. (At 3-5 px
    // per frame a wrong F that fits the patch and most of the scene sometimes wins at this
    // baseline: a coherent moving object is F-RANSAC's hard case, see docs/frontend.md.)
    const cv::Rect roi(420, 40 + 8 * k, patch.cols, patch.rows);
    patch.copyTo(frame.image(roi));
    const FrameFeatures ff = tracker.track(frame);
    rejected += ff.num_rejected_ransac;
    const cv::Rect inner(roi.x + 12, roi.y + 12, roi.width - 24, roi.height - 24);
    for (const auto& f : ff.features) {
      if (!inner.contains(cv::Point(static_cast<int>(f.uv.x()), static_cast<int>(f.uv.y())))) continue;
      (f.track_length == 1 ? inside_new : inside_tracked)++;
    }
  }
  std::printf("[ frontend ] moving patch: %d new corners on it, %d tracked on it, %d RANSAC rejections\n", inside_new,
              inside_tracked, rejected);
  ASSERT_GT(inside_new, 10) << "the patch must offer corners for the test to mean anything";
  // Every patch corner KLT follows is an outlier; a few can sit near an epipolar line for one
  // frame (the line through the patch is not exactly horizontal): allow 10 %.
  EXPECT_LE(inside_tracked, 0.1 * inside_new);
  EXPECT_GE(rejected, inside_new / 2);
}

TEST(FeatureTracker, BlankAndDarkFramesGiveFewFeaturesAndRecover) {
  const PlaneScene scene = test::twoPlaneScene();
  FeatureTracker tracker(scene.camera);
  int64_t t = 0;
  const FrameFeatures textured = tracker.track(scene.render(sweepPose(0), t += kFramePeriodNs));
  EXPECT_GT(textured.features.size(), 100u);

  cv::RNG rng(5);
  std::vector<cv::Mat> poor;
  poor.push_back(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));  // blank wall
  poor.push_back(cv::Mat::zeros(480, 640, CV_8UC1));            // darkness
  cv::Mat dark_noise(480, 640, CV_8UC1);
  rng.fill(dark_noise, cv::RNG::UNIFORM, 0, 3);  // sensor noise in the dark, std ≈ 0.8 levels
  poor.push_back(dark_noise);
  for (size_t i = 0; i < poor.size(); ++i) {
    RgbdFrame f;
    f.t_ns = t += kFramePeriodNs;
    f.image = poor[i];
    f.depth = cv::Mat::zeros(480, 640, CV_32F);
    const FrameFeatures ff = tracker.track(f);
    EXPECT_LE(ff.features.size(), 10u) << "poor frame " << i;
    EXPECT_EQ(ff.num_with_depth, 0) << "poor frame " << i;
  }
  // Heavy motion blur (a 61-px horizontal smear) after a sharp frame: the tracks must not survive
  // as garbage, whatever corners the smear still offers; no throw either way.
  const FrameFeatures sharp = tracker.track(scene.render(sweepPose(1), t += kFramePeriodNs));
  EXPECT_GT(sharp.num_new, 100);
  RgbdFrame smeared = scene.render(sweepPose(2), t += kFramePeriodNs);
  cv::blur(smeared.image, smeared.image, cv::Size(61, 1));
  const FrameFeatures after_blur = tracker.track(smeared);
  std::printf("[ frontend ] motion blur: %d of %zu tracks carried, %d new corners\n", after_blur.num_tracked,
              sharp.features.size(), after_blur.num_new);
  const FrameFeatures back = tracker.track(scene.render(sweepPose(3), t += kFramePeriodNs));
  EXPECT_GT(back.features.size(), 100u) << "tracking must resume when texture returns";
}

TEST(KeyframeSelector, PureRotationIsNotAKeyframeButTranslationIs) {
  PlaneScene scene;
  scene.planes.push_back(TexturedPlane::frontoParallel(test::makeTexture(1600, 1200, 3), {0.0, 0.0, 3.0}, 0.0035));
  const double f = scene.camera.focalLength();

  // Pure rotation: 0.6° of yaw per frame → ~5 px of raw flow per frame, 50 px after 10 frames.
  FeatureTracker rot_tracker(scene.camera);
  KeyframeSelector compensated(f);
  KeyframeSelector raw(f);
  int raw_keyframes = 0;
  for (int k = 0; k <= 10; ++k) {
    const Transform T_w_c(expSO3(Eigen::Vector3d(0.0, deg(0.6) * k, 0.0)), Eigen::Vector3d::Zero());
    const FrameFeatures ff = rot_tracker.track(scene.render(T_w_c, k * kFramePeriodNs, 0.0, 1, false));
    // Rotation since the keyframe (frame 0, the only keyframe when compensation works).
    const Eigen::Matrix3d R_ckf_ccur = T_w_c.rotationMatrix();
    const KeyframeDecision d = compensated.decide(ff, &R_ckf_ccur);
    if (k == 0) {
      EXPECT_EQ(d.reason, KeyframeReason::first_frame);
      raw.decide(ff);
      continue;
    }
    EXPECT_FALSE(d.is_keyframe) << "frame " << k << " parallax " << d.mean_parallax_px << " px";
    // KLT error only (sub-pixel), against 5k px of raw flow.
    EXPECT_LT(d.mean_parallax_px, 1.0) << "frame " << k;
    if (raw.decide(ff).is_keyframe) ++raw_keyframes;
  }
  EXPECT_GE(raw_keyframes, 1) << "without compensation the rotation must look like parallax";

  // Translation: 2.5 cm per frame sideways at 3 m → 4.2 px per frame; keyframe once ≥ 10 px.
  FeatureTracker tr_tracker(scene.camera);
  KeyframeSelector selector(f);
  int first_parallax_keyframe = -1;
  for (int k = 0; k <= 8; ++k) {
    const Transform T_w_c(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.025 * k, 0.0, 0.0));
    const FrameFeatures ff = tr_tracker.track(scene.render(T_w_c, k * kFramePeriodNs, 0.0, 1, false));
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    const KeyframeDecision d = selector.decide(ff, &I);
    if (d.reason == KeyframeReason::parallax && first_parallax_keyframe < 0) first_parallax_keyframe = k;
  }
  // 500 px · 0.025 m · k / 3 m = 8.3 px at k = 2, 12.5 px at k = 3.
  EXPECT_EQ(first_parallax_keyframe, 3);

  // Losing the tracks (a blank frame) forces a keyframe.
  RgbdFrame blank;
  blank.t_ns = 100 * kFramePeriodNs;
  blank.image = cv::Mat(480, 640, CV_8UC1, cv::Scalar(90));
  const KeyframeDecision lost = selector.decide(tr_tracker.track(blank));
  EXPECT_TRUE(lost.is_keyframe);
  EXPECT_EQ(lost.reason, KeyframeReason::few_tracked);
}

/// Tracks a fast back-and-forth yaw and returns the fraction of features carried frame to frame.
double keptFractionUnderFastRotation(const PlaneScene& scene, double step_deg, bool use_gyro, int* lost = nullptr) {
  FeatureTrackerOptions o;
  o.use_gyro_prediction = use_gyro;
  FeatureTracker tracker(scene.camera, o);
  // Yaw in steps of step_deg: 0, +1, +2, +1, 0, −1, −2, −1, 0, ... (a hand shaking the camera).
  const int pattern[] = {0, 1, 2, 1, 0, -1, -2, -1};
  int carried = 0;
  int offered = 0;
  FrameFeatures previous;
  Eigen::Matrix3d R_w_cprev = Eigen::Matrix3d::Identity();
  const double border = o.border_px;
  for (int k = 0; k < 9; ++k) {
    const Eigen::Matrix3d R_w_c = expSO3(Eigen::Vector3d(0.0, deg(step_deg) * pattern[k % 8], 0.0));
    const Eigen::Matrix3d R_cprev_ccur = R_w_cprev.transpose() * R_w_c;
    const FrameFeatures ff = tracker.track(
        scene.render(Transform(R_w_c, Eigen::Vector3d::Zero()), k * kFramePeriodNs, 0.0, 1, false), &R_cprev_ccur);
    if (k > 0) {
      // Offered: previous features whose true position (pure rotation: the rotated ray) stays a
      // KLT half-window inside the image; carried: those the tracker kept (before thinning).
      for (const TrackedFeature& f : previous.features) {
        const Eigen::Vector3d p = R_cprev_ccur.transpose() * Eigen::Vector3d(f.xy.x(), f.xy.y(), 1.0);
        if (p.z() > 0.0 && scene.camera.isInImage(scene.camera.project(p), border)) ++offered;
      }
      carried += ff.num_tracked + ff.num_thinned;
    }
    previous = ff;
    R_w_cprev = R_w_c;
  }
  if (lost != nullptr) *lost = offered - carried;
  return offered > 0 ? static_cast<double>(carried) / offered : 0.0;
}

TEST(FeatureTracker, GyroPredictionKeepsTracksUnderFastRotation) {
  PlaneScene scene;
  scene.planes.push_back(TexturedPlane::frontoParallel(test::makeTexture(2000, 1400, 11), {0.0, 0.0, 2.0}, 0.003));
  std::printf("[ frontend ] fast yaw, fraction of tracks carried per frame (without / with gyro prediction):\n");
  double with_fast = 0.0;
  double without_fast = 0.0;
  for (const double step : {3.0, 6.0, 9.0}) {
    const double without = keptFractionUnderFastRotation(scene, step, false);
    const double with = keptFractionUnderFastRotation(scene, step, true);
    std::printf("[ frontend ]   %.0f deg/frame (%.0f px of flow): %.3f / %.3f\n", step,
                scene.camera.focalLength() * std::tan(deg(step)), without, with);
    with_fast = with;
    without_fast = without;
  }
  // At 9°/frame (~80 px of flow) the rotation-predicted start is exact up to the scene's finite
  // depth, which pure rotation does not see: ≥ 90 % must be carried (the rest leave the view).
  EXPECT_GT(with_fast, 0.9);
  EXPECT_GE(with_fast, without_fast);
}

// A feature new in a frame has no track; with new_feature_gyro_velocity its velocity is that of
// its ray under the given rotation, which for a turning camera and a far plane is the tracked
// features' velocity too; without it, zero. Tracked features are the same either way.
TEST(FeatureTracker, NewFeaturesGetTheGyroRotationsVelocity) {
  PlaneScene scene;
  scene.planes.push_back(TexturedPlane::frontoParallel(test::makeTexture(2000, 1400, 11), {0.0, 0.0, 2.0}, 0.003));
  const double rate = deg(60.0);  // rad/s about y
  const double dt = 1e-9 * static_cast<double>(kFramePeriodNs);
  for (const bool on : {false, true}) {
    FeatureTrackerOptions o;
    o.new_feature_gyro_velocity = on;
    o.max_features = 60;
    o.detect_min_missing = 1;
    FeatureTracker tracker(scene.camera, o);
    Eigen::Matrix3d R_w_cprev = Eigen::Matrix3d::Identity();
    FrameFeatures ff;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Matrix3d R_w_c = expSO3(Eigen::Vector3d(0.0, rate * dt * k, 0.0));
      const Eigen::Matrix3d R_cprev_ccur = R_w_cprev.transpose() * R_w_c;
      ff = tracker.track(scene.render(Transform(R_w_c, Eigen::Vector3d::Zero()), k * kFramePeriodNs, 0.0, 1, false),
                         k > 0 ? &R_cprev_ccur : nullptr);
      R_w_cprev = R_w_c;
    }
    int fresh = 0;
    int tracked = 0;
    for (const TrackedFeature& f : ff.features) {
      // The ray x was π(Exp(ω Δt) [x; 1]) a frame earlier (the camera turns by Exp(ω t)).
      const Eigen::Vector3d p = expSO3(Eigen::Vector3d(0.0, rate * dt, 0.0)) * f.xy.homogeneous();
      const Eigen::Vector2d expected = (f.xy - p.head<2>() / p.z()) / dt;
      if (f.track_length == 1) {
        ++fresh;
        if (on) {
          EXPECT_NEAR((f.velocity_xy_s - expected).norm(), 0.0, 1e-9) << "feature " << f.id;
          EXPECT_NEAR(f.velocity_px_s.x(), scene.camera.focalLength() * expected.x(),
                      0.05 * std::abs(scene.camera.focalLength() * expected.x()));
        } else {
          EXPECT_EQ(f.velocity_xy_s, Eigen::Vector2d::Zero());
        }
      } else {
        ++tracked;
        // KLT's velocity over one frame: within a third of a pixel per frame of the rotation's.
        EXPECT_NEAR((f.velocity_xy_s - expected).norm() * dt * scene.camera.focalLength(), 0.0, 0.3);
      }
    }
    EXPECT_GT(tracked, 20);
    EXPECT_GT(fresh, 0) << "the turn must bring new corners in at the image's edge";
  }
}

/// Two frames of a turn of 0.6° about y, the second one's grey levels times `gain`; the
/// second frame's features (its counters and pixels) with klt_gain_compensation `on`.
FrameFeatures trackThroughAGainStep(const PlaneScene& scene, double gain, bool on) {
  FeatureTrackerOptions o;
  o.klt_gain_compensation = on;
  o.refine_against_template = false;  // the KLT pass alone (the refinement is gain-invariant)
  FeatureTracker tracker(scene.camera, o);
  tracker.track(scene.render(Transform(), 0, 0.0, 1, false));
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.0, deg(0.6), 0.0));
  RgbdFrame next = scene.render(Transform(R, Eigen::Vector3d::Zero()), kFramePeriodNs, 0.0, 1, false);
  next.image.convertTo(next.image, CV_8U, gain);
  return tracker.track(next, &R);
}

TEST(FeatureTracker, GainCompensationKeepsTracksThroughAnExposureStep) {
  PlaneScene scene;
  scene.planes.push_back(TexturedPlane::frontoParallel(test::makeTexture(2000, 1400, 11), {0.0, 0.0, 2.0}, 0.003));
  for (const double gain : {1.25, 0.7}) {
    const FrameFeatures off = trackThroughAGainStep(scene, gain, false);
    const FrameFeatures on = trackThroughAGainStep(scene, gain, true);
    const int offered = on.num_tracked + on.num_lost_klt + on.num_rejected_fb + on.num_rejected_border +
                        on.num_rejected_ransac + on.num_thinned;
    std::printf("[ frontend ] gain %.2f: tracks kept %d (without compensation) / %d (with) of %d, gain found %.3f\n",
                gain, off.num_tracked + off.num_thinned, on.num_tracked + on.num_thinned, offered, on.klt_gain);
    EXPECT_NEAR(on.klt_gain, gain, 0.02 * gain);
    EXPECT_DOUBLE_EQ(off.klt_gain, 1.0);
    EXPECT_GE(on.num_tracked + on.num_thinned, static_cast<int>(0.9 * offered));
    EXPECT_GT(on.num_tracked + on.num_thinned, off.num_tracked + off.num_thinned);
  }
  // Without a change of brightness the option changes nothing.
  const FrameFeatures off = trackThroughAGainStep(scene, 1.0, false);
  const FrameFeatures on = trackThroughAGainStep(scene, 1.0, true);
  EXPECT_DOUBLE_EQ(on.klt_gain, 1.0);
  ASSERT_EQ(on.features.size(), off.features.size());
  for (size_t i = 0; i < on.features.size(); ++i) {
    EXPECT_EQ(on.features[i].id, off.features[i].id);
    EXPECT_EQ(on.features[i].uv, off.features[i].uv);
  }
}

TEST(KeyframeSelector, StillCameraGetsAKeyframeEveryMaxInterval) {
  // 60 features that never move, 30 Hz: no parallax, so only the interval makes keyframes.
  FrameFeatures ff;
  for (uint64_t id = 0; id < 60; ++id) {
    TrackedFeature f;
    f.id = id;
    f.xy = Eigen::Vector2d(0.01 * static_cast<double>(id % 10), 0.01 * static_cast<double>(id / 10));
    ff.features.push_back(f);
  }
  ff.num_tracked = 60;
  KeyframeSelectorOptions o;
  o.max_interval_s = 0.5;
  KeyframeSelector selector(460.0, o);
  std::vector<int> keyframes;
  for (int k = 0; k <= 45; ++k) {
    ff.t_ns = k * kFramePeriodNs;
    const KeyframeDecision d = selector.decide(ff);
    if (d.is_keyframe) {
      keyframes.push_back(k);
      if (k > 0) {
        EXPECT_EQ(d.reason, KeyframeReason::interval);
      }
    }
  }
  // The first frame at least 0.5 s after the keyframe: 15 frames are 0.499999995 s, so 16.
  EXPECT_EQ(keyframes, (std::vector<int>{0, 16, 32}));

  o.max_interval_s = 0.0;  // disabled: the first frame only
  KeyframeSelector never(460.0, o);
  int count = 0;
  for (int k = 0; k <= 45; ++k) {
    ff.t_ns = k * kFramePeriodNs;
    count += never.decide(ff).is_keyframe ? 1 : 0;
  }
  EXPECT_EQ(count, 1);
  o.max_interval_s = -1.0;
  EXPECT_THROW(KeyframeSelector(460.0, o), ConfigError);
}

// A camera turning in place: no parallax after de-rotation, while its features leave the image
// and new ones replace them. Once fewer than half of the keyframe's features are left, the next
// keyframe must come, before the window loses every track it shares with the last one.
TEST(KeyframeSelector, KeyframeWhenMostOfTheLastKeyframesFeaturesAreGone) {
  const auto frameWithIds = [](uint64_t first, uint64_t count, int64_t t_ns) {
    FrameFeatures ff;
    ff.t_ns = t_ns;
    for (uint64_t id = first; id < first + count; ++id) {
      TrackedFeature f;
      f.id = id;
      f.xy = Eigen::Vector2d(0.001 * static_cast<double>(id % 40), 0.001 * static_cast<double>(id / 40));
      ff.features.push_back(f);
    }
    ff.num_tracked = static_cast<int>(count);
    return ff;
  };
  KeyframeSelectorOptions o;
  KeyframeSelector selector(460.0, o);
  ASSERT_TRUE(selector.decide(frameWithIds(0, 100, 0)).is_keyframe);
  // 60 of the 100 still tracked (40 replaced by new ids): no keyframe yet.
  EXPECT_FALSE(selector.decide(frameWithIds(40, 100, kFramePeriodNs)).is_keyframe);
  // 45 of them left: below half.
  const KeyframeDecision d = selector.decide(frameWithIds(55, 100, 2 * kFramePeriodNs));
  EXPECT_TRUE(d.is_keyframe);
  EXPECT_EQ(d.reason, KeyframeReason::few_common);
  EXPECT_EQ(d.num_common, 45);

  o.min_common_fraction = 0.0;  // the absolute count alone (min_common = 10) would wait
  KeyframeSelector absolute(460.0, o);
  absolute.decide(frameWithIds(0, 100, 0));
  EXPECT_FALSE(absolute.decide(frameWithIds(55, 100, kFramePeriodNs)).is_keyframe);
  o.min_common_fraction = 1.5;
  EXPECT_THROW(KeyframeSelector(460.0, o), ConfigError);
}

// Row v of a rolling-shutter image is seen t_r (v/H − 1/2) after the middle row: a feature moving
// at ẋ is moved back by ẋ times that, the middle row stays, a new feature (no velocity) stays.
TEST(RollingShutter, MovesEachTrackToTheMiddleRowsTime) {
  FrameFeatures ff;
  TrackedFeature top;
  top.uv = Eigen::Vector2d(100.0, 0.0);
  top.xy = Eigen::Vector2d(0.1, -0.4);
  top.velocity_xy_s = Eigen::Vector2d(2.0, 0.0);
  TrackedFeature middle = top;
  middle.uv.y() = 240.0;
  TrackedFeature fresh = top;
  fresh.velocity_xy_s.setZero();
  ff.features = {top, middle, fresh};
  compensateRollingShutter(&ff, 480, 0.03);
  // Row 0 is exposed 15 ms before the middle: the feature was then 0.03 behind where it will be.
  EXPECT_NEAR(ff.features[0].xy.x(), 0.1 + 2.0 * 0.015, 1e-12);
  EXPECT_DOUBLE_EQ(ff.features[1].xy.x(), 0.1);
  EXPECT_DOUBLE_EQ(ff.features[2].xy.x(), 0.1);
  EXPECT_DOUBLE_EQ(rollingShutterRowTime(480.0, 480, 0.03), 0.015);
  FrameFeatures same = ff;
  compensateRollingShutter(&same, 480, 0.0);
  EXPECT_EQ(same.features[0].xy, ff.features[0].xy) << "a global shutter changes nothing";
}

}  // namespace
}  // namespace rgbdvio
