// The window's initializer and map reuse on their own: the static start (a still IMU and
// still images give a gravity-aligned state and the gyro bias from the images; moving images
// are refused with the reason), the visual-inertial initialization of a small exact window,
// and which landmarks MapReuse keeps of a keyframe leaving the window.
#include "window_test_scene.h"

#include <rgbdvio/estimator/depth_policy.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/map_reuse.h>
#include <rgbdvio/estimator/session_frame.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/window_initializer.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/so3.h>

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::feature;
using rgbdvio::test::kMs;
using rgbdvio::test::makeFeatures;
using rgbdvio::test::stateAt;
using rgbdvio::test::yaw;

namespace {

constexpr double kDeg = M_PI / 180.0;

PinholeCamera sceneCamera() {
  return PinholeCamera(test::kSceneWidth, test::kSceneHeight, test::kSceneFocal, test::kSceneFocal,
                       test::kSceneWidth / 2.0, test::kSceneHeight / 2.0);
}

// A rig at rest or in slow motion for 1.5 s: the body attitude R(t) = Rz(rate t) R0 (a turn
// about the vertical, which leaves the specific force in the body constant), the camera
// centre moving at `velocity_c` (camera frame) from the IMU's origin (T_b_c without lever
// arm), 40 points 1.5-4 m ahead. The gyro reads ω + b, the accelerometer the true specific
// force plus `accel_wobble` m/s² at 3 Hz.
struct StillRig {
  double rate = 0.0;
  Eigen::Vector3d gyro_bias{0.01, -0.008, 0.005};
  Eigen::Vector3d velocity_c = Eigen::Vector3d::Zero();
  double accel_wobble = 0.0;
  bool depth = true;

  Eigen::Quaterniond R0 = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.15, -0.1, 0.3))).normalized();
  Transform T_b_c{test::sceneExtrinsic().rotation(), Eigen::Vector3d::Zero()};
  std::vector<Eigen::Vector3d> points_w;

  StillRig() {
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Transform T_w_c0 = cameraAt(0);
    for (int k = 0; k < 40; ++k) {
      const double z = 2.75 + 1.25 * u(rng);
      points_w.push_back(T_w_c0 * (z * Eigen::Vector3d(0.6 * u(rng), 0.45 * u(rng), 1.0)));
    }
  }
  Eigen::Quaterniond bodyAttitude(int64_t t_ns) const { return yaw(rate * 1e-9 * static_cast<double>(t_ns)) * R0; }
  Transform cameraAt(int64_t t_ns) const {
    const Transform T_w_b(bodyAttitude(t_ns), Eigen::Vector3d::Zero());
    Transform T_w_c = T_w_b * T_b_c;
    T_w_c.translation() += bodyAttitude(0) * (T_b_c.rotation() * (velocity_c * 1e-9 * static_cast<double>(t_ns)));
    return T_w_c;
  }
  ImuSample imu(int64_t t_ns) const {
    const Eigen::Vector3d omega = R0.conjugate() * Eigen::Vector3d(0, 0, rate);
    const Eigen::Vector3d f = bodyAttitude(t_ns).conjugate() * Eigen::Vector3d(0, 0, 9.81);
    const double wobble = accel_wobble * std::sin(2 * M_PI * 3.0 * 1e-9 * static_cast<double>(t_ns));
    return {t_ns, omega + gyro_bias, f + Eigen::Vector3d(wobble, 0, 0)};
  }
  FrameFeatures frame(int64_t t_ns) const {
    const Transform T_c_w = cameraAt(t_ns).inverse();
    std::vector<TrackedFeature> f;
    for (size_t id = 0; id < points_w.size(); ++id) {
      const Eigen::Vector3d P = T_c_w * points_w[id];
      f.push_back(feature(id, P.head<2>() / P.z(), depth ? P.z() : 0.0));
    }
    return makeFeatures(t_ns, f);
  }
  /// Feeds 1.5 s of IMU (200 Hz) and frames (30 Hz) into `init`; returns the last frame's time.
  int64_t feed(WindowInitializer* init) const {
    int64_t last_frame = 0;
    int next_frame = 0;
    for (int64_t t = 0; t <= 1500 * kMs; t += 5 * kMs) {
      init->addImu(imu(t));
      const int64_t tf = next_frame * 1'000'000'000LL / 30;
      if (tf <= t) {
        init->addTracks(tf, frame(tf));
        last_frame = tf;
        ++next_frame;
      }
    }
    return last_frame;
  }
};

