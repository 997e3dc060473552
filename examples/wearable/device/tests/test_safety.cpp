// Safety gate: guidance pauses while initializing, lost, IMU-only beyond the grace time or
// too uncertain, and resumes only after a few good frames.
#include <wroma/safety.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

namespace wroma {
namespace {

using S = rgbdvio::EstimatorStatus;
constexpr int64_t kMs = 1'000'000;

TEST(Safety, PausesAndResumesOnEstimatorStatus) {
  SafetyOptions o;
  o.imu_only_grace_s = 0.5;
  o.resume_after_frames = 3;
  SafetyMonitor m(o);
  SafetyState s = m.update(0, S::initializing);
  EXPECT_FALSE(s.guidance_allowed);
  EXPECT_EQ(s.reason, SafetyReason::initializing);
  // Three good frames are needed.
  EXPECT_FALSE(m.update(100 * kMs, S::ok).guidance_allowed);
  EXPECT_FALSE(m.update(200 * kMs, S::ok).guidance_allowed);
  s = m.update(300 * kMs, S::ok);
  EXPECT_TRUE(s.guidance_allowed);
  EXPECT_TRUE(s.changed);
  EXPECT_TRUE(s.message.empty());
  // Monocular VIO is still vision: allowed.
  EXPECT_TRUE(m.update(400 * kMs, S::degraded_vio).guidance_allowed);
  // IMU-only: tolerated for 0.5 s, then paused.
  EXPECT_TRUE(m.update(500 * kMs, S::imu_only).guidance_allowed);
  EXPECT_TRUE(m.update(1000 * kMs, S::imu_only).guidance_allowed);
  s = m.update(1001 * kMs, S::imu_only);
  EXPECT_FALSE(s.guidance_allowed);
  EXPECT_EQ(s.reason, SafetyReason::imu_only);
  EXPECT_EQ(s.message, "tracking lost, scan slowly");
  EXPECT_TRUE(s.changed);
  // Lost; then one good frame is not enough.
  s = m.update(1100 * kMs, S::lost);
  EXPECT_EQ(s.reason, SafetyReason::lost);
  EXPECT_FALSE(s.changed);
  s = m.update(1200 * kMs, S::ok);
  EXPECT_FALSE(s.guidance_allowed);
  EXPECT_EQ(s.reason, SafetyReason::lost);  // keeps saying why it paused
  m.update(1300 * kMs, S::ok);
  EXPECT_TRUE(m.update(1400 * kMs, S::ok).guidance_allowed);
  // A fresh IMU-only spell restarts the grace timer.
  EXPECT_TRUE(m.update(1500 * kMs, S::imu_only).guidance_allowed);
  EXPECT_TRUE(m.update(1900 * kMs, S::imu_only).guidance_allowed);
}

TEST(Safety, PoseUncertaintyAboveThresholdPauses) {
  SafetyOptions o;
  o.max_pose_sigma_m = 0.25;
  o.resume_after_frames = 1;
  SafetyMonitor m(o);
  EXPECT_TRUE(m.update(0, S::ok, 0.05).guidance_allowed);
  EXPECT_TRUE(m.update(1, S::ok, std::numeric_limits<double>::quiet_NaN()).guidance_allowed);
  const SafetyState s = m.update(2, S::ok, 0.26);
  EXPECT_FALSE(s.guidance_allowed);
  EXPECT_EQ(s.reason, SafetyReason::pose_uncertain);
  EXPECT_FALSE(m.update(3, S::ok, std::numeric_limits<double>::infinity()).guidance_allowed);
  EXPECT_TRUE(m.update(4, S::ok, 0.1).guidance_allowed);
  o.resume_after_frames = 0;
  EXPECT_THROW(SafetyMonitor{o}, rgbdvio::ConfigError);
}

TEST(Safety, PoseUncertaintyModelGrowsWithoutVision) {
  PoseUncertaintyOptions o;
  o.sigma_ok_m = 0.02;
  o.growth_degraded_m_per_s = 0.1;
  o.imu_only_accel_sigma_m_per_s2 = 0.2;
  PoseUncertaintyModel p(o);
  EXPECT_TRUE(std::isinf(p.update(0, S::initializing)));
  EXPECT_DOUBLE_EQ(p.update(1000 * kMs, S::ok), 0.02);
  EXPECT_NEAR(p.update(2000 * kMs, S::degraded_vio), 0.12, 1e-12);
  EXPECT_NEAR(p.update(3000 * kMs, S::imu_only), 0.12, 1e-12);
  EXPECT_NEAR(p.update(5000 * kMs, S::imu_only), 0.12 + 0.5 * 0.2 * 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(p.update(6000 * kMs, S::ok), 0.02);
  EXPECT_TRUE(std::isinf(p.update(7000 * kMs, S::lost)));
}

}  // namespace
}  // namespace wroma
