// Initializer: window SfM with metric scale, visual-inertial alignment and the static start, on
// a synthetic window made here (smooth analytic motion, IMU from the analytic rates, random
// landmarks seen by a pinhole RGB-D camera).
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/init/epnp_ransac.h>
#include <rgbdvio/init/hybrid_pnp.h>
#include <rgbdvio/init/initializer.h>
#include <rgbdvio/init/static_init.h>

#include "analytic_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace rgbdvio;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kFocal = 459.357;
constexpr int64_t kImuDtNs = 2'500'000;  // 400 Hz
constexpr int kSamplesPerKeyframe = 80;  // keyframes every 0.2 s

// Analytic motion with an exact IMU (analytic_motion.h).
using Motion = test::AnalyticMotion;

struct WindowOptions {
  int num_keyframes = 11;
  double t0 = 0.5;
  double motion_amplitude = 1.0;
  Eigen::Vector3d gyro_bias{0.01, -0.02, 0.015};
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  bool imu_noise = false;
  double pixel_sigma_px = 0.0;
  bool depth_noise = false;
  double depth_fraction = 1.0;  ///< share of landmarks that can carry a depth reading
  uint64_t seed = 1;
};

struct SyntheticWindow {
  std::vector<InitKeyframe> keyframes;
  std::vector<Preintegration> preintegrations;
  std::vector<Transform> T_w_b;  ///< ground truth per keyframe
  std::vector<Eigen::Vector3d> v_w_b;
  std::vector<ImuSample> imu;
  Transform T_b_c;
};

Transform cameraExtrinsic() {
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera looks along body x
  return Transform(R_b_c, Eigen::Vector3d(0.05, 0.02, 0.01));
}

