// Initialization of a session, the two ways the estimator starts:
//   - from a static start (RGB-D only): the IMU has been still for static_init.window_s and
//     the images confirm it, so gravity gives roll and pitch, the raw gyro's turn beyond the
//     images' the gyro bias, v = 0; the depth of that one frame makes its landmarks metric;
//   - visual-inertial (paper section V.B): the window's keyframes, related by HPnP (or
//     EPnP), aligned with their preintegrated IMU for gravity, velocities and biases.
// It keeps the last seconds of IMU and tracks that a static start reads. Header-only.
#pragma once

#include <rgbdvio/estimator/depth_policy.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/init/epnp_ransac.h>
#include <rgbdvio/init/hybrid_pnp.h>
#include <rgbdvio/init/image_stillness.h>
#include <rgbdvio/init/initializer.h>
#include <rgbdvio/init/static_init.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace rgbdvio {

class WindowInitializer {
 public:
  WindowInitializer(const PinholeCamera& camera, const EstimatorOptions& options) : camera_(camera), o_(options) {}

  /// Static start only: an accepted IMU sample before initialization.
  void addImu(const ImuSample& s) {
    recent_imu_.push_back(s);
    while (!recent_imu_.empty() && recent_imu_.front().t_ns < s.t_ns - keepNs()) recent_imu_.pop_front();
  }
  /// Static start only: a frame's tracks before initialization (state time `t_state`).
  void addTracks(int64_t t_state, const FrameFeatures& features) {
    std::unordered_map<uint64_t, TrackStart> tracks;
    for (const TrackedFeature& f : features.features) tracks.emplace(f.id, TrackStart{f.xy, f.depth_m});
    recent_tracks_.emplace_back(t_state, std::move(tracks));
    while (recent_tracks_.front().first < t_state - keepNs()) recent_tracks_.pop_front();
  }
  void clearImu() { recent_imu_.clear(); }
  void clearTracks() { recent_tracks_.clear(); }

  /// The state of a static start at the frame `features` (state time `t_state`), or why not.
  std::optional<NavState> staticStart(const FrameFeatures& features, int64_t t_state, const Transform& T_b_c,
                                      std::string* why) const {
    std::vector<ImuSample> samples(recent_imu_.begin(), recent_imu_.end());
    const StaticInitOptions so = o_.staticInitOptions();
    const StaticInitResult r = initializeStatic(samples, so);
    if (!r.ok) {
      *why = "static start: " + r.message;
      return std::nullopt;
    }
    if (std::abs(static_cast<double>(r.end_ns - t_state)) > kMaxStillEndToFrame_ns) {
      *why = "static start: the still segment ended before this frame";
      return std::nullopt;
    }
    // The IMU is still; are the images? A cart pushed at a steady 0.4 m/s is as still as a
    // table to the IMU, and a hand at rest turns by degrees a second, which the IMU's mean
    // rate then takes for gyro bias.
    Eigen::Quaterniond q_b0_b1_gyro;
    double seconds = 0.0;
    const std::optional<CameraMotionFit> motion =
        cameraMotionSince(r.start_ns, features, T_b_c, &q_b0_b1_gyro, &seconds);
    if (!motion) {
      *why = "static start: too few tracks with depth span the still segment";
      return std::nullopt;
    }
    if (motion->t_c1_c0.norm() > so.max_image_translation_m) {
      *why = "static start: the images moved " + std::to_string(motion->t_c1_c0.norm()) + " m in " +
             std::to_string(seconds) + " s of still IMU (constant velocity, not rest)";
      return std::nullopt;
    }
    NavState x = r.state;
    if (seconds > kMinSecondsForGyroBias) {
      // The gyro bias: what the raw gyro turned beyond the images' rotation, per second.
      const Eigen::Quaterniond q_bc = T_b_c.rotation();
      const Eigen::Quaterniond q_b0_b1_images =
          q_bc * Eigen::Quaterniond(motion->R_c1_c0).conjugate() * q_bc.conjugate();
      x.gyro_bias = logQuaternion(q_b0_b1_images.conjugate() * q_b0_b1_gyro) / seconds;
    }
    x.t_ns = t_state;
    return x;
  }

