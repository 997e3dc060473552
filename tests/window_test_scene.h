// Shared by the window classes' tests (test_window_*.cpp): an exact scene for a sliding
// window. Smooth analytic body motion with its noise-free IMU at 400 Hz, random world points
// seen by a pinhole RGB-D camera, and a SlidingWindow filled with the true states, the exact
// preintegrations and the exact observations, so that each class's decision can be checked
// against the geometry.
#pragma once

#include "analytic_motion.h"

#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/imu_noise.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/preintegration.h>

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

namespace rgbdvio::test {

constexpr double kSceneFocal = 400.0;  ///< px; the image is 640 × 480, centred
constexpr int kSceneWidth = 640;
constexpr int kSceneHeight = 480;
constexpr int64_t kSceneImuDtNs = 2'500'000;  ///< 400 Hz

using SceneMotion = AnalyticMotion;

constexpr int64_t kMs = 1'000'000;  ///< one millisecond in nanoseconds
constexpr int64_t kS = 1'000'000'000;

/// A turn by psi about the vertical (z).
inline Eigen::Quaterniond yaw(double psi) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
}

/// Exp(phi) as a unit quaternion.
inline Eigen::Quaterniond rotation(const Eigen::Vector3d& phi) {
  return Eigen::Quaterniond(expSO3(phi)).normalized();
}

/// The camera looks along body x, a few centimetres from the IMU.
inline Transform sceneExtrinsic() {
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return Transform(R_b_c, Eigen::Vector3d(0.05, 0.02, 0.01));
}

struct SceneOptions {
  int num_keyframes = 4;
  int samples_per_keyframe = 80;  ///< keyframes every 0.2 s
  double t0_s = 0.5;
  int num_points = 150;
  double min_z_m = 1.0;  ///< depth range of the points in the first camera
  double max_z_m = 6.0;
  double max_depth_reading_m = 5.0;  ///< readings only up to here (0 beyond)
  bool depth = true;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  ///< in the IMU readings and the true states
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  uint64_t seed = 1;
};

struct Scene {
  SceneOptions options;
  SceneMotion motion;
  Transform T_b_c = sceneExtrinsic();
  std::vector<Eigen::Vector3d> points_w;  ///< point k has track id k
  std::vector<ImuSample> imu;             ///< noise-free, with the biases
  std::vector<int64_t> keyframe_t_ns;

  NavState trueState(int64_t t_ns) const {
    const double t = 1e-9 * static_cast<double>(t_ns);
    NavState s;
    s.t_ns = t_ns;
    s.p_w_b = motion.p(t);
    s.q_w_b = Eigen::Quaterniond(motion.R(t)).normalized();
    s.v_w_b = motion.v(t);
    s.accel_bias = options.accel_bias;
    s.gyro_bias = options.gyro_bias;
    return s;
  }
  Transform trueCamera(int64_t t_ns) const { return trueState(t_ns).T_w_b() * T_b_c; }

  /// The exact features of the frame at t_ns: every point in front of the camera and inside
  /// the image, with its depth reading when `with_depth` and within max_depth_reading_m.
  FrameFeatures features(int64_t t_ns, bool with_depth = true) const {
    FrameFeatures f;
    f.t_ns = t_ns;
    const Transform T_c_w = trueCamera(t_ns).inverse();
    for (size_t id = 0; id < points_w.size(); ++id) {
      const Eigen::Vector3d P = T_c_w * points_w[id];
      if (P.z() < 0.3) continue;
      const Eigen::Vector2d xy = P.head<2>() / P.z();
      const Eigen::Vector2d px = kSceneFocal * xy + Eigen::Vector2d(kSceneWidth / 2.0, kSceneHeight / 2.0);
      if (px.x() < 0 || px.x() >= kSceneWidth || px.y() < 0 || px.y() >= kSceneHeight) continue;
      TrackedFeature tf;
      tf.id = id;
      tf.uv = px;
      tf.xy = xy;
      tf.depth_m = with_depth && options.depth && P.z() <= options.max_depth_reading_m ? P.z() : 0.0;
      if (tf.depth_m > 0.0) ++f.num_with_depth;
      f.features.push_back(tf);
    }
    return f;
  }

  /// The exact preintegration between two sample-aligned times, linearized at the true biases.
  std::shared_ptr<Preintegration> preintegrate(int64_t from_ns, int64_t to_ns, const ImuNoise& noise = {}) const {
    auto pre = std::make_shared<Preintegration>(options.accel_bias, options.gyro_bias, noise);
    for (const ImuSample& s : imu) {
      if (s.t_ns >= from_ns && s.t_ns <= to_ns) {
        EXPECT_EQ(pre->add(s), ImuSampleStatus::ok);
      }
    }
    return pre;
  }