SyntheticWindow makeWindow(const WindowOptions& wo) {
  std::mt19937_64 rng(wo.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Motion m;
  m.amplitude = wo.motion_amplitude;
  SyntheticWindow w;
  w.T_b_c = cameraExtrinsic();
  const ImuNoise noise;
  const double dt = 1e-9 * kImuDtNs;

  // Landmarks: random rays of the first camera (a field of view 40 % wider than the image) at
  // depths 1-6 m, so that the later keyframes still see most of them.
  const Transform T_w_c0 = Transform(m.R(wo.t0), m.p(wo.t0)) * w.T_b_c;
  std::vector<Eigen::Vector3d> landmarks;
  std::vector<uint8_t> depth_capable;
  for (int k = 0; k < 400; ++k) {
    const double z = 1.0 + 5.0 * unit(rng);
    const Eigen::Vector3d ray((unit(rng) - 0.5) * 1.4 * 640.0 / kFocal, (unit(rng) - 0.5) * 1.4 * 480.0 / kFocal, 1.0);
    landmarks.push_back(T_w_c0 * (z * ray));
    depth_capable.push_back(unit(rng) < wo.depth_fraction);
  }
  const DepthNoiseModel dn;
  const int n_samples = (wo.num_keyframes - 1) * kSamplesPerKeyframe + 1;
  const int64_t t0_ns = static_cast<int64_t>(wo.t0 * 1e9);
  for (int s = 0; s < n_samples; ++s) {
    const int64_t t_ns = t0_ns + s * kImuDtNs;
    const double t = 1e-9 * static_cast<double>(t_ns);
    ImuSample sample;
    sample.t_ns = t_ns;
    sample.gyro = m.omegaBody(t) + wo.gyro_bias;
    sample.accel = m.accelBody(t) + wo.accel_bias;
    if (wo.imu_noise) {
      sample.gyro += noise.gyroNoiseStd(dt) * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      sample.accel += noise.accelNoiseStd(dt) * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    }
    w.imu.push_back(sample);
  }
  for (int k = 0; k < wo.num_keyframes; ++k) {
    const int s0 = k * kSamplesPerKeyframe;
    const double t = 1e-9 * static_cast<double>(w.imu[s0].t_ns);
    w.T_w_b.push_back(Transform(m.R(t), m.p(t)));
    w.v_w_b.push_back(m.v(t));
    InitKeyframe kf;
    kf.t_ns = w.imu[s0].t_ns;
    const Transform T_c_w = (w.T_w_b.back() * w.T_b_c).inverse();
    for (size_t id = 0; id < landmarks.size(); ++id) {
      const Eigen::Vector3d P = T_c_w * landmarks[id];
      if (P.z() < 0.3) continue;
      Eigen::Vector2d xy = P.head<2>() / P.z();
      const Eigen::Vector2d px = kFocal * xy + Eigen::Vector2d(320.0, 240.0);
      if (px.x() < 0 || px.x() >= 640 || px.y() < 0 || px.y() >= 480) continue;
      xy += (wo.pixel_sigma_px / kFocal) * Eigen::Vector2d(gauss(rng), gauss(rng));
      double depth = 0.0;
      if (depth_capable[id] && P.z() <= 5.0) depth = P.z() + (wo.depth_noise ? dn.sigmaDepth(P.z()) * gauss(rng) : 0.0);
      kf.features.push_back({id, xy, depth});
    }
    w.keyframes.push_back(kf);
    if (k + 1 < wo.num_keyframes) {
      // Preintegration starts from zero biases, as an initializer does.
      Preintegration pre(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
      for (int s = s0; s <= s0 + kSamplesPerKeyframe; ++s) EXPECT_EQ(pre.add(w.imu[s]), ImuSampleStatus::ok);
      w.preintegrations.push_back(pre);
    }
  }
  return w;
}

std::vector<Transform> trueCameraPosesInC0(const SyntheticWindow& w) {
  const Transform T_c0_w = (w.T_w_b[0] * w.T_b_c).inverse();
  std::vector<Transform> out;
  for (const Transform& T : w.T_w_b) out.push_back(T_c0_w * T * w.T_b_c);
  return out;
}

struct StateErrors {
  double gravity_deg = 0.0;  ///< worst angle between estimated and true gravity in the body frame
  double velocity = 0.0;     ///< worst |v_b − v_b,true|, m/s (velocity in the body frame)
  double position = 0.0;     ///< worst position error after removing the yaw and origin
};

// The world frames may differ by a yaw and a translation; compare frame-independent quantities.
StateErrors compare(const std::vector<NavState>& est, const SyntheticWindow& w) {
  StateErrors e;
  const Eigen::Matrix3d dR = est[0].q_w_b.toRotationMatrix() * w.T_w_b[0].rotationMatrix().transpose();
  for (size_t k = 0; k < est.size(); ++k) {
    const Eigen::Matrix3d R_est = est[k].q_w_b.toRotationMatrix();
    const Eigen::Matrix3d R_true = w.T_w_b[k].rotationMatrix();
    const Eigen::Vector3d g_est = R_est.transpose() * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d g_true = R_true.transpose() * Eigen::Vector3d(0, 0, -1);
    e.gravity_deg = std::max(e.gravity_deg, std::atan2(g_est.cross(g_true).norm(), g_est.dot(g_true)) / kDeg);
    e.velocity = std::max(e.velocity, (R_est.transpose() * est[k].v_w_b - R_true.transpose() * w.v_w_b[k]).norm());
    const Eigen::Vector3d p_true = dR * (w.T_w_b[k].translation() - w.T_w_b[0].translation());
    e.position = std::max(e.position, (est[k].p_w_b - p_true).norm());
  }
  return e;
}

HybridPnP hpnp() {
  HybridPnPOptions o;
  o.focal_length_px = kFocal;
  return HybridPnP(o);
}

InitializerOptions initOptions() {
  InitializerOptions o;
  o.sfm.focal_length_px = kFocal;
  return o;
}

}  // namespace

TEST(WindowSfm, RecoversMetricPosesFromNoiseFreeWindow) {
  const SyntheticWindow w = makeWindow({});
  const WindowSfmResult r = runWindowSfm(
      [&] {
        std::vector<FrameObservations> f;
        for (const auto& kf : w.keyframes) f.push_back(kf.features);
        return f;
      }(),
      hpnp(), initOptions().sfm);
  ASSERT_TRUE(r.ok) << r.message;
  const std::vector<Transform> truth = trueCameraPosesInC0(w);
  for (size_t k = 0; k < truth.size(); ++k) {
    // Exact data: BA converges to the exact poses (Ceres stops at ~1e-10 relative decrease).
    EXPECT_LT(rotationAngle(r.T_c0_c[k].rotation(), truth[k].rotation()), 1e-6) << k;
    EXPECT_LT((r.T_c0_c[k].translation() - truth[k].translation()).norm(), 1e-6) << k;
  }
  EXPECT_LT(r.reprojection_rms_px, 1e-3);
}

TEST(WindowSfm, ReportsTooLittleParallaxForAStillCamera) {
  WindowOptions wo;
  wo.motion_amplitude = 0.0;
  SyntheticWindow w = makeWindow(wo);
  std::vector<FrameObservations> frames;
  for (int k = 0; k < 5; ++k) frames.push_back(w.keyframes[0].features);  // the same view five times
  const WindowSfmResult r = runWindowSfm(frames, hpnp(), initOptions().sfm);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::too_little_parallax) << r.message;
}