std::optional<NavState> staticStart(const StillRig& rig, std::string* why, int64_t frame_offset_ns = 0) {
  const EstimatorOptions o;
  WindowInitializer init(sceneCamera(), o);
  const int64_t t = rig.feed(&init) + frame_offset_ns;
  return init.staticStart(rig.frame(t), t, rig.T_b_c, why);
}

}  // namespace

TEST(WindowInitializer, StaticStartIsGravityAlignedAtRest) {
  StillRig rig;
  std::string why;
  const std::optional<NavState> x = staticStart(rig, &why);
  ASSERT_TRUE(x) << why;
  EXPECT_EQ(x->t_ns, 1500 * kMs);
  EXPECT_EQ(x->v_w_b, Eigen::Vector3d::Zero());
  // The vertical in the body frame is the specific force's direction.
  const Eigen::Vector3d up_body = x->q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d f_dir = rig.imu(0).accel.normalized();
  EXPECT_LT(std::acos(std::min(1.0, up_body.dot(f_dir))), 1e-6);
  // Measured 1.5e-4 rad/s: the fit's prior about the raw gyro's turn pulls it a little.
  EXPECT_LT((x->gyro_bias - rig.gyro_bias).norm(), 5e-4);
}

TEST(WindowInitializer, StaticStartTakesTheGyroBiasFromTheImages) {
  // A hand at rest turning at 1.1 °/s about the vertical: the IMU is as still as on a table
  // (constant readings), its mean rate is the bias plus the turn; the images see the turn.
  StillRig rig;
  rig.rate = 0.02;
  std::string why;
  const std::optional<NavState> x = staticStart(rig, &why);
  ASSERT_TRUE(x) << why;
  const Eigen::Vector3d imu_mean_rate = rig.imu(0).gyro;
  ASSERT_GT((imu_mean_rate - rig.gyro_bias).norm(), 0.019);  // what the IMU alone would take for bias
  EXPECT_LT((x->gyro_bias - rig.gyro_bias).norm(), 5e-4);    // measured 1.7e-4 rad/s
}

TEST(WindowInitializer, StaticStartRefusesImagesThatMove) {
  // 0.2 m/s along the camera's x at constant velocity: a still IMU, moving images.
  StillRig rig;
  rig.velocity_c = Eigen::Vector3d(0.2, 0.0, 0.0);
  std::string why;
  EXPECT_FALSE(staticStart(rig, &why));
  const std::string prefix = "static start: the images moved ";
  ASSERT_EQ(why.rfind(prefix, 0), 0u) << why;
  EXPECT_NEAR(std::stod(why.substr(prefix.size())), 0.2, 0.01) << why;  // over the 1 s still segment
  EXPECT_NE(why.find("constant velocity, not rest"), std::string::npos) << why;
  // 5 mm/s: 5 mm over the second of stillness, within max_image_translation_m (1 cm).
  StillRig slow;
  slow.velocity_c = Eigen::Vector3d(0.005, 0.0, 0.0);
  EXPECT_TRUE(staticStart(slow, &why)) << why;
}

TEST(WindowInitializer, StaticStartSaysWhyNot) {
  std::string why;
  StillRig shaking;
  shaking.accel_wobble = 1.0;  // σ 0.7 m/s², above static_init.max_accel_std
  EXPECT_FALSE(staticStart(shaking, &why));
  EXPECT_EQ(why.rfind("static start: ", 0), 0u) << why;
  StillRig no_depth;
  no_depth.depth = false;
  EXPECT_FALSE(staticStart(no_depth, &why));
  EXPECT_EQ(why, "static start: too few tracks with depth span the still segment");
  EXPECT_FALSE(staticStart(StillRig{}, &why, 60 * kMs));  // a frame 60 ms after the still IMU
  EXPECT_EQ(why, "static start: the still segment ended before this frame");
  EXPECT_TRUE(staticStart(StillRig{}, &why, 40 * kMs)) << why;
}

// ---- visual-inertial initialization --------------------------------------------------------