  /// Visual-inertial initialization of `window` (its keyframes with their IMU): on success
  /// the keyframes hold their states, their preintegrations are relinearized at the
  /// estimated biases, and the landmarks have λ from the depth policy or the SfM points.
  bool initialize(SlidingWindow& window, const Transform& T_b_c, const DepthPolicy& policy, double depth_scale,
                  std::string* why) const {
    std::vector<InitKeyframe> keyframes(window.size());
    std::vector<Preintegration> preints;
    for (size_t k = 0; k < window.size(); ++k) {
      keyframes[k].t_ns = window[k].t_ns;
      if (k > 0) preints.push_back(*window[k].preint);
    }
    for (const auto& [id, lm] : window.landmarks().landmarks()) {
      for (const LandmarkObservation& o : lm.observations) {
        for (size_t k = 0; k < window.size(); ++k) {
          if (window[k].id != o.keyframe_id) continue;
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
    io.sfm.min_parallax_px = o_.init_min_parallax_px;
    io.sfm.pixel_sigma_px = o_.pixel_sigma_px;
    io.sfm.depth_noise = o_.depth_noise;
    io.alignment.g_norm = o_.g_norm;
    io.alignment.max_gravity_tilt_std_deg = o_.init_max_gravity_tilt_std_deg;
    io.alignment.scale_check_rotation_std_deg = o_.init_scale_check_rotation_std_deg;
    io.alignment.scale_check_time_offset_std_s = o_.init_scale_check_time_offset_std_s;
    HybridPnPOptions hopt;
    hopt.focal_length_px = camera_.focalLength();
    hopt.pixel_sigma_px = o_.pixel_sigma_px;
    hopt.depth_noise = o_.depth_noise;
    EpnpRansacOptions eopt;
    eopt.focal_length_px = camera_.focalLength();
    const HybridPnP hpnp(hopt);
    const EpnpRansac epnp(eopt);
    const RelativePoseSolver& solver =
        o_.mode == EstimatorMode::epnp_init ? static_cast<const RelativePoseSolver&>(epnp) : hpnp;
    const InitializationResult init = initializeVisualInertial(keyframes, preints, T_b_c, solver, io);
    if (!init.ok) {
      *why = init.message;
      return false;
    }
    for (size_t k = 0; k < window.size(); ++k) window[k].setState(init.states[k]);
    // The keyframes' preintegrations relinearized at the estimated biases.
    for (size_t k = 1; k < window.size(); ++k) {
      window[k].preint->repropagate(init.states[k - 1].accel_bias, init.states[k - 1].gyro_bias);
    }
    // Landmarks: the depth policy where the anchor has depth, else the SfM point.
    for (auto& [id, lm] : window.landmarks().landmarks()) {
      lm.state = LambdaState::unknown;
      lm.has_depth_prior = false;
      lm.assumed_inverse_depth = 0.0;
      policy.apply(lm, depth_scale);
      if (lm.state != LambdaState::unknown) continue;
      const auto p = init.points_w.find(id);
      const Keyframe* anchor = window.keyframeById(lm.anchorKeyframe());
      if (p == init.points_w.end() || anchor == nullptr) continue;
      const Eigen::Vector3d P_c = anchor->T_w_c(T_b_c).inverse() * p->second;
      if (P_c.z() > kMinSfmDepth_m) {
        lm.inverse_depth = 1.0 / P_c.z();
        lm.state = LambdaState::free;
        // No depth reading holds this point in the window: it keeps its depth as an assumed one.
        if (o_.assumedDepthInForce() > 0.0) lm.assumed_inverse_depth = lm.inverse_depth;
      }
    }
    window.initializeLandmarks(policy, depth_scale, T_b_c, assumedDepthOf(o_));
    return true;
  }

 private:
  /// The still segment must end within this of the frame that starts the session.
  static constexpr double kMaxStillEndToFrame_ns = 0.05e9;
  /// Over a shorter still segment the gyro's turn beyond the images' is noise, not bias.
  static constexpr double kMinSecondsForGyroBias = 0.2;
  /// An SfM point nearer its anchor than this is not used to start λ.
  static constexpr double kMinSfmDepth_m = 0.1;

  struct TrackStart {
    Eigen::Vector2d xy;  ///< normalized
    double depth_m;      ///< 0 = none
  };

  /// History kept: the still window and one second more.
  int64_t keepNs() const { return static_cast<int64_t>((o_.static_init.window_s + 1.0) * 1e9); }

  /// The camera's motion from the first frame at or after `since_ns` to `features`, fitted to
  /// the tracks both hold (image_stillness.h); also the raw gyro's rotation over that time.
  std::optional<CameraMotionFit> cameraMotionSince(int64_t since_ns, const FrameFeatures& features,
                                                   const Transform& T_b_c, Eigen::Quaterniond* q_b0_b1_gyro,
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
    const Eigen::Quaterniond q_bc = T_b_c.rotation();
    const Eigen::Matrix3d R_c1_c0_gyro = (q_bc.conjugate() * q.conjugate() * q_bc).toRotationMatrix();
    const CameraMotionFit fit = fitCameraMotion(
        tracks, R_c1_c0_gyro, o_.static_init.gyro_bias_std_radps * std::max(*seconds, 1e-3), camera_.focalLength());
    if (!fit.ok) return std::nullopt;
    return fit;
  }

  PinholeCamera camera_;
  const EstimatorOptions& o_;
  std::deque<ImuSample> recent_imu_;  ///< the last seconds of accepted samples
  /// The tracks of the last seconds of frames, by track id: is the image as still as the IMU?
  std::deque<std::pair<int64_t, std::unordered_map<uint64_t, TrackStart>>> recent_tracks_;
};

}  // namespace rgbdvio