TEST(WindowSfm, ReportsTooFewFeatures) {
  const SyntheticWindow w = makeWindow({});
  std::vector<FrameObservations> frames;
  for (const auto& kf : w.keyframes) frames.push_back(FrameObservations(kf.features.begin(), kf.features.begin() + 10));
  const WindowSfmResult r = runWindowSfm(frames, hpnp(), initOptions().sfm);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::too_few_features) << r.message;
}

TEST(VisualInertialAlignment, RecoversGravityVelocityAndGyroBiasFromTruePoses) {
  SyntheticWindow w = makeWindow({});
  const VisualInertialAlignmentResult r =
      alignVisualInertial(trueCameraPosesInC0(w), w.preintegrations, w.T_b_c, {}, initOptions().alignment);
  ASSERT_TRUE(r.ok) << r.message;
  const StateErrors e = compare(r.states, w);
  // Noise-free IMU at 400 Hz: what is left is the mid-point discretization. Measured: gravity
  // < 1e-5 deg, velocity 1e-6 m/s, gyro bias 4e-8 rad/s; the bounds leave 25-100x.
  EXPECT_LT(e.gravity_deg, 0.01);
  EXPECT_LT(e.velocity, 1e-4);
  EXPECT_LT(e.position, 1e-9);  // positions come from the poses themselves
  EXPECT_LT((r.gyro_bias - Eigen::Vector3d(0.01, -0.02, 0.015)).norm(), 1e-6);
  EXPECT_NEAR(r.free_scale, 1.0, 1e-3);
  EXPECT_NEAR(r.free_gravity_norm, 9.81, 0.01);
  // The world frame: z up, and the first body frame has zero yaw.
  const Eigen::Matrix3d R0 = r.states[0].q_w_b.toRotationMatrix();
  EXPECT_NEAR(std::atan2(R0(1, 0), R0(0, 0)), 0.0, 1e-9);
  EXPECT_LT(r.states[0].p_w_b.norm(), 1e-12);
}

TEST(VisualInertialAlignment, RejectsStructureScaledBy1_3) {
  SyntheticWindow w = makeWindow({});
  std::vector<Transform> poses = trueCameraPosesInC0(w);
  for (Transform& T : poses) T.translation() *= 1.3;
  const VisualInertialAlignmentResult r =
      alignVisualInertial(poses, w.preintegrations, w.T_b_c, {}, initOptions().alignment);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::scale_check_failed) << r.message;
  EXPECT_NEAR(r.free_scale, 1.0 / 1.3, 0.05) << "the check must see the corruption, not noise";
}