namespace {

// The scene's keyframes as the estimator collects them before initialization: unknown states
// (NavState{}), each interval preintegrated from zero biases.
void collectUninitialized(const test::Scene& s, SlidingWindow* w, bool same_view = false) {
  for (size_t k = 0; k < s.keyframe_t_ns.size(); ++k) {
    const int64_t t = s.keyframe_t_ns[k];
    std::shared_ptr<Preintegration> pre;
    if (k > 0) {
      pre = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
      for (const ImuSample& x : s.imu) {
        if (x.t_ns >= s.keyframe_t_ns[k - 1] && x.t_ns <= t) {
          EXPECT_EQ(pre->add(x), ImuSampleStatus::ok);
        }
      }
    }
    FrameFeatures f = s.features(same_view ? s.keyframe_t_ns[0] : t);
    f.t_ns = t;
    w->addKeyframe(f, t, NavState{}, pre, 0.3, 5.0);
  }
}

}  // namespace

TEST(WindowInitializer, InitializesASmallExactWindow) {
  test::SceneOptions so;
  so.num_keyframes = 8;
  so.gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  const test::Scene s = test::makeScene(so);
  SlidingWindow w;
  collectUninitialized(s, &w);
  const EstimatorOptions o;
  const WindowInitializer init(sceneCamera(), o);
  const DepthPolicy policy(o);
  std::string why;
  ASSERT_TRUE(init.initialize(w, s.T_b_c, policy, 1.0, &why)) << why;

  // The world frames differ by a yaw and an origin: compare what does not depend on them.
  const NavState t0 = s.trueState(w[0].t_ns);
  const double dpsi = headingChange(w[0].state().q_w_b, t0.q_w_b);
  for (size_t k = 0; k < w.size(); ++k) {
    const NavState e = w[k].state();
    const NavState t = s.trueState(w[k].t_ns);
    const Eigen::Vector3d up_e = e.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_t = t.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
    EXPECT_LT(std::acos(std::min(1.0, up_e.dot(up_t))) / kDeg, 0.01) << k;
    EXPECT_LT((e.q_w_b.conjugate() * e.v_w_b - t.q_w_b.conjugate() * t.v_w_b).norm(), 1e-3) << k;
    const Eigen::Vector3d rel_e = e.p_w_b - w[0].state().p_w_b;
    const Eigen::Vector3d rel_t = yaw(dpsi) * (t.p_w_b - t0.p_w_b);
    EXPECT_LT((rel_e - rel_t).norm(), 1e-3) << k;
    EXPECT_LT((e.gyro_bias - so.gyro_bias).norm(), 1e-4) << k;
    if (k > 0) {  // relinearized at the estimate
      EXPECT_EQ(w[k].preint->linearizationGyroBias(), w[k - 1].state().gyro_bias) << k;
    }
  }
  // Landmarks: the depth policy where the anchor reads depth, else the SfM point.
  int fixed = 0, prior = 0, sfm = 0;
  for (const auto& [id, lm] : w.landmarks().landmarks()) {
    const double z = lm.anchor().depth_m;
    if (z > 0.0 && z <= o.near_depth_m) {
      EXPECT_EQ(lm.state, LambdaState::fixed) << id;
      EXPECT_DOUBLE_EQ(lm.inverse_depth, 1.0 / z) << id;
      ++fixed;
    } else if (z > o.near_depth_m) {
      EXPECT_EQ(lm.state, LambdaState::free) << id;
      EXPECT_TRUE(lm.has_depth_prior) << id;
      ++prior;
    } else if (lm.state != LambdaState::unknown) {
      EXPECT_FALSE(lm.has_depth_prior) << id;
      const double truth = s.trueInverseDepth(id, w.keyframeById(lm.anchorKeyframe())->t_ns);
      EXPECT_NEAR(lm.inverse_depth, truth, 0.01 * truth) << id;
      ++sfm;
    }
  }
  EXPECT_GT(fixed, 10);
  EXPECT_GT(prior, 10);
  EXPECT_GT(sfm, 5);
}

TEST(WindowInitializer, AWindowWithoutParallaxIsNotInitialized) {
  test::SceneOptions so;
  so.num_keyframes = 8;
  const test::Scene s = test::makeScene(so);
  SlidingWindow w;
  collectUninitialized(s, &w, true);
  const EstimatorOptions o;
  std::string why;
  EXPECT_FALSE(WindowInitializer(sceneCamera(), o).initialize(w, s.T_b_c, DepthPolicy(o), 1.0, &why));
  EXPECT_FALSE(why.empty());
  for (size_t k = 0; k < w.size(); ++k) EXPECT_EQ(w[k].state().p_w_b, Eigen::Vector3d::Zero()) << k;
}

