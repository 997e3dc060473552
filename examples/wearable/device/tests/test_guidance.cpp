// Guidance: sector boundaries, backward/forward/dead zone, the depth patch statistic, and the
// transitions between cases I, II and III on a synthetic camera.
#include <wroma/guidance.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

#include <cmath>

namespace wroma {
namespace {

using rgbdvio::PinholeCamera;
using rgbdvio::Transform;

PinholeCamera camera() {
  return PinholeCamera(640, 480, 500.0, 500.0, 320.0, 240.0);
}

Detection bowlAt(double u, double v, float half = 20.0f) {
  Detection d;
  d.class_id = 45;
  d.label = "bowl";
  d.score = 0.9f;
  d.box = cv::Rect2f(static_cast<float>(u) - half, static_cast<float>(v) - half, 2 * half, 2 * half);
  return d;
}

cv::Mat flatDepth(float z) {
  return cv::Mat(480, 640, CV_32FC1, cv::Scalar(z));
}

TEST(Guidance, SectorBoundariesFollowThePapersFigure) {
  // Exactly representable boundary angles: each sector is [centre − 22.5°, centre + 22.5°).
  EXPECT_EQ(sectorFromAngle(0.0), Direction::right);
  EXPECT_EQ(sectorFromAngle(-22.5), Direction::right);
  EXPECT_EQ(sectorFromAngle(22.4999), Direction::right);
  EXPECT_EQ(sectorFromAngle(22.5), Direction::up_right);
  EXPECT_EQ(sectorFromAngle(67.5), Direction::up);
  EXPECT_EQ(sectorFromAngle(112.5), Direction::up_left);
  EXPECT_EQ(sectorFromAngle(157.5), Direction::left);
  EXPECT_EQ(sectorFromAngle(180.0), Direction::left);
  EXPECT_EQ(sectorFromAngle(-180.0), Direction::left);
  EXPECT_EQ(sectorFromAngle(-157.5001), Direction::left);
  // The paper's example: down-left is [−157.5°, −112.5°].
  EXPECT_EQ(sectorFromAngle(-157.5), Direction::down_left);
  EXPECT_EQ(sectorFromAngle(-135.0), Direction::down_left);
  EXPECT_EQ(sectorFromAngle(-112.5001), Direction::down_left);
  EXPECT_EQ(sectorFromAngle(-112.5), Direction::down);
  EXPECT_EQ(sectorFromAngle(-67.5), Direction::down_right);
  EXPECT_EQ(sectorFromAngle(-22.5001), Direction::down_right);
  EXPECT_EQ(sectorFromAngle(337.5), Direction::right);  // wraps
  EXPECT_EQ(sectorFromAngle(-202.5), Direction::left);  // = 157.5°
  EXPECT_EQ(sectorFromAngle(-210.0), Direction::up_left);
}

TEST(Guidance, ImageAxesMapToSectors) {
  // {H} has image axes: y_h grows downwards, so a point below the centre is "down".
  EXPECT_EQ(sectorFromAngle(sectorAngleDeg(1.0, 0.0)), Direction::right);
  EXPECT_EQ(sectorFromAngle(sectorAngleDeg(0.0, -1.0)), Direction::up);
  EXPECT_EQ(sectorFromAngle(sectorAngleDeg(0.0, 1.0)), Direction::down);
  EXPECT_EQ(sectorFromAngle(sectorAngleDeg(-1.0, 1.0)), Direction::down_left);
  EXPECT_EQ(sectorFromAngle(sectorAngleDeg(-1.0, -1.0)), Direction::up_left);
  EXPECT_EQ(sectorFromAngle(sectorAngleDeg(1.0, 1.0)), Direction::down_right);
  EXPECT_EQ(motorsFor(Direction::down_left), 0x02 | 0x04);
}

TEST(Guidance, BackwardForwardAndDeadZone) {
  GuidanceOptions o;
  o.dead_zone_m = 0.05;
  o.dead_zone_deg = 5.0;
  Guidance g(camera(), Transform::identity(), o);
  EXPECT_EQ(g.commandForPoint({0.0, 0.0, -0.2}).kind, CommandKind::backward);
  EXPECT_EQ(g.commandForPoint({0.3, 0.0, 0.0}).kind, CommandKind::backward);  // Z_h = 0
  EXPECT_EQ(g.commandForPoint({0.04, 0.0, 0.5}).kind, CommandKind::forward);  // inside 5 cm
  const GuidanceOutput right = g.commandForPoint({0.06, 0.0, 0.5});
  EXPECT_EQ(right.kind, CommandKind::lateral);
  EXPECT_EQ(right.direction, Direction::right);
  EXPECT_DOUBLE_EQ(right.distance_m, 0.5);
  // Far away the angular dead zone governs: 5° at 3 m is 26 cm.
  EXPECT_EQ(g.commandForPoint({0.2, 0.0, 3.0}).kind, CommandKind::forward);
  EXPECT_EQ(g.commandForPoint({0.3, 0.0, 3.0}).kind, CommandKind::lateral);
  EXPECT_EQ(g.commandForPoint({0.02, 0.03, 0.05}).kind, CommandKind::reached);
  o.dead_zone_deg = 50.0;
  EXPECT_THROW(Guidance(camera(), Transform::identity(), o), rgbdvio::ConfigError);
}

TEST(Guidance, DepthPatchMedianNeedsEnoughValidPoints) {
  GuidanceOptions o;
  o.patch_half_size_px = 2;  // 25 pixels
  o.min_valid_depth_points = 10;
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(0.0f));
  // 9 valid readings: one short of the minimum.
  for (int i = 0; i < 9; ++i) depth.at<float>(238 + i / 5, 318 + i % 5) = 1.0f;
  DepthPatchResult r = depthPatchMedian(depth, {320.0, 240.0}, o);
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.valid_points, 9);
  EXPECT_EQ(r.patch_points, 25);
  // Ten readings, three of them background at 4 m and one outlier near: the median holds.
  const float vals[] = {1.0f, 1.02f, 0.98f, 1.01f, 0.99f, 1.0f, 4.0f, 4.0f, 4.0f, 0.31f};
  depth.setTo(0.0f);
  for (int i = 0; i < 10; ++i) depth.at<float>(238 + i / 5, 318 + i % 5) = vals[i];
  r = depthPatchMedian(depth, {320.0, 240.0}, o);
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.depth_m, 1.005, 1e-6);  // even count: mean of the 5th and 6th of the sorted ten
  // Readings beyond the range do not count as valid, they are counted apart; NaN is ignored.
  depth.setTo(6.0f);
  depth.at<float>(240, 320) = std::numeric_limits<float>::quiet_NaN();
  r = depthPatchMedian(depth, {320.0, 240.0}, o);
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.beyond_range, 24);
  // A patch at the image corner only counts its pixels inside the image.
  r = depthPatchMedian(flatDepth(1.0f), {0.0, 0.0}, o);
  EXPECT_EQ(r.patch_points, 9);
  EXPECT_FALSE(r.valid);
}