// A camera turning in place: the IMU cannot tell the scale (the free estimate is noise), so
// the check must not fail; the depth gives the scale. A moving window scaled by 1.3 is still
// refused (RejectsStructureScaledBy1_3), and so is this one when the check is forced.
TEST(VisualInertialAlignment, ScaleCheckPassesWhenTheWindowCannotObserveTheScale) {
  WindowOptions wo;
  wo.motion_amplitude = 0.002;
  wo.imu_noise = true;
  wo.seed = 5;
  SyntheticWindow w = makeWindow(wo);
  const VisualInertialAlignmentResult r =
      alignVisualInertial(trueCameraPosesInC0(w), w.preintegrations, w.T_b_c, {}, initOptions().alignment);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_LT(compare(r.states, w).gravity_deg, 1.0);
  VisualInertialAlignmentOptions forced = initOptions().alignment;
  forced.min_scale_check_translation_m = 0.0;
  forced.free_lever_arm_in_check = false;
  const VisualInertialAlignmentResult f =
      alignVisualInertial(trueCameraPosesInC0(w), w.preintegrations, w.T_b_c, {}, forced);
  EXPECT_FALSE(f.ok && std::abs(f.free_scale - 1.0) < forced.max_scale_error)
      << "forced, the check sees a scale of noise: " << f.free_scale << " ± " << f.free_scale_std;
}