// ---- map reuse -----------------------------------------------------------------------------

TEST(MapReuse, StoresOnlyWellEstimatedLandmarksInTheDepthRange) {
  const Transform T_b_c = test::sceneExtrinsic();
  SlidingWindow w;
  // Landmarks 1-8 anchored in the first keyframe, 9 in the second; 10 is described but not in
  // the window.
  std::vector<TrackedFeature> f0, f1, f2;
  for (uint64_t id = 1; id <= 8; ++id) f0.push_back(feature(id, {0.05 * static_cast<double>(id), -0.02}));
  for (uint64_t id : {1, 2, 3, 4, 5, 6, 7, 8, 9}) f1.push_back(feature(id, {0.0, 0.0}));
  for (uint64_t id : {3, 9}) f2.push_back(feature(id, {0.0, 0.0}));
  const NavState s0 = stateAt(Eigen::Vector3d(0.5, 0.2, 1.0), yaw(0.4));
  Keyframe& k0 = w.addKeyframe(makeFeatures(0, f0), 0, s0, nullptr, 0.3, 5.0);
  w.addKeyframe(makeFeatures(kMs, f1), kMs, stateAt(Eigen::Vector3d(0.6, 0.2, 1.0)), nullptr, 0.3, 5.0);
  w.addKeyframe(makeFeatures(2 * kMs, f2), 2 * kMs, stateAt(Eigen::Vector3d(0.7, 0.2, 1.0)), nullptr, 0.3, 5.0);
  const auto set = [&](uint64_t id, double z, LambdaState st, bool prior) {
    Landmark* lm = w.landmarks().find(id);
    lm->inverse_depth = 1.0 / z;
    lm->state = st;
    lm->has_depth_prior = prior;
  };
  set(1, 2.0, LambdaState::fixed, false);  // fixed: stored
  set(2, 4.0, LambdaState::free, true);    // a depth prior: stored
  set(3, 3.0, LambdaState::free, false);   // three observations: stored
  set(4, 3.0, LambdaState::free, false);   // two observations, no depth: not
  set(5, 3.0, LambdaState::unknown, false);
  set(6, 5.5, LambdaState::fixed, false);   // beyond max_depth_m
  set(7, 0.25, LambdaState::fixed, false);  // nearer than min_depth_m
  set(8, 5.0, LambdaState::fixed, false);   // at max_depth_m: stored
  set(9, 2.0, LambdaState::fixed, false);   // anchored in the next keyframe
  for (uint64_t id = 1; id <= 10; ++id) {
    MapQueryFeature q;
    q.track_id = id;
    q.descriptor = {id, 2 * id, 3 * id, 4 * id};
    k0.described.push_back(q);
  }
  const MapReuse reuse(sceneCamera(), KeyframeMapOptions{}, 0.3, 5.0);
  const Transform world_from_session(yaw(-0.7), Eigen::Vector3d(3.0, -1.0, 0.2));
  const StoredKeyframe stored = reuse.stored(k0, w, T_b_c, world_from_session);
  EXPECT_EQ(stored.t_ns, 0);
  const Transform T_w_c = world_from_session * k0.T_w_c(T_b_c);
  EXPECT_LT((stored.T_w_c.translation() - T_w_c.translation()).norm(), 1e-12);
  EXPECT_LT(rotationAngle(stored.T_w_c.rotation(), T_w_c.rotation()), 1e-12);
  std::vector<uint64_t> ids;
  for (const MapPoint& p : stored.points) {
    ids.push_back(p.track_id);
    const Landmark& lm = *w.landmarks().find(p.track_id);
    const Eigen::Vector3d expected =
        T_w_c * (Eigen::Vector3d(lm.anchor().xy.x(), lm.anchor().xy.y(), 1.0) / lm.inverse_depth);
    EXPECT_LT((p.p_w - expected).norm(), 1e-12) << p.track_id;
    EXPECT_EQ(p.descriptor, (BinaryDescriptor{p.track_id, 2 * p.track_id, 3 * p.track_id, 4 * p.track_id}));
  }
  EXPECT_EQ(ids, (std::vector<uint64_t>{1, 2, 3, 8}));
}