GuidanceOptions singleFrame() {
  GuidanceOptions o;
  o.confirm_frames = 1;  // these tests step one frame per case
  return o;
}

TEST(Guidance, CasesOneTwoThreeAndBack) {
  Guidance g(camera(), Transform::identity(), singleFrame());
  const Transform T_w_b = Transform::identity();
  // Nothing seen yet.
  GuidanceOutput out = g.update(0, T_w_b, {}, cv::Mat());
  EXPECT_EQ(out.target_case, TargetCase::none);
  EXPECT_EQ(out.kind, CommandKind::none);

  // Case II: detected to the right, depth all beyond range.
  out = g.update(100, T_w_b, {bowlAt(420, 240)}, flatDepth(7.0f));
  EXPECT_EQ(out.target_case, TargetCase::in_view_far);
  EXPECT_TRUE(out.newly_found);
  EXPECT_FALSE(out.range_known);
  EXPECT_EQ(out.kind, CommandKind::lateral);
  EXPECT_EQ(out.direction, Direction::right);
  // Centred: walk forward.
  out = g.update(200, T_w_b, {bowlAt(322, 241)}, flatDepth(7.0f));
  EXPECT_EQ(out.kind, CommandKind::walk_forward);
  EXPECT_FALSE(out.newly_found);

  // Case I: with depth 1.5 m, box 100 px up-left of the centre → x = y = −0.3 m.
  out = g.update(300, T_w_b, {bowlAt(220, 140)}, flatDepth(1.5f));
  EXPECT_EQ(out.target_case, TargetCase::in_view_depth);
  EXPECT_TRUE(out.range_known);
  EXPECT_NEAR(out.p_h.x(), -0.3, 1e-6);
  EXPECT_NEAR(out.p_h.y(), -0.3, 1e-6);
  EXPECT_NEAR(out.distance_m, 1.5, 1e-6);
  EXPECT_EQ(out.direction, Direction::up_left);
  ASSERT_TRUE(g.memory().has_value());
  const Eigen::Vector3d p_w = g.memory()->p_w;

  // Case III: the camera turns 90° to the left (about −y, the image's up axis) and the target
  // leaves the view: the stored point (−0.3, −0.3, 1.5) is now at (1.5, −0.3, 0.3), right.
  const Transform T_w_b2(Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY())),
                         Eigen::Vector3d::Zero());
  out = g.update(400, T_w_b2, {}, cv::Mat());
  EXPECT_EQ(out.target_case, TargetCase::remembered);
  const Eigen::Vector3d expect = T_w_b2.inverse() * p_w;
  EXPECT_NEAR((out.p_h - expect).norm(), 0.0, 1e-9);
  EXPECT_GT(out.p_h.x(), 1.0);  // far to the right now
  EXPECT_EQ(out.direction, Direction::right);
  // Turning the other way puts it behind the hand plane: backward.
  const Transform T_w_b3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())),
                         Eigen::Vector3d::Zero());
  out = g.update(500, T_w_b3, {}, cv::Mat());
  EXPECT_EQ(out.kind, CommandKind::backward);

  // Back to the view, too close for depth (0 everywhere): the measured point's range is kept
  // (case III with a fresh bearing), never "far away".
  out = g.update(600, T_w_b, {bowlAt(220, 140)}, flatDepth(0.0f));
  EXPECT_EQ(out.target_case, TargetCase::remembered);
  EXPECT_TRUE(out.range_known);
  EXPECT_NEAR(out.p_h.norm(), p_w.norm(), 1e-6);
}