// The scale check's allowance for the calibration (scale_check_rotation_std_deg,
// scale_check_time_offset_std_s): its first-order effect on the free scale must be what a real
// error of that size does. Exact poses and IMU over keyframes 0.4 s apart; the camera's poses
// belong to t + td. With the rotation right, the free scale's change from td = 0 to 10 ms must
// match the reported calibration share for σ_td = 10 ms; the share is linear in the σ's and 0
// without them; and a structure scaled by 1.3 is still refused with the allowance.
TEST(VisualInertialAlignment, ScaleCheckAllowsForTheCalibrationsRotationAndTimeOffset) {
  Motion m;
  m.amplitude = 0.4;
  const Transform T_b_c = cameraExtrinsic();
  const int64_t step_ns = 400'000'000;
  const int keyframes = 6;
  const ImuNoise noise;
  const double t0 = 0.5;
  std::vector<Preintegration> pre;
  for (int k = 0; k + 1 < keyframes; ++k) {
    const int64_t ta = static_cast<int64_t>(t0 * 1e9) + k * step_ns;
    Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
    for (int64_t t = ta; t <= ta + step_ns; t += kImuDtNs) {
      ImuSample s;
      s.t_ns = t;
      s.gyro = m.omegaBody(1e-9 * static_cast<double>(t));
      s.accel = m.accelBody(1e-9 * static_cast<double>(t));
      EXPECT_EQ(p.add(s), ImuSampleStatus::ok);
    }
    pre.push_back(p);
  }
  const auto posesWithOffset = [&](double td) {
    const auto cameraAt = [&](double t) { return Transform(m.R(t + td), m.p(t + td)) * T_b_c; };
    const Transform T_c0_w = cameraAt(t0).inverse();
    std::vector<Transform> poses;
    for (int k = 0; k < keyframes; ++k) {
      poses.push_back(T_c0_w * cameraAt(t0 + 1e-9 * static_cast<double>(k * step_ns)));
    }
    return poses;
  };
  const auto align = [&](const std::vector<Transform>& T_c0_c, const Transform& told, double sigma_deg,
                         double sigma_s) {
    VisualInertialAlignmentOptions o = initOptions().alignment;
    o.scale_check_rotation_std_deg = sigma_deg;
    o.scale_check_time_offset_std_s = sigma_s;
    std::vector<Preintegration> p = pre;
    return alignVisualInertial(T_c0_c, p, told, {}, o);
  };
  const std::vector<Transform> exact = posesWithOffset(0.0);
  const std::vector<Transform> late = posesWithOffset(0.010);
  const VisualInertialAlignmentResult r0 = align(exact, T_b_c, 0.0, 0.0);
  const VisualInertialAlignmentResult r1 = align(late, T_b_c, 0.0, 0.0);
  ASSERT_TRUE(r0.ok) << r0.message;
  ASSERT_TRUE(r1.ok) << r1.message;
  EXPECT_NEAR(r0.free_scale, 1.0, 1e-3);
  EXPECT_EQ(r0.free_scale_calibration_std, 0.0);
  // The 10 ms moves the free scale (measured 0.0278); the first-order share (0.0269) agrees
  // within 15 %.
  const double moved = std::abs(r1.free_scale - r0.free_scale);
  EXPECT_GT(moved, 0.01);
  const VisualInertialAlignmentResult td_only = align(exact, T_b_c, 0.0, 0.010);
  EXPECT_NEAR(td_only.free_scale_calibration_std, moved, 0.15 * moved);
  // A rotation error of 1° about the camera's x axis: the same comparison.
  const Transform told(T_b_c.rotationMatrix() * expSO3(Eigen::Vector3d(1.0 * kDeg, 0.0, 0.0)), T_b_c.translation());
  const VisualInertialAlignmentResult turned = align(exact, told, 0.0, 0.0);
  ASSERT_TRUE(turned.ok) << turned.message;
  const VisualInertialAlignmentResult rot_only = align(exact, T_b_c, 1.0, 0.0);
  // Measured: 0.0700 against 0.0810 (1° about each of the three axes, in quadrature).
  EXPECT_GT(std::abs(turned.free_scale - r0.free_scale), 0.01);
  EXPECT_LE(std::abs(turned.free_scale - r0.free_scale), rot_only.free_scale_calibration_std)
      << "1° about one axis moves s by at most the share of 1° about each of three";
  // Linear in the σ's.
  const VisualInertialAlignmentResult both = align(late, told, 1.0, 0.010);
  const VisualInertialAlignmentResult twice = align(late, told, 2.0, 0.020);
  EXPECT_NEAR(twice.free_scale_calibration_std, 2.0 * both.free_scale_calibration_std,
              1e-9 + 1e-6 * both.free_scale_calibration_std);
  // The defaults accept the rig 1° and 10 ms off, and still refuse a structure scaled by 1.3
  // on a rig whose calibration is right.
  ASSERT_TRUE(both.ok) << both.message;
  std::vector<Transform> scaled = exact;
  for (Transform& T : scaled) T.translation() *= 1.3;
  const VisualInertialAlignmentResult rs = align(scaled, T_b_c, 1.0, 0.010);
  EXPECT_FALSE(rs.ok);
  EXPECT_EQ(rs.failure, InitFailure::scale_check_failed) << rs.message;
  // The price of the allowance: on the rig 1° and 10 ms off the same 1.3 passes, the calibration
  // errors pulling the free scale the other way (refused with both σ's 0).
  std::vector<Transform> scaled_late = late;
  for (Transform& T : scaled_late) T.translation() *= 1.3;
  EXPECT_TRUE(align(scaled_late, told, 1.0, 0.010).ok);
  EXPECT_EQ(align(scaled_late, told, 0.0, 0.0).failure, InitFailure::scale_check_failed);
}