  /// Inverse depth of point `id` in the camera at t_ns.
  double trueInverseDepth(uint64_t id, int64_t t_ns) const {
    return 1.0 / (trueCamera(t_ns).inverse() * points_w[id]).z();
  }
};

inline Scene makeScene(const SceneOptions& o = {}) {
  Scene s;
  s.options = o;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n_samples = (o.num_keyframes - 1) * o.samples_per_keyframe + 1;
  const int64_t t0_ns = static_cast<int64_t>(o.t0_s * 1e9);
  // Extra samples after the last keyframe, for a frame that follows it.
  for (int k = 0; k < n_samples + o.samples_per_keyframe; ++k) {
    const int64_t t_ns = t0_ns + k * kSceneImuDtNs;
    const double t = 1e-9 * static_cast<double>(t_ns);
    s.imu.push_back({t_ns, s.motion.omegaBody(t) + o.gyro_bias, s.motion.accelBody(t) + o.accel_bias});
  }
  for (int k = 0; k < o.num_keyframes; ++k)
    s.keyframe_t_ns.push_back(t0_ns + k * o.samples_per_keyframe * kSceneImuDtNs);
  // Points on rays of the first camera (a 70 % field of the image, so the later keyframes see
  // most of them) at depths in [min_z, max_z].
  const Transform T_w_c0 = s.trueCamera(s.keyframe_t_ns[0]);
  for (int k = 0; k < o.num_points; ++k) {
    const double z = o.min_z_m + (o.max_z_m - o.min_z_m) * unit(rng);
    const Eigen::Vector3d ray((unit(rng) - 0.5) * 0.7 * kSceneWidth / kSceneFocal,
                              (unit(rng) - 0.5) * 0.7 * kSceneHeight / kSceneFocal, 1.0);
    s.points_w.push_back(T_w_c0 * (z * ray));
  }
  return s;
}

/// The scene's keyframes in `window` with their true states and exact IMU (depth range
/// [0.3, 5] m as the estimator's defaults).
inline void fillWindow(const Scene& s, SlidingWindow* window, bool with_depth = true, const ImuNoise& noise = {}) {
  for (size_t k = 0; k < s.keyframe_t_ns.size(); ++k) {
    const int64_t t = s.keyframe_t_ns[k];
    std::shared_ptr<Preintegration> pre = k == 0 ? nullptr : s.preintegrate(s.keyframe_t_ns[k - 1], t, noise);
    window->addKeyframe(s.features(t, with_depth), t, s.trueState(t), pre, 0.3, 5.0);
  }
}

/// Every landmark of `window` at its true inverse depth in its anchor, free.
inline void setTrueInverseDepths(const Scene& s, SlidingWindow* window) {
  for (auto& [id, lm] : window->landmarks().landmarks()) {
    const Keyframe* anchor = window->keyframeById(lm.anchorKeyframe());
    lm.inverse_depth = s.trueInverseDepth(id, anchor->t_ns);
    lm.state = LambdaState::free;
    lm.has_depth_prior = false;
  }
}

/// A FrameFeatures of hand-made features (id, normalized xy, depth).
inline FrameFeatures makeFeatures(int64_t t_ns, const std::vector<TrackedFeature>& features) {
  FrameFeatures f;
  f.t_ns = t_ns;
  f.features = features;
  for (const TrackedFeature& tf : features) f.num_with_depth += tf.depth_m > 0.0 ? 1 : 0;
  return f;
}

inline TrackedFeature feature(uint64_t id, const Eigen::Vector2d& xy, double depth_m = 0.0) {
  TrackedFeature f;
  f.id = id;
  f.xy = xy;
  f.uv = kSceneFocal * xy + Eigen::Vector2d(kSceneWidth / 2.0, kSceneHeight / 2.0);
  f.depth_m = depth_m;
  return f;
}

/// The normalized coordinates of world point P_w in camera T_w_c.
inline Eigen::Vector2d project(const Transform& T_w_c, const Eigen::Vector3d& P_w) {
  const Eigen::Vector3d P = T_w_c.inverse() * P_w;
  return P.head<2>() / P.z();
}

/// A state at `p` with attitude `q`, at rest, zero biases.
inline NavState stateAt(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity(),
                        int64_t t_ns = 0) {
  NavState s;
  s.t_ns = t_ns;
  s.p_w_b = p;
  s.q_w_b = q;
  return s;
}

}  // namespace rgbdvio::test