TEST(Guidance, CentreBehindSurfacePushesTheStoredPointAlongTheHorizontalRay) {
  // A level camera: x right = world −y, y down = world −z, z forward = world x.
  Eigen::Matrix3d R_level;
  R_level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Transform level(Eigen::Quaterniond(R_level), Eigen::Vector3d::Zero());
  GuidanceOptions o = singleFrame();
  // Off: the near surface 2 m ahead.
  Guidance off(camera(), Transform::identity(), o);
  off.update(0, level, {bowlAt(320, 240)}, flatDepth(2.0f));
  ASSERT_TRUE(off.memory().has_value());
  EXPECT_NEAR((off.memory()->p_w - Eigen::Vector3d(2.0, 0.0, 0.0)).norm(), 0.0, 1e-9);
  // A 40 px box at 2 m with f = 500 px is 0.16 m wide: half of it behind the surface.
  o.centre_behind_surface = 0.5;
  Guidance g(camera(), Transform::identity(), o);
  GuidanceOutput out = g.update(0, level, {bowlAt(320, 240)}, flatDepth(2.0f));
  ASSERT_TRUE(g.memory().has_value());
  EXPECT_NEAR((g.memory()->p_w - Eigen::Vector3d(2.08, 0.0, 0.0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(out.distance_m, 2.08, 1e-9);
  // Capped.
  o.centre_behind_max_m = 0.05;
  Guidance capped(camera(), Transform::identity(), o);
  capped.update(0, level, {bowlAt(320, 240)}, flatDepth(2.0f));
  EXPECT_NEAR(capped.memory()->p_w.x(), 2.05, 1e-9);
  // Seen from straight above (camera z = world −z) the ray has no horizontal part: no push.
  Eigen::Matrix3d R_down;
  R_down << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  const Transform down(Eigen::Quaterniond(R_down), Eigen::Vector3d::Zero());
  Guidance above(camera(), Transform::identity(), o);
  above.update(0, down, {bowlAt(320, 240)}, flatDepth(0.6f));
  EXPECT_NEAR((above.memory()->p_w - Eigen::Vector3d(0.0, 0.0, -0.6)).norm(), 0.0, 1e-6);  // depth is float
  o.centre_behind_surface = 1.5;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
}

TEST(Guidance, RememberedTargetBecomesUncertainWithTimeAndTravel) {
  GuidanceOptions o = singleFrame();
  o.sigma_seen_m = 0.02;
  o.sigma_growth_per_s = 0.01;
  o.sigma_growth_per_m = 0.1;
  o.uncertain_sigma_m = 0.3;
  Guidance g(camera(), Transform::identity(), o);
  g.update(0, Transform::identity(), {bowlAt(320, 240)}, flatDepth(2.0f));
  // 10 s later, not moved: σ = 0.02 + 0.1 = 0.12 → still trusted.
  GuidanceOutput out = g.update(10'000'000'000, Transform::identity(), {}, cv::Mat());
  EXPECT_NEAR(out.target_sigma_m, 0.12, 1e-9);
  EXPECT_FALSE(out.target_uncertain);
  // Walk 2 m sideways: σ = 0.02 + 0.1 + 0.2 = 0.32 → uncertain.
  const Transform moved(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2.0, 0.0, 0.0));
  out = g.update(10'000'000'000, moved, {}, cv::Mat());
  EXPECT_NEAR(out.target_sigma_m, 0.32, 1e-9);
  EXPECT_TRUE(out.target_uncertain);
  // Seen again with depth: trusted again.
  out = g.update(11'000'000'000, moved, {bowlAt(320, 240)}, flatDepth(2.0f));
  EXPECT_FALSE(out.target_uncertain);
  EXPECT_NEAR(out.target_sigma_m, 0.02, 1e-9);
}

TEST(Guidance, AWidenedMemoryKeepsItsPointWithMoreUncertaintyUntilSeenAgain) {
  GuidanceOptions o = singleFrame();
  o.sigma_seen_m = 0.02;
  o.sigma_growth_per_s = 0.0;
  o.sigma_growth_per_m = 0.0;
  o.uncertain_sigma_m = 0.3;
  Guidance g(camera(), Transform::identity(), o);
  g.update(0, Transform::identity(), {bowlAt(320, 240)}, flatDepth(2.0f));
  const Eigen::Vector3d stored = g.memory()->p_w;
  g.widenMemory(0.15);
  GuidanceOutput out = g.update(1'000'000'000, Transform::identity(), {}, cv::Mat());
  EXPECT_EQ(out.target_case, TargetCase::remembered);
  EXPECT_NEAR(out.target_sigma_m, 0.17, 1e-9);
  EXPECT_FALSE(out.target_uncertain);
  EXPECT_EQ(g.memory()->p_w, stored);
  g.widenMemory(0.15);  // a second reset: beyond uncertain_sigma_m
  out = g.update(2'000'000'000, Transform::identity(), {}, cv::Mat());
  EXPECT_TRUE(out.target_uncertain);
  // Seen again: the new sight's σ.
  out = g.update(3'000'000'000, Transform::identity(), {bowlAt(320, 240)}, flatDepth(2.0f));
  EXPECT_NEAR(out.target_sigma_m, 0.02, 1e-9);
  // Without a memory it does nothing.
  Guidance empty(camera(), Transform::identity(), o);
  empty.widenMemory(0.1);
  EXPECT_FALSE(empty.memory().has_value());
}

TEST(Guidance, ARememberedPointIsGuidedToAsIfMeasuredThen) {
  GuidanceOptions o = singleFrame();
  o.sigma_seen_m = 0.02;
  o.sigma_growth_per_s = 0.05;
  o.sigma_growth_per_m = 0.0;
  Guidance g(camera(), Transform::identity(), o);
  const Eigen::Vector3d p_w(0.3, 0.0, 2.0);  // 0.3 m right of the optical axis, 2 m ahead
  g.remember(1'000'000'000, p_w);
  ASSERT_TRUE(g.memory().has_value());
  EXPECT_TRUE(g.memory()->range_known);
  GuidanceOutput out = g.update(3'000'000'000, Transform::identity(), {}, cv::Mat());
  EXPECT_EQ(out.target_case, TargetCase::remembered);
  EXPECT_TRUE(out.range_known);
  EXPECT_NEAR(out.p_h.norm(), p_w.norm(), 1e-9);
  EXPECT_NEAR(out.target_sigma_m, 0.02 + 0.05 * 2.0, 1e-9) << "sigma grows from the time given";
  EXPECT_EQ(out.kind, g.commandForPoint(out.p_h).kind);
}

TEST(Guidance, UsesTheExtrinsicAndIgnoresOtherClasses) {
  // Camera 10 cm to the right of the body: the stored world point must include it.
  const Transform T_b_c(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0.0, 0.0));
  Guidance g(camera(), T_b_c, singleFrame());
  Detection cup = bowlAt(320, 240);
  cup.class_id = 41;
  GuidanceOutput out = g.update(0, Transform::identity(), {cup}, flatDepth(1.0f));
  EXPECT_EQ(out.target_case, TargetCase::none);
  Detection weak = bowlAt(320, 240);
  weak.score = 0.1f;
  out = g.update(1, Transform::identity(), {weak}, flatDepth(1.0f));
  EXPECT_EQ(out.target_case, TargetCase::none);
  out = g.update(2, Transform::identity(), {cup, bowlAt(320, 240)}, flatDepth(1.0f));
  EXPECT_EQ(out.target_case, TargetCase::in_view_depth);
  ASSERT_TRUE(g.memory());
  EXPECT_NEAR((g.memory()->p_w - Eigen::Vector3d(0.1, 0.0, 1.0)).norm(), 0.0, 1e-9);
}

TEST(Guidance, ALoneDetectionIsIgnoredUntilConfirmed) {
  GuidanceOptions o;
  o.confirm_frames = 3;
  o.refound_after_s = 3.0;
  Guidance g(camera(), Transform::identity(), o);
  g.update(0, Transform::identity(), {bowlAt(320, 240)}, flatDepth(1.0f));
  g.update(100'000'000, Transform::identity(), {bowlAt(320, 240)}, flatDepth(1.0f));
  EXPECT_FALSE(g.memory().has_value());  // two frames: not yet
  GuidanceOutput out = g.update(200'000'000, Transform::identity(), {bowlAt(320, 240)}, flatDepth(1.0f));
  EXPECT_EQ(out.target_case, TargetCase::in_view_depth);
  EXPECT_TRUE(out.newly_found);
  // A single false detection elsewhere (far, no depth) does not replace the memory.
  out = g.update(300'000'000, Transform::identity(), {}, cv::Mat());
  out = g.update(400'000'000, Transform::identity(), {bowlAt(600, 50)}, flatDepth(7.0f));
  EXPECT_EQ(out.target_case, TargetCase::remembered);
  EXPECT_TRUE(g.memory()->range_known);
  // Seen again within 3 s: not announced as found again; after 3 s unseen: announced.
  for (int i = 0; i < 3; ++i)
    out = g.update(500'000'000 + i * 100'000'000, Transform::identity(), {bowlAt(320, 240)}, flatDepth(1.0f));
  EXPECT_FALSE(out.newly_found);
  g.update(3'900'000'000, Transform::identity(), {}, cv::Mat());  // out of sight since 0.7 s
  for (int i = 0; i < 3; ++i) {
    out = g.update(4'000'000'000 + i * 100'000'000, Transform::identity(), {bowlAt(320, 240)}, flatDepth(1.0f));
    EXPECT_EQ(out.newly_found, i == 2) << i;  // confirmed on the third frame, 3.5 s after the last sighting
  }
}

TEST(Guidance, AConfirmWindowToleratesMissedDetections) {
  GuidanceOptions o;
  o.confirm_frames = 3;
  o.confirm_window = 6;
  Guidance g(camera(), Transform::identity(), o);
  // Boxed on frames 0, 2, 4 (every other detector frame): never three in a row.
  GuidanceOutput out;
  for (int i = 0; i < 4; ++i) {
    const std::vector<Detection> d = i % 2 == 0 ? std::vector<Detection>{bowlAt(320, 240)} : std::vector<Detection>{};
    out = g.update(i * 100'000'000LL, Transform::identity(), d, flatDepth(1.0f));
    EXPECT_FALSE(g.memory().has_value()) << i;
  }
  out = g.update(400'000'000, Transform::identity(), {bowlAt(320, 240)}, flatDepth(1.0f));
  EXPECT_EQ(out.target_case, TargetCase::in_view_depth);
  EXPECT_TRUE(out.newly_found);
  // Consecutive confirmation (window 0) never confirms the same sequence.
  o.confirm_window = 0;
  Guidance c(camera(), Transform::identity(), o);
  for (int i = 0; i < 9; ++i) {
    const std::vector<Detection> d = i % 2 == 0 ? std::vector<Detection>{bowlAt(320, 240)} : std::vector<Detection>{};
    c.update(i * 100'000'000LL, Transform::identity(), d, flatDepth(1.0f));
  }
  EXPECT_FALSE(c.memory().has_value());
  o.confirm_window = -1;
  EXPECT_THROW(Guidance(camera(), Transform::identity(), o), rgbdvio::ConfigError);
}

}  // namespace
}  // namespace wroma