// Structure positions a few millimetres off, as a real camera's SfM gives them: over a long
// window gravity is observed to a fraction of a degree; the same noise over a window a tenth
// as long (positions and velocities of 20 ms intervals) leaves it uncertain by degrees, and
// the alignment must say so instead of returning a gravity that far off. The reported
// standard deviation must also describe the actual error over noise draws.
TEST(VisualInertialAlignment, RefusesAGravityTheWindowDoesNotObserve) {
  const auto tiltError = [](const VisualInertialAlignmentResult& r, const SyntheticWindow& w) {
    return compare(r.states, w).gravity_deg;
  };
  const auto noisyPoses = [](const SyntheticWindow& w, double sigma_m, uint64_t seed) {
    std::vector<Transform> poses = trueCameraPosesInC0(w);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> gauss(0.0, sigma_m);
    for (size_t k = 1; k < poses.size(); ++k) poses[k].translation() += Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    return poses;
  };
  // Only the check under test: the free gravity's norm is as far off as its direction.
  VisualInertialAlignmentOptions checked = initOptions().alignment;
  checked.max_gravity_norm_error = 1e9;
  VisualInertialAlignmentOptions unchecked = checked;
  unchecked.max_gravity_tilt_std_deg = 1e9;

  // Long window (11 keyframes 0.2 s apart), 3 mm: observed.
  SyntheticWindow w = makeWindow({});
  const VisualInertialAlignmentResult ok =
      alignVisualInertial(noisyPoses(w, 0.003, 1), w.preintegrations, w.T_b_c, {}, initOptions().alignment);
  ASSERT_TRUE(ok.ok) << ok.message;
  EXPECT_LT(ok.gravity_tilt_std_deg, 0.5);

  // The same window with its preintegrations cut to a tenth of each interval: the structure's
  // motion over 20 ms, the same 3 mm of noise.
  int refused = 0;
  int within_3_sigma = 0;
  double sum_sq_error = 0.0;
  double sum_sq_sigma = 0.0;
  const int draws = 40;
  for (int d = 0; d < draws; ++d) {
    SyntheticWindow s = makeWindow({});
    // The first 65 IMU samples cut into 8 intervals of 20 ms: 9 keyframes over 0.16 s.
    std::vector<Preintegration> pre;
    std::vector<Transform> truth_w_b;
    std::vector<Eigen::Vector3d> truth_v;
    SyntheticWindow shortw;
    shortw.T_b_c = s.T_b_c;
    for (int k = 0; k < 8; ++k) {
      Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
      for (int i = 8 * k; i <= 8 * (k + 1); ++i) ASSERT_EQ(p.add(s.imu[i]), ImuSampleStatus::ok);
      pre.push_back(p);
    }
    Motion m;
    for (int k = 0; k <= 8; ++k) {
      const double t = 1e-9 * static_cast<double>(s.imu[8 * k].t_ns);
      shortw.T_w_b.push_back(Transform(m.R(t), m.p(t)));
      shortw.v_w_b.push_back(m.v(t));
    }
    const VisualInertialAlignmentResult r =
        alignVisualInertial(noisyPoses(shortw, 0.003, 100 + d), pre, shortw.T_b_c, {}, unchecked);
    ASSERT_TRUE(r.ok) << r.message;
    const double e = tiltError(r, shortw);
    sum_sq_error += e * e;
    sum_sq_sigma += r.gravity_tilt_std_deg * r.gravity_tilt_std_deg;
    if (e <= 3.0 * r.gravity_tilt_std_deg) ++within_3_sigma;
    std::vector<Preintegration> pre_checked = pre;
    const VisualInertialAlignmentResult c =
        alignVisualInertial(noisyPoses(shortw, 0.003, 100 + d), pre_checked, shortw.T_b_c, {}, checked);
    if (!c.ok) {
      EXPECT_EQ(c.failure, InitFailure::gravity_not_observable) << c.message;
      ++refused;
    }
  }
  const double rms_error = std::sqrt(sum_sq_error / draws);
  const double rms_sigma = std::sqrt(sum_sq_sigma / draws);
  EXPECT_GT(rms_error, 2.0) << "the short window must be one that gets gravity wrong";
  RecordProperty("rms_tilt_error_deg", std::to_string(rms_error));
  RecordProperty("rms_tilt_sigma_deg", std::to_string(rms_sigma));
  RecordProperty("refused", refused);
  EXPECT_GE(refused, draws * 9 / 10) << "rms tilt error " << rms_error << " deg, rms sigma " << rms_sigma;
  EXPECT_GE(within_3_sigma, draws * 9 / 10) << "the reported sigma must cover the error";
  EXPECT_GT(rms_sigma, 0.5 * rms_error) << rms_sigma << " vs " << rms_error;
  EXPECT_LT(rms_sigma, 3.0 * rms_error);
}

TEST(VisualInertialAlignment, RejectsWrongRotations) {
  SyntheticWindow w = makeWindow({});
  std::vector<Transform> poses = trueCameraPosesInC0(w);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0.0, 3.0 * kDeg);
  for (size_t k = 1; k < poses.size(); ++k) {
    poses[k].setRotation(poses[k].rotation() * expQuaternion(Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng))));
  }
  const VisualInertialAlignmentResult r =
      alignVisualInertial(poses, w.preintegrations, w.T_b_c, {}, initOptions().alignment);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::gyro_bias_failed) << r.message;
}

TEST(VisualInertialAlignment, RejectsInconsistentSizes) {
  SyntheticWindow w = makeWindow({});
  std::vector<Transform> poses = trueCameraPosesInC0(w);
  poses.pop_back();
  EXPECT_THROW(alignVisualInertial(poses, w.preintegrations, w.T_b_c), InputError);
}

TEST(Initializer, NoiseFreeWindowGivesExactMetricGravityAlignedState) {
  SyntheticWindow w = makeWindow({});
  const InitializationResult r =
      initializeVisualInertial(w.keyframes, w.preintegrations, w.T_b_c, hpnp(), initOptions());
  ASSERT_TRUE(r.ok) << r.message;
  const StateErrors e = compare(r.states, w);
  // As above (measured the same), plus the BA's convergence in the positions (1e-10 m).
  EXPECT_LT(e.gravity_deg, 0.01);
  EXPECT_LT(e.velocity, 1e-4);
  EXPECT_LT(e.position, 1e-6);
  EXPECT_LT((r.states[0].gyro_bias - Eigen::Vector3d(0.01, -0.02, 0.015)).norm(), 1e-6);
}

TEST(Initializer, RealisticNoiseWithFewDepthFeatures) {
  for (uint64_t seed : {11, 12, 13}) {
    WindowOptions wo;
    wo.seed = seed;
    wo.imu_noise = true;
    wo.pixel_sigma_px = 0.7;
    wo.depth_noise = true;
    wo.depth_fraction = 0.1;  // ~10 % of the landmarks carry depth
    wo.accel_bias = Eigen::Vector3d(0.03, -0.02, 0.04);
    SyntheticWindow w = makeWindow(wo);
    const InitializationResult r =
        initializeVisualInertial(w.keyframes, w.preintegrations, w.T_b_c, hpnp(), initOptions());
    ASSERT_TRUE(r.ok) << "seed " << seed << ": " << r.message;
    const StateErrors e = compare(r.states, w);
    // The accelerometer bias is not estimated: |b_a|/g = 0.055/9.81 tilts gravity by ~0.3°.
    // Measured over the three seeds: gravity 0.25-0.27°, velocity <= 0.029 m/s, position <= 6.6 mm,
    // gyro bias <= 5e-4 rad/s; the bounds leave 3-4x.
    EXPECT_LT(e.gravity_deg, 1.0) << seed;
    EXPECT_LT(e.velocity, 0.1) << seed;
    EXPECT_LT(e.position, 0.02) << seed;
    EXPECT_LT((r.states[0].gyro_bias - wo.gyro_bias).norm(), 2e-3) << seed;
  }
}

TEST(Initializer, EpnpSeedAlsoInitializesWithPlentyOfDepth) {
  SyntheticWindow w = makeWindow({});
  EpnpRansacOptions eo;
  eo.focal_length_px = kFocal;
  const InitializationResult r =
      initializeVisualInertial(w.keyframes, w.preintegrations, w.T_b_c, EpnpRansac(eo), initOptions());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_LT(compare(r.states, w).gravity_deg, 0.01);
}

TEST(StaticInit, RecoversAttitudeAndGyroBiasFromStillSegment) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const ImuNoise noise;
  const double dt = 1e-9 * kImuDtNs;
  const Eigen::Matrix3d R_w_b = expSO3(Eigen::Vector3d(0.2, -0.3, 1.0));
  const Eigen::Vector3d bg(0.004, -0.006, 0.002);
  std::vector<ImuSample> samples;
  for (int s = 0; s < 800; ++s) {  // 2 s still
    ImuSample m;
    m.t_ns = s * kImuDtNs;
    m.gyro = bg + noise.gyroNoiseStd(dt) * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    m.accel = R_w_b.transpose() * -gravityVector() +
              noise.accelNoiseStd(dt) * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    samples.push_back(m);
  }
  const StaticInitResult r = initializeStatic(samples);
  ASSERT_TRUE(r.ok) << r.message;
  const Eigen::Vector3d g_est = r.state.q_w_b.conjugate() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d g_true = R_w_b.transpose() * Eigen::Vector3d(0, 0, -1);
  // 400 samples: the mean accel noise is 0.0147 m/s² /√400 ≈ 7e-4 → ~0.004°; mean gyro 2.4e-4.
  EXPECT_LT(std::atan2(g_est.cross(g_true).norm(), g_est.dot(g_true)) / kDeg, 0.05);
  EXPECT_LT((r.state.gyro_bias - bg).norm(), 1e-3);
  EXPECT_LT(r.state.v_w_b.norm(), 1e-12);
  const Eigen::Matrix3d R = r.state.q_w_b.toRotationMatrix();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), 0.0, 1e-9);
}

TEST(StaticInit, ReportsNotStaticForHandheldMotion) {
  const SyntheticWindow w = makeWindow({});  // 2 s of the handheld motion
  const StaticInitResult r = initializeStatic(w.imu);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::not_static) << r.message;
}

TEST(Initializer, HpnpInitializesWithThreeDepthLandmarksWhereEpnpCannot) {
  WindowOptions wo;
  wo.seed = 31;
  wo.pixel_sigma_px = 0.5;
  wo.depth_noise = true;
  wo.depth_fraction = 0.01;  // ~4 of the 400 landmarks carry depth
  SyntheticWindow w = makeWindow(wo);
  int depth_landmarks = 0;
  for (const auto& f : w.keyframes[0].features) depth_landmarks += f.hasDepth();
  ASSERT_GE(depth_landmarks, 2);
  ASSERT_LE(depth_landmarks, 3) << "the scenario must leave EPnP short of its 4 points";
  std::vector<Preintegration> pre_e = w.preintegrations;
  EpnpRansacOptions eo;
  eo.focal_length_px = kFocal;
  const InitializationResult re = initializeVisualInertial(w.keyframes, pre_e, w.T_b_c, EpnpRansac(eo), initOptions());
  EXPECT_FALSE(re.ok);
  EXPECT_EQ(re.failure, InitFailure::relative_pose_failed) << re.message;
  EXPECT_EQ(re.sfm.pose_failure, RelativePoseFailure::too_few_depth_points);
  const InitializationResult rh =
      initializeVisualInertial(w.keyframes, w.preintegrations, w.T_b_c, hpnp(), initOptions());
  ASSERT_TRUE(rh.ok) << rh.message;
  const StateErrors e = compare(rh.states, w);
  // Measured: gravity 0.044°, velocity 4.6 mm/s, position 1.9 mm (noise-free IMU, 0.5 px, depth
  // noise on the 3 landmarks that fix the scale); the bounds leave ~10x.
  EXPECT_LT(e.gravity_deg, 0.5);
  EXPECT_LT(e.velocity, 0.05);
  EXPECT_LT(e.position, 0.02);
}
