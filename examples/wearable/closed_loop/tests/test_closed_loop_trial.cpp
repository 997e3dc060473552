// A short closed-loop trial with everything in the loop: frames rendered along the user's
// motion, rgbdvio, NanoDet, the haptic bytes through the sketch's decoder. Skips without the
// NanoDet model (models/fetch_nanodet.sh).
#include <wroma/closed_loop_trial.h>
#include <wroma/speech.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>

namespace wroma {
namespace {

bool haveModel() {
  const char* env = std::getenv("WROMA_MODEL_DIR");
  const std::string dir = env != nullptr ? env : WROMA_TEST_MODEL_DIR;
  return std::filesystem::exists(dir + "/nanodet.onnx");
}

TEST(ClosedLoopTrial, ShortTrialRunsTheWholeDeviceInTheLoop) {
  if (!haveModel()) GTEST_SKIP() << "no nanodet.onnx (run examples/wearable/models/fetch_nanodet.sh)";
  ClosedLoopOptions o;
  o.time_limit_s = 6.0;
  o.start_distance_min_m = o.start_distance_max_m = 2.0;
  o.escort_path_factor = 1.0;
  std::vector<ClosedLoopCommand> commands;
  const ClosedLoopResult r = runClosedLoopTrial(o, 3, "", &commands);

  // The estimator initialized during the show phase and the bowl was seen and boxed there:
  // NanoDet reads the glazed bowl (the default) as a bowl on most frames it is in view.
  EXPECT_TRUE(o.glazed_bowl);
  EXPECT_GE(r.detector_frames_bowl_visible, 25);
  EXPECT_GE(r.detected_by_range[0], r.visible_by_range[0] / 2) << "boxed nearer than 1.5 m";
  EXPECT_GE(r.init_time_s, 0.0);
  EXPECT_LT(r.init_time_s, o.show_duration_s + 5.0);
  // Every command's haptic frame went through the C decoder and was accepted.
  EXPECT_GT(r.haptic_frames_sent, 0);
  EXPECT_EQ(r.haptic_frames_accepted, r.haptic_frames_sent);
  EXPECT_GT(r.commands, 0) << "the search phase produced commands";
  ASSERT_FALSE(commands.empty());
  EXPECT_EQ(commands.front().frame_hex.substr(0, 2), "a5") << "frames start with the protocol's start byte";
  // 30 Hz frames; NanoDet on every third.
  EXPECT_GT(r.cost.frames, static_cast<int>(30 * (o.show_duration_s + o.time_limit_s)) - 5);
  EXPECT_NEAR(r.cost.detector_frames, (r.cost.frames + 2) / 3, 1);
  EXPECT_EQ(r.cost.guidance_frames, r.cost.detector_frames);
  EXPECT_GT(r.cost.frontend_ms, 0.0);
  EXPECT_GT(r.cost.detector_ms, 0.0);
  EXPECT_EQ(r.cost.latency_ms.size(), commands.size()) << "one latency per command";
  // The start is 2 m from the bowl, looking away from it.
  EXPECT_NEAR(r.start_distance_m, 2.0, 0.35);
  EXPECT_GT(r.final_distance_m, 0.0);
  // The pose estimate stays near the truth over this short walk.
  EXPECT_LT(r.final_pose_error_m, 0.3);
}

TEST(ClosedLoopTrial, SameSeedSameTrial) {
  if (!haveModel()) GTEST_SKIP() << "no nanodet.onnx";
  ClosedLoopOptions o;
  o.time_limit_s = 1.0;
  o.start_distance_min_m = o.start_distance_max_m = 1.5;
  o.escort_path_factor = 1.0;
  o.show_duration_s = 2.0;
  const ClosedLoopResult a = runClosedLoopTrial(o, 5);
  const ClosedLoopResult b = runClosedLoopTrial(o, 5);
  EXPECT_EQ(a.commands, b.commands);
  EXPECT_EQ(a.cost.frames, b.cost.frames);
  EXPECT_DOUBLE_EQ(a.final_distance_m, b.final_distance_m);
  EXPECT_DOUBLE_EQ(a.final_pose_error_m, b.final_pose_error_m);
}

/// Checks the device's distance to the bowl against the true one on every search command of
/// known range; returns how many there were.
int expectDeviceDistancesNearTheTrueOnes(const std::vector<ClosedLoopCommand>& commands, double tolerance_m) {
  int ranged = 0;
  for (const auto& c : commands) {
    if (c.t_s < 0.0 || c.device_distance_m < 0.0) continue;
    EXPECT_NEAR(c.device_distance_m, c.true_distance_m, tolerance_m) << c.text;
    ++ranged;
  }
  return ranged;
}

TEST(PerceptionOracle, AllGivesTheDeviceTheTruthAndRendersNothing) {
  ClosedLoopOptions o;
  o.oracle = PerceptionOracle::all;
  o.time_limit_s = 8.0;
  o.start_distance_min_m = o.start_distance_max_m = 2.0;
  o.escort_path_factor = 1.0;
  o.policy.say_distance = true;
  std::vector<ClosedLoopCommand> commands;
  const ClosedLoopResult r = runClosedLoopTrial(o, 3, "", &commands);
  EXPECT_NEAR(r.init_time_s, 1.0 / 30.0, 1e-9) << "the true pose from the first frame";
  EXPECT_NEAR(r.final_pose_error_m, 0.0, 1e-9);
  EXPECT_EQ(r.estimator_resets, 0);
  EXPECT_EQ(r.cost.detector_frames, 0) << "NanoDet does not run";
  EXPECT_NEAR(r.cost.guidance_frames, (r.cost.frames + 2) / 3, 1) << "the guidance runs on every third frame";
  EXPECT_EQ(r.cost.render_ms, 0.0) << "nothing is rendered";
  EXPECT_EQ(r.cost.frontend_ms + r.cost.window_ms, 0.0) << "nothing is estimated";
  EXPECT_EQ(r.detector_frames_bowl_visible, 0);
  // The device's distance to the bowl is the true one on every command of known range.
  EXPECT_GT(expectDeviceDistancesNearTheTrueOnes(commands, 1e-9), 0);
}

TEST(PerceptionOracle, TargetStoresTheTrueBowlInTheEstimatorsFrame) {
  ClosedLoopOptions o;
  o.oracle = PerceptionOracle::target;
  o.time_limit_s = 3.0;
  o.start_distance_min_m = o.start_distance_max_m = 1.5;
  o.escort_path_factor = 1.0;
  o.show_duration_s = 2.0;
  std::vector<ClosedLoopCommand> commands;
  const ClosedLoopResult r = runClosedLoopTrial(o, 5, "", &commands);
  EXPECT_GE(r.init_time_s, 0.0) << "the estimator runs";
  EXPECT_GT(r.cost.frontend_ms, 0.0);
  EXPECT_EQ(r.cost.detector_frames, 0) << "NanoDet does not run";
  // The stored bowl is the truth relative to the device while it is in view, and carried by the
  // estimator's motion while it is not: the device's distance differs from the true one by the
  // estimator's drift since the bowl was last in view.
  EXPECT_GT(expectDeviceDistancesNearTheTrueOnes(commands, 0.05), 0);
}

TEST(PerceptionOracle, AReachIntoTheTablesDepthShadowIsPulledBackAndReachesTheBowl) {
  // Seed 4 with the steer policy and a perfect detector: the aimed reach takes the hand 0.11 m
  // from the bowl, closer to the table than the depth's minimum range, and tracking is lost
  // there before the next command. With the distance of the last guided command (1.06 m, before
  // the reach) the device held the user still until the limit; with the last pose's it pulls
  // the hand back and the bowl is reached. The estimator runs without the track noise model
  // along the motion, t_d's prior, the depth's slope in its noise, the accelerometer-bias prior
  // and the new features' gyroscope velocity, with which tracking is lost there (with the
  // defaults it holds, and the pull-back would go untested).
  ClosedLoopOptions o;
  o.estimator_settings = {"adapt_pixel_sigma_per_speed=false", "td_sigma_s=0", "depth_noise_from_slope=false",
                          "accel_bias_prior_sigma=0", "tracker.new_feature_gyro_velocity=false"};
  applyPolicyPreset("steer", &o);
  o.oracle = PerceptionOracle::target;
  o.time_limit_s = 40.0;
  std::vector<ClosedLoopCommand> commands;
  const ClosedLoopResult r = runClosedLoopTrial(o, 4, "", &commands);
  bool pulled = false;
  for (const auto& c : commands) pulled |= c.text == "tracking lost, pull back";
  EXPECT_TRUE(pulled);
  EXPECT_TRUE(r.success) << "final distance " << r.final_distance_m << " m";
}

TEST(ClosedLoopOptions, PoliciesByName) {
  ClosedLoopOptions o;
  applyPolicyPreset("steer", &o);
  EXPECT_TRUE(o.policy.steer_by_heading && o.policy.aim_by_axes && o.policy.lost_pull_back && o.policy.hold);
  EXPECT_EQ(o.policy.period_s, 1.0);
  EXPECT_EQ(o.guidance.confirm_window, 6);
  EXPECT_NO_THROW(o.validate());
  applyPolicyPreset("flow", &o);
  EXPECT_TRUE(o.policy.flow && o.policy.hold && o.policy.lost_pull_back && !o.policy.steer_by_heading);
  EXPECT_EQ(o.policy.period_s, 0.1);
  EXPECT_EQ(o.guidance.confirm_window, 6);
  EXPECT_NO_THROW(o.validate());
  applyPolicyPreset("paper", &o);
  EXPECT_FALSE(o.policy.steer_by_heading || o.policy.flow);
  EXPECT_EQ(o.policy.period_s, 2.0);
  EXPECT_EQ(o.guidance.confirm_window, 0);
  EXPECT_THROW(applyPolicyPreset("fast", &o), rgbdvio::ConfigError);
}

TEST(PerceptionOracle, NamesRoundTripAndUnknownOnesAreRefused) {
  for (const PerceptionOracle p : {PerceptionOracle::none, PerceptionOracle::target, PerceptionOracle::all}) {
    EXPECT_EQ(perceptionOracleFromString(toString(p)), p);
  }
  EXPECT_THROW(perceptionOracleFromString("pose"), rgbdvio::ConfigError);
  EXPECT_EQ(ClosedLoopOptions().oracle, PerceptionOracle::none);
}

/// A scheduler's command for a target at p_h (metres, hand frame) with known range.
DeviceCommand commandFor(const Eigen::Vector3d& p_h) {
  Guidance g(rgbdvio::PinholeCamera(640, 480, 500.0, 500.0, 320.0, 240.0), rgbdvio::Transform::identity());
  DeviceCommand c;
  c.guidance = g.commandForPoint(p_h);
  c.text = guidanceSentence(c.guidance, "bowl");
  const auto h = hapticFor(c.guidance, 1000);
  c.has_haptic = h.has_value();
  if (h) c.haptic = *h;
  return c;
}

TEST(DevicePolicy, ANearTargetBehindTheImagePlaneGetsTheLateralDirection) {
  DevicePolicyOptions p;
  p.behind_as_lateral = true;
  // 0.5 m below the hand (y down), 0.1 m behind the image plane: passed over it.
  DeviceCommand c = commandFor({0.0, 0.5, -0.1});
  ASSERT_EQ(c.guidance.kind, CommandKind::backward);
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_EQ(c.guidance.direction, Direction::down);
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_EQ(c.text, "move down");
  // Straight behind, or beyond behind_lateral_within_m: still "backward".
  c = commandFor({0.0, 0.1, -0.8});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::backward);
  c = commandFor({0.0, 1.5, -0.2});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::backward);
  // Off: the paper's "backward".
  c = commandFor({0.0, 0.5, -0.1});
  EXPECT_TRUE(applyDevicePolicy(DevicePolicyOptions(), Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::backward);
}

TEST(DevicePolicy, NoNewWalkingDistanceWhileTheUserWalks) {
  DevicePolicyOptions p;
  p.no_walk_while_walking = true;
  p.combined = true;
  DeviceCommand c = commandFor({0.0, 0.0, 3.0});
  ASSERT_EQ(c.guidance.kind, CommandKind::forward);
  EXPECT_FALSE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), true, "bowl", &c));
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  // A small lateral correction while walking goes out without the forward part.
  c = commandFor({0.5, 0.0, 3.0});
  ASSERT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), true, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kRight);
  EXPECT_EQ(c.text, "move right");
  c = commandFor({0.5, 0.0, 3.0});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kRight | motor::kForward);
  EXPECT_EQ(c.text, "move right, forward, 3.0 metres");
  // Within near_m a forward command is a reach: never held back.
  c = commandFor({0.0, 0.0, 0.5});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), true, "bowl", &c));
}

TEST(DevicePolicy, HoldLetsAProportionalPatternLastTheWholeCorrection) {
  DevicePolicyOptions p;
  p.proportional = true;
  DeviceCommand c = commandFor({0.0, 0.3, 0.4});  // 0.3 m below, within reach: 3 s at 0.1 m/s
  ASSERT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.duration_ms, 1000);  // capped at pattern_ms
  p.hold = true;
  c = commandFor({0.0, 0.3, 0.4});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.duration_ms, 3000);
  c = commandFor({0.0, 0.5, 0.2});  // 5 s of shift: capped
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.duration_ms, p.hold_max_ms);
}

TEST(DevicePolicy, HoldKeepsTheSamePatternBackUntilItHasEndedAndSettled) {
  DevicePolicyOptions p;
  p.hold = true;
  const DeviceCommand right = commandFor({0.5, 0.0, 3.0});  // "move right", 1 s
  const DeviceCommand left = commandFor({-0.5, 0.0, 3.0});
  ASSERT_EQ(lateralPatternOf(right), motor::kRight);
  // A right pattern sent at 0 s runs until 1 s.
  EXPECT_TRUE(repeatsHeldPattern(p, right, motor::kRight, 1.0, 0.5));
  EXPECT_FALSE(repeatsHeldPattern(p, right, motor::kRight, 1.0, 1.2));
  EXPECT_FALSE(repeatsHeldPattern(p, left, motor::kRight, 1.0, 0.5)) << "a different correction replaces it";
  p.hold_settle_s = 0.5;
  EXPECT_TRUE(repeatsHeldPattern(p, right, motor::kRight, 1.0, 1.2));
  EXPECT_FALSE(repeatsHeldPattern(p, right, motor::kRight, 1.0, 1.6));
  p.hold = false;
  EXPECT_FALSE(repeatsHeldPattern(p, right, motor::kRight, 1.0, 0.5));
  // Only lateral patterns are held: a forward one, a stop and a pause start none.
  EXPECT_EQ(lateralPatternOf(commandFor({0.0, 0.0, 3.0})), 0);
  DeviceCommand pause = right;
  pause.paused = true;
  EXPECT_EQ(lateralPatternOf(pause), 0);
}

TEST(DevicePolicy, AimBeforeTheReachTiltsInsteadOfShifting) {
  DevicePolicyOptions p;
  p.proportional = p.say_distance = p.combined = p.hold = true;
  p.aim_before_reach = true;
  // 0.5 m below and 0.35 m ahead (55 degrees down): tilt for 55 / 30 s, no distance said.
  DeviceCommand c = commandFor({0.0, 0.5, 0.35});
  ASSERT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_EQ(c.text, "move down");
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * 55.0 / 30.0, 5.0);
  // Sideways at the turn rate.
  c = commandFor({0.35, 0.0, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_EQ(c.text, "move right");
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * 45.0 / 60.0, 5.0);
  // Once a distance within reach was said the hand shifts: the distance is said again.
  c = commandFor({0.0, 0.5, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, true));
  EXPECT_EQ(c.text, "move down, 0.6 metres");
  EXPECT_EQ(c.haptic.duration_ms, p.hold_max_ms);  // 0.5 m at 0.1 m/s, capped
  // Near the axis: the ordinary command.
  c = commandFor({0.0, 0.1, 0.6});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_EQ(c.text, "move down, forward, 0.6 metres");
}

TEST(DevicePolicy, AimStopsWhereTheWristCannotTilt) {
  DevicePolicyOptions p;
  p.proportional = p.say_distance = p.hold = true;
  p.aim_before_reach = true;
  // A level device: hand x right = world −y, y down = world −z, z forward = world x (z up).
  Eigen::Matrix3d level;
  level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  // 0.5 m below and 0.35 m ahead: 55 degrees below the horizon. Beyond a 50 degree limit the
  // hand is shifted (the distance is said); within a 60 degree limit the device is aimed.
  p.aim_max_pitch_deg = 50.0;
  DeviceCommand c = commandFor({0.0, 0.5, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c, false));
  EXPECT_EQ(c.text, "move down, 0.6 metres");
  EXPECT_EQ(c.haptic.duration_ms, p.hold_max_ms);
  p.aim_max_pitch_deg = 60.0;
  c = commandFor({0.0, 0.5, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c, false));
  EXPECT_EQ(c.text, "move down");
  // The limit is on the world's vertical, not on the angle off the axis: the same point seen
  // by a device rolled on its side (hand y = world −y) lies level with the hand, and is aimed at.
  Eigen::Matrix3d rolled;  // hand x = world z, y = world −y, z = world x
  rolled << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  p.aim_max_pitch_deg = 50.0;
  c = commandFor({0.0, 0.5, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, rolled, false, "bowl", &c, false));
  EXPECT_EQ(c.text, "move down");
}

TEST(DevicePolicy, NoCombinedCommandWithinReach) {
  DevicePolicyOptions p;
  p.combined = p.say_distance = true;
  p.combined_far_only = true;
  // 10 degrees off the axis, 0.6 m away: the lateral part alone, no reach along the axis.
  DeviceCommand c = commandFor({0.0, 0.1, 0.6});
  ASSERT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_EQ(c.text, "move down, 0.6 metres");
  // Beyond reach it is still combined.
  c = commandFor({0.0, 0.3, 2.0});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown | motor::kForward);
  EXPECT_EQ(c.text, "move down, forward, 2.0 metres");
  // Without the flag, within reach: combined.
  p.combined_far_only = false;
  c = commandFor({0.0, 0.1, 0.6});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown | motor::kForward);
}

TEST(DevicePolicy, BackwardWithinReachIsSpokenUntilTheUserKnowsItIsNear) {
  DevicePolicyOptions p;
  p.backward_near_spoken = true;
  DeviceCommand c = commandFor({0.0, 0.1, -0.5});
  ASSERT_EQ(c.guidance.kind, CommandKind::backward);
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_FALSE(c.has_haptic) << "no backward motor for a user who thinks the bowl is far";
  EXPECT_EQ(c.text, "move backward, 0.5 metres");
  EXPECT_EQ(ContinuousUser::spokenDistance(c.text).value_or(-1.0), 0.5);
  // Once a distance within reach was said, the motor pulls the hand back.
  c = commandFor({0.0, 0.1, -0.5});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, true));
  EXPECT_TRUE(c.has_haptic);
  EXPECT_EQ(c.haptic.motors, motor::kBackward);
  // Beyond reach: the ordinary backward.
  c = commandFor({0.0, 0.1, -1.5});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_EQ(c.haptic.motors, motor::kBackward);
}

TEST(DevicePolicy, NearSpokenFirstSaysTheDistanceBeforeAnyVibrationWithinReach) {
  DevicePolicyOptions p;
  p.proportional = p.say_distance = p.hold = true;
  p.near_spoken_first = true;
  // Within reach, no near distance said yet: the motors stop and the distance is said.
  for (const auto& [p_h, text] : {std::pair{Eigen::Vector3d(0.0, 0.5, 0.35), "move down, 0.6 metres"},
                                  std::pair{Eigen::Vector3d(0.0, 0.0, 0.5), "forward, 0.5 metres"},
                                  std::pair{Eigen::Vector3d(0.0, 0.1, -0.5), "move backward, 0.5 metres"}}) {
    DeviceCommand c = commandFor(p_h);
    ASSERT_TRUE(c.has_haptic);
    ASSERT_NE(c.haptic.motors, 0);
    EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
    EXPECT_EQ(c.text, text);
    EXPECT_TRUE(c.has_haptic) << "a stop frame";
    EXPECT_EQ(c.haptic.motors, 0);
    EXPECT_EQ(c.haptic.duration_ms, 0);
    EXPECT_LE(ContinuousUser::spokenDistance(c.text).value_or(9.0), p.near_m);
  }
  // Once said, the vibration.
  DeviceCommand c = commandFor({0.0, 0.5, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, true));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_EQ(c.haptic.duration_ms, p.hold_max_ms);
  // While that sentence is being said nothing guided goes out; a pause still does.
  PolicyContext saying;
  saying.said_near = true;
  saying.saying_near = true;
  c = commandFor({0.0, 0.5, 0.35});
  EXPECT_FALSE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), saying, "bowl", &c));
  DeviceCommand pause;
  pause.paused = true;
  pause.text = "tracking lost, scan slowly";
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), saying, "bowl", &pause));
  // Beyond reach, and with the flag off: the vibration.
  c = commandFor({0.0, 0.3, 2.0});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  p.near_spoken_first = false;
  c = commandFor({0.0, 0.5, 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), false, "bowl", &c, false));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
}

/// The hand frame's rotation of a device looking along world +x (gravity along −z), pitched by
/// `pitch_deg` (up positive): camera x to the right, y down, z the view axis.
Eigen::Matrix3d levelHandLookingAlongX(double pitch_deg) {
  const double a = pitch_deg * M_PI / 180.0;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);
  R.col(1) = Eigen::Vector3d(std::sin(a), 0.0, -std::cos(a));
  R.col(2) = Eigen::Vector3d(std::cos(a), 0.0, std::sin(a));
  return R;
}

TEST(DevicePolicy, SteerByHeadingFarAwayTurnsAndWalksByTheBearingAlone) {
  DevicePolicyOptions p;
  p.proportional = p.combined = p.say_distance = p.walk_horizontal = p.hold = p.no_walk_while_walking = true;
  p.steer_by_heading = true;
  const Eigen::Matrix3d level = levelHandLookingAlongX(0.0);
  // 4 m ahead and 0.5 m below: the paper's guidance says "down"; here the forward motor for the
  // walk to heading_beyond_m at 0.7 m/s, also while the user walks (it keeps the walk going),
  // and no distance.
  DeviceCommand c = commandFor({0.0, 0.5, 4.0});
  ASSERT_EQ(c.guidance.kind, CommandKind::lateral);
  ASSERT_EQ(c.guidance.direction, Direction::down);
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::forward);
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * (std::hypot(0.5, 4.0) - p.heading_beyond_m) / 0.7, 0.5);
  EXPECT_EQ(c.text, "walk forward");
  c = commandFor({0.0, 0.5, 4.0});
  EXPECT_TRUE(applyDevicePolicy(p, level, true, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  // 0.35 m short of heading_beyond_m: the pattern lasts that walk at 0.7 m/s.
  c = commandFor({0.0, 0.0, p.heading_beyond_m + 0.35});
  EXPECT_TRUE(applyDevicePolicy(p, level, true, "bowl", &c));
  EXPECT_EQ(c.haptic.duration_ms, 500);
  // The device pitched down 30 deg, the target level 3 m ahead: "up" for the paper, a walk here.
  const double s30 = std::sin(M_PI / 6.0), c30 = std::cos(M_PI / 6.0);
  c = commandFor({0.0, -3.0 * s30, 3.0 * c30});
  ASSERT_EQ(c.guidance.direction, Direction::up);
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(-30.0), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  EXPECT_EQ(c.text, "walk forward");
  // Behind and to the left (146.3 deg): turn left for the angle at 60 deg/s, not "backward".
  c = commandFor({-2.0, 0.5, -3.0});
  ASSERT_EQ(c.guidance.kind, CommandKind::backward);
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_EQ(c.haptic.motors, motor::kLeft);
  EXPECT_EQ(c.haptic.duration_ms, 2438);
  EXPECT_EQ(c.text, "move left, 3.6 metres");
  // 15 deg to the right: turn while walking.
  c = commandFor({std::tan(M_PI / 12.0) * 3.0, 0.5, 3.0});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kRight | motor::kForward);
  EXPECT_EQ(c.haptic.duration_ms, 250);
  EXPECT_EQ(c.text, "move right, walk forward");
  // Within heading_beyond_m, or with the flag off: the paper's direction.
  c = commandFor({0.0, 0.5, 1.2});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  p.steer_by_heading = false;
  c = commandFor({-2.0, 0.5, -3.0});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kBackward);
}

/// A guided command for a target at world offset `d_w` from a hand with rotation R_w_h.
DeviceCommand commandForWorld(const Eigen::Matrix3d& R_w_h, const Eigen::Vector3d& d_w) {
  return commandFor(R_w_h.transpose() * d_w);
}

TEST(FlowDialogue, TurnsThenSaysOneWalkTimedToTheTurnsEndThenTiltsAndTurnsOnlyBeyondTheDeadZone) {
  DevicePolicyOptions p;
  p.flow = p.hold = true;
  FlowDialogue f(p);
  PolicyContext ctx;
  const Eigen::Matrix3d level = levelHandLookingAlongX(0.0);
  const double a = 120.0 * M_PI / 180.0;
  // 6 m away, 120 deg to the left, 0.5 m below: a turn of 120 deg at 60 deg/s, vibration only.
  DeviceCommand c = commandForWorld(level, {6.0 * std::cos(a), 6.0 * std::sin(a), -0.5});
  ASSERT_TRUE(f.update(0.0, level, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kLeft);
  EXPECT_EQ(c.haptic.duration_ms, 2000);
  EXPECT_TRUE(c.text.empty());
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::orient);
  // The walk is said so that it is understood (1.125 s of speech and a reaction time) half a
  // second before the turn is done (its pattern, a reaction time and the settling).
  const double walk_at = 2.0 + 0.4 + 0.3 - 0.3 - 0.5 - 0.4 - 1.125;
  EXPECT_NEAR(f.busyUntil(), walk_at, 1e-9);
  c = commandForWorld(level, {6.0 * std::cos(a), 6.0 * std::sin(a), -0.5});
  EXPECT_FALSE(f.update(0.2, level, ctx, "bowl", &c));
  // Mid-turn (still 60 deg off): the walk anyway, 6 m less the 0.45 m where it is to end, plus
  // the 0.35 m the user stops short; no motor, which would cut the turn short.
  const double b = 60.0 * M_PI / 180.0;
  c = commandForWorld(level, {6.0 * std::cos(b), 6.0 * std::sin(b), -0.5});
  ASSERT_TRUE(f.update(0.4, level, ctx, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 5.9 metres");
  EXPECT_FALSE(c.has_haptic);
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::walk);
  const double starts = 0.4 + 1.125 + 0.4;
  EXPECT_NEAR(f.walkEndsAt(), starts + 5.55 / 0.7 + 0.7, 1e-9);
  // Walking, 3 deg off: no turn; a tilt to the target's elevation from where the walk ends.
  ctx.walking = true;
  c = commandForWorld(level, {3.0, 3.0 * std::tan(3.0 * M_PI / 180.0), -0.5});
  ASSERT_TRUE(f.update(3.0, level, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  const double tilt = std::atan2(0.5, 0.45) * 180.0 / M_PI;
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * tilt / 30.0, 0.5);
  EXPECT_TRUE(c.text.empty());
  const Eigen::Matrix3d tilted = levelHandLookingAlongX(-tilt);
  c = commandForWorld(tilted, {2.0, 2.0 * std::tan(10.0 * M_PI / 180.0), -0.5});
  EXPECT_FALSE(f.update(f.busyUntil() - 0.05, tilted, ctx, "bowl", &c));
  // 10 deg to the left: beyond the 6 deg of the walk, a turn of 10 deg at 60 deg/s.
  ASSERT_TRUE(f.update(f.busyUntil(), tilted, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kLeft);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * 10.0 / 60.0, 0.5);
  // 4 deg off 1.1 m away, the tilt right, too early for the reach: nothing while the walk goes on.
  const double quiet = f.busyUntil() + 0.01;
  ASSERT_LT(quiet + 1.125 + 0.4, f.walkEndsAt());
  c = commandForWorld(tilted, {1.1, 1.1 * std::tan(4.0 * M_PI / 180.0), -0.5});
  EXPECT_FALSE(f.update(quiet, tilted, ctx, "bowl", &c));
  // The reach, once its sentence (1.125 s) and a reaction time end no earlier than the walk: the
  // distance from where the walk ends (0.45 m across, 0.5 m below) times 1.1, at most 0.7 m;
  // spoken only (a forward motor would be read as "walk").
  c = commandForWorld(tilted, {1.1, 1.1 * std::tan(4.0 * M_PI / 180.0), -0.5});
  ASSERT_TRUE(f.update(f.walkEndsAt() - 1.5, tilted, ctx, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 0.7 metres");
  EXPECT_FALSE(c.has_haptic);
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::near);
}

TEST(FlowDialogue, AfterTheWalkItAimsThenReachesAndWithinReachShiftsThePreciseWay) {
  DevicePolicyOptions p;
  p.flow = p.hold = true;
  p.flow_reach_on_walk = false;
  FlowDialogue f(p);
  PolicyContext ctx;
  const Eigen::Matrix3d level = levelHandLookingAlongX(0.0);
  // A target 0.6 m away horizontally (0.15 m beyond where a walk would end, too short for a
  // walk), 20 deg to the right, 0.4 m below: turn (beyond 12 deg), then tilt, then the reach.
  const double r = 20.0 * M_PI / 180.0;
  DeviceCommand c = commandForWorld(level, {0.6 * std::cos(r), -0.6 * std::sin(r), -0.4});
  ASSERT_TRUE(f.update(0.0, level, ctx, "bowl", &c));
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::aim);
  EXPECT_EQ(c.haptic.motors, motor::kRight);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * 20.0 / 60.0, 0.5);
  EXPECT_NEAR(f.busyUntil(), 1e-3 * c.haptic.duration_ms + 0.4 + 0.3, 1e-9);
  const double el = std::atan2(0.4, 0.6) * 180.0 / M_PI;  // 33.7 deg below
  c = commandForWorld(level, {0.6, 0.0, -0.4});
  ASSERT_TRUE(f.update(1.5, level, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * el / 30.0, 0.5);
  // Aimed within 12 deg: one spoken reach of the distance (0.72 m) times 1.1, at most 0.7 m.
  const Eigen::Matrix3d aimed = levelHandLookingAlongX(-el + 5.0);
  c = commandForWorld(aimed, {0.6, 0.0, -0.4});
  ASSERT_TRUE(f.update(4.0, aimed, ctx, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 0.7 metres");
  EXPECT_FALSE(c.has_haptic);
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::near);
  // Until the sentence is understood and has settled, and then while the hand moves, nothing.
  const double done = 4.0 + 1.125 + 0.4 + 0.3;
  EXPECT_NEAR(f.busyUntil(), done, 1e-9);
  c = commandFor({0.1, 0.0, 0.3});
  EXPECT_FALSE(f.update(done - 0.05, aimed, ctx, "bowl", &c));
  ctx.still = false;
  c = commandFor({0.1, 0.0, 0.3});
  EXPECT_FALSE(f.update(done + 0.1, aimed, ctx, "bowl", &c));
  ctx.still = true;
  // 0.1 m to the right and 0.3 m ahead: the right motor for the shift at 0.1 m/s, and the
  // short reach said with it (understood after the shift).
  c = commandFor({0.1, 0.0, 0.3});
  ASSERT_TRUE(f.update(done + 0.2, aimed, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kRight);
  EXPECT_EQ(c.haptic.duration_ms, 1000);
  EXPECT_EQ(c.text, "forward, 0.3 metres");
  // Up and right 0.1 m each, 2 cm ahead: the diagonal alone, vibration only, for the offset
  // along it (0.141 m at 0.1 m/s).
  c = commandFor({0.1, -0.1, 0.02});
  ASSERT_TRUE(f.update(f.busyUntil() + 0.01, aimed, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kUp | motor::kRight);
  EXPECT_EQ(c.haptic.duration_ms, 1414);
  EXPECT_TRUE(c.text.empty());
  // 12 cm past it, on the axis: the backward motor (the user pulls the hand back).
  c = commandFor({0.0, 0.0, -0.12});
  ASSERT_TRUE(f.update(f.busyUntil() + 0.01, aimed, ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kBackward);
  // Walked away from it (1.5 m): a new walk.
  c = commandFor({0.0, 0.0, 1.5});
  ASSERT_TRUE(f.update(f.busyUntil() + 3.1, level, ctx, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 1.4 metres");
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::walk);
}

TEST(FlowDialogue, AReachPitchedDownEndsNoLowerThanJustUnderTheTarget) {
  DevicePolicyOptions p;
  p.flow = p.hold = true;
  FlowDialogue f(p);
  PolicyContext ctx;
  // 0.6 m away, 40 deg below the level, the device pitched down 50 deg (within the 12 deg of the
  // aim): 0.6 m times 1.1 would be said as 0.7 m and take the hand 0.54 m down, 0.15 m under
  // the target's centre; the reach stops 3 cm under it: (0.386 + 0.03) m / sin 50 deg = 0.54 m.
  const double el = 40.0 * M_PI / 180.0;
  const Eigen::Matrix3d pitched = levelHandLookingAlongX(-50.0);
  DeviceCommand c = commandForWorld(pitched, {0.6 * std::cos(el), 0.0, -0.6 * std::sin(el)});
  ASSERT_TRUE(f.update(0.0, pitched, ctx, "bowl", &c));
  EXPECT_EQ(f.stage(), FlowDialogue::Stage::near);
  EXPECT_EQ(c.text, "forward, 0.5 metres");
  p.flow_reach_below_m = 1.0;  // no floor in reach
  FlowDialogue g(p);
  c = commandForWorld(pitched, {0.6 * std::cos(el), 0.0, -0.6 * std::sin(el)});
  ASSERT_TRUE(g.update(0.0, pitched, ctx, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 0.7 metres");
}

TEST(PerceptionOracle, TheFlowPresetReachesTheBowlWithPerfectPerception) {
  ClosedLoopOptions o;
  applyPolicyPreset("flow", &o);
  o.oracle = PerceptionOracle::all;
  std::vector<ClosedLoopCommand> commands;
  const ClosedLoopResult r = runClosedLoopTrial(o, 200, "", &commands);
  EXPECT_TRUE(r.success);
  EXPECT_LT(r.time_s, 20.0);
  // One walk is said, and no command repeats a sentence with "move" in it.
  int walks = 0;
  for (const auto& c : commands) {
    if (c.t_s < 0.0) continue;
    const auto d = ContinuousUser::spokenDistance(c.text);
    if (d && *d > o.policy.near_m) ++walks;
    EXPECT_EQ(c.text.find("move "), std::string::npos) << c.text;
  }
  EXPECT_EQ(walks, 1);
}

TEST(DevicePolicy, PreTiltTiltsWhileWalkingOnceTheWalkIsNoLongerThanTheTilt) {
  DevicePolicyOptions p;
  p.proportional = p.combined = p.say_distance = p.walk_horizontal = p.hold = p.no_walk_while_walking = true;
  p.steer_by_heading = p.pre_tilt = true;
  // 1.9 m ahead and 0.6 m below a level device: 0.70 s of walk to 1.5 m, and from there the bowl
  // is 23.6 deg below the horizon (0.786 s of tilt at 30 deg/s): walk and tilt down together,
  // for as long as the tilt takes.
  const double end_deg = std::atan2(0.6, std::sqrt(1.5 * 1.5 - 0.36)) * 180.0 / M_PI;
  DeviceCommand c = commandFor({0.0, 0.6, 1.9});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), false, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::forward);
  EXPECT_EQ(c.haptic.motors, motor::kForward | motor::kDown);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * end_deg / p.proportional_tilt_deg_per_s, 0.5);
  EXPECT_EQ(c.text, "walk forward");
  // Farther, the walk is longer than the tilt: the forward motor alone.
  c = commandFor({0.0, 0.6, 3.0});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  // Tilted already (within aim_axes_dead_deg of it), or up where the bowl is above: the same
  // rule with the other motor.
  const auto seenFrom = [](const Eigen::Matrix3d& R_w_h, const Eigen::Vector3d& target_w) {
    return commandFor(R_w_h.transpose() * target_w);
  };
  const Eigen::Matrix3d tilted = levelHandLookingAlongX(-end_deg + 5.0);
  c = seenFrom(tilted, {1.9, 0.0, -0.6});
  EXPECT_TRUE(applyDevicePolicy(p, tilted, false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  const Eigen::Matrix3d down20 = levelHandLookingAlongX(-20.0);
  c = seenFrom(down20, {1.9, 0.0, 0.0});
  EXPECT_TRUE(applyDevicePolicy(p, down20, false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward | motor::kUp);
  EXPECT_NEAR(c.haptic.duration_ms, 1000.0 * 20.0 / p.proportional_tilt_deg_per_s, 0.5);
  // Off: the walk alone.
  p.pre_tilt = false;
  c = commandFor({0.0, 0.6, 1.9});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward);
}

TEST(DevicePolicy, WalkSpokenSaysTheWalksLengthWhenAWalkStarts) {
  DevicePolicyOptions p;
  p.proportional = p.combined = p.say_distance = p.walk_horizontal = p.hold = p.no_walk_while_walking = true;
  p.steer_by_heading = p.walk_spoken = true;
  // 4.3 m straight ahead, standing: walk 2.8 m to the aiming distance, said.
  DeviceCommand c = commandFor({0.0, 0.0, 4.3});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  EXPECT_EQ(c.text, "walk forward, 2.8 metres");
  // Already walking: the forward motor, no new distance.
  c = commandFor({0.0, 0.0, 4.3});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), true, "bowl", &c));
  EXPECT_EQ(c.text, "walk forward");
  // A walk shorter than walk_spoken_min_m would be heard as a reach: not said.
  c = commandFor({0.0, 0.0, 2.3});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), false, "bowl", &c));
  EXPECT_EQ(c.text, "walk forward");
  // Off: never said.
  p.walk_spoken = false;
  c = commandFor({0.0, 0.0, 4.3});
  EXPECT_TRUE(applyDevicePolicy(p, levelHandLookingAlongX(0.0), false, "bowl", &c));
  EXPECT_EQ(c.text, "walk forward");
}

TEST(DevicePolicy, AimByAxesTurnsThenTiltsThenGoesAlongTheAxis) {
  DevicePolicyOptions p;
  p.proportional = p.say_distance = p.walk_horizontal = p.hold = p.no_walk_while_walking = true;
  p.aim_by_axes = true;
  p.aim_max_pitch_deg = 55.0;
  const auto command = [](const Eigen::Matrix3d& R_w_h, const Eigen::Vector3d& d_w) {
    return commandFor(R_w_h.transpose() * d_w);
  };
  const Eigen::Matrix3d level = levelHandLookingAlongX(0.0);
  const double c30 = std::cos(M_PI / 6.0), s30 = std::sin(M_PI / 6.0);
  // 0.4 m away horizontally, 30 deg to the left, 0.4 m below: turn first, no distance said.
  DeviceCommand c = command(level, {0.4 * c30, 0.4 * s30, -0.4});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.text, "move left");
  EXPECT_EQ(c.haptic.motors, motor::kLeft);
  EXPECT_EQ(c.haptic.duration_ms, 500);
  // Heading right, 45 deg below the axis: tilt for 45 deg at 30 deg/s.
  c = command(level, {0.4, 0.0, -0.4});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.text, "move down");
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_EQ(c.haptic.duration_ms, 1500);
  // Just beyond reach (0.73 m): the distance said is beyond it too, rounded up, so that the user
  // aims rather than shifts the hand ("0.7 metres" would be within the 0.7 m reach).
  c = command(level, {0.73 * c30, 0.73 * s30, 0.0});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.text, "move left, 0.8 metres");
  c = command(level, {1.23 * c30, 1.23 * s30, 0.0});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.text, "move left, 1.2 metres") << "rounded to the nearest further away";
  // Aimed: the reach along the axis, with its distance.
  const Eigen::Matrix3d down45 = levelHandLookingAlongX(-45.0);
  c = command(down45, {0.4, 0.0, -0.4});
  EXPECT_TRUE(applyDevicePolicy(p, down45, false, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 0.6 metres");
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  // Beyond reach and aimed: a reach of the arm's length along the axis.
  const Eigen::Matrix3d down22 = levelHandLookingAlongX(-std::atan2(0.4, 1.0) * 180.0 / M_PI);
  c = command(down22, {1.0, 0.0, -0.4});
  EXPECT_TRUE(applyDevicePolicy(p, down22, false, "bowl", &c));
  EXPECT_EQ(c.text, "forward, 0.7 metres");
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  // While the reach asked for is under way nothing guided goes out; a pause still does.
  PolicyContext reaching;
  reaching.reaching = true;
  c = command(down45, {0.4, 0.0, -0.4});
  EXPECT_FALSE(applyDevicePolicy(p, down45, reaching, "bowl", &c));
  DeviceCommand pause;
  pause.paused = true;
  pause.text = "tracking lost, scan slowly";
  EXPECT_TRUE(applyDevicePolicy(p, down45, reaching, "bowl", &pause));
  // Once a distance within reach was said, or with the target nearly straight below: the other
  // options (none here: the paper's command, a shift down).
  c = command(level, {0.4, 0.0, -0.4});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c, true));
  EXPECT_EQ(c.haptic.motors, motor::kDown);
  EXPECT_EQ(c.text, "move down, 0.6 metres");
  c = command(level, {0.1, 0.0, -0.5});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.text, "move down, 0.5 metres");
  // Off: the paper's command.
  p.aim_by_axes = false;
  c = command(level, {0.4 * c30, 0.4 * s30, -0.4});
  EXPECT_TRUE(applyDevicePolicy(p, level, false, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kDown | motor::kLeft);
}

TEST(DevicePolicy, TrackingLostNextToTheTargetPullsTheHandBack) {
  DevicePolicyOptions p;
  p.lost_pull_back = true;
  DeviceCommand pause;
  pause.paused = true;
  pause.text = "tracking lost, scan slowly";
  pause.has_haptic = true;
  pause.haptic = HapticCommand{0, 0};
  PolicyContext ctx;
  ctx.said_near = true;
  ctx.last_range_m = 0.12;
  DeviceCommand c = pause;
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, motor::kBackward);
  EXPECT_EQ(c.haptic.duration_ms, p.pattern_ms);
  EXPECT_NE(c.text.find("tracking lost"), std::string::npos);
  // Farther than lost_back_within_m, or the user does not know the bowl is near: the stop.
  for (const auto& [said_near, range] : {std::pair{true, 0.5}, std::pair{false, 0.12}, std::pair{true, -1.0}}) {
    ctx.said_near = said_near;
    ctx.last_range_m = range;
    c = pause;
    EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
    EXPECT_EQ(c.haptic.motors, 0);
    EXPECT_EQ(c.haptic.duration_ms, 0);
    EXPECT_EQ(c.text, pause.text);
  }
  // Off: always the stop.
  ctx.said_near = true;
  ctx.last_range_m = 0.12;
  c = pause;
  EXPECT_TRUE(applyDevicePolicy(DevicePolicyOptions(), Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.haptic.motors, 0);
}

TEST(DevicePolicy, ReachedOnlyWithinTheRadiusLessTheMemorysSigma) {
  DevicePolicyOptions p;
  p.reached_margin = true;
  PolicyContext ctx;
  ctx.reached_distance_m = 0.10;
  DeviceCommand c = commandFor({0.0, 0.02, 0.07});  // 7.3 cm ahead
  ASSERT_EQ(c.guidance.kind, CommandKind::reached);
  c.guidance.target_sigma_m = 0.05;  // allowed: 5 cm
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::forward);
  EXPECT_EQ(c.text, "forward, 0.1 metres");
  EXPECT_EQ(c.haptic.motors, motor::kForward);
  // Mostly to the side: a shift.
  c = commandFor({-0.06, 0.0, 0.03});
  c.guidance.target_sigma_m = 0.05;
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::lateral);
  EXPECT_EQ(c.haptic.motors, motor::kLeft);
  // A small sigma allows it; the margin never goes below reached_min_m.
  c = commandFor({0.0, 0.02, 0.07});
  c.guidance.target_sigma_m = 0.02;
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::reached);
  c = commandFor({0.0, 0.0, 0.035});
  c.guidance.target_sigma_m = 0.5;
  EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::reached);
  // Off: the guidance's radius.
  c = commandFor({0.0, 0.02, 0.07});
  c.guidance.target_sigma_m = 0.05;
  EXPECT_TRUE(applyDevicePolicy(DevicePolicyOptions(), Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
  EXPECT_EQ(c.guidance.kind, CommandKind::reached);
  // After reached_after_commands guided commands in a row within the radius: "reached".
  p.reached_after_commands = 3;
  for (int n : {2, 3}) {
    ctx.commands_within_radius = n;
    c = commandFor({0.0, 0.02, 0.07});
    c.guidance.target_sigma_m = 0.05;
    EXPECT_TRUE(applyDevicePolicy(p, Eigen::Matrix3d::Identity(), ctx, "bowl", &c));
    EXPECT_EQ(c.guidance.kind, n == 3 ? CommandKind::reached : CommandKind::forward) << n;
  }
}

TEST(SearchPhaseClock, SplitsTheSearchAtTheMilestonesAndCountsTheStillHand) {
  SearchPhaseClock::Options o;
  SearchPhaseClock c(o);
  // 2 s turning on the spot (the hand moves, the body does not), of which 0.5 s still.
  c.update(0.0, 0.0, 4.0, 0.0, 0.0);
  c.update(0.5, 0.0, 4.0, 0.0, 0.0);
  c.update(2.0, 0.30, 4.0, 0.0, 40.0);  // the body has walked 0.3 m: orient ends
  EXPECT_EQ(c.phase(), SearchPhase::walk);
  c.update(6.0, 3.0, 0.65, 0.7, 0.0);  // within arm's reach
  EXPECT_EQ(c.phase(), SearchPhase::near);
  c.update(7.0, 3.0, 0.65, 0.0, 0.0);  // 1 s still (a sentence being said)
  c.update(9.0, 3.0, 0.40, 0.1, 0.0);
  c.update(10.0, 3.0, 0.28, 0.1, 0.0);
  EXPECT_EQ(c.phase(), SearchPhase::final);
  c.update(11.0, 3.0, 0.50, 0.1, 0.0);  // back out: a phase never returns
  EXPECT_EQ(c.phase(), SearchPhase::final);
  c.update(12.0, 3.0, 0.09, 0.02, 1.0);
  const double* s = c.seconds();
  const double* idle = c.idleSeconds();
  EXPECT_DOUBLE_EQ(s[0], 2.0);
  EXPECT_DOUBLE_EQ(s[1], 4.0);
  EXPECT_DOUBLE_EQ(s[2], 4.0);
  EXPECT_DOUBLE_EQ(s[3], 2.0);
  EXPECT_DOUBLE_EQ(s[0] + s[1] + s[2] + s[3], 12.0);
  EXPECT_DOUBLE_EQ(idle[0], 0.5);
  EXPECT_DOUBLE_EQ(idle[1], 0.0);
  EXPECT_DOUBLE_EQ(idle[2], 1.0);
  EXPECT_DOUBLE_EQ(idle[3], 1.0);
  // A start within reach skips orient and walk.
  SearchPhaseClock d(o);
  d.update(0.0, 0.0, 0.5, 0.0, 0.0);
  EXPECT_EQ(d.phase(), SearchPhase::near);
  EXPECT_THROW(d.update(-1.0, 0.0, 0.5, 0.0, 0.0), rgbdvio::ConfigError);
  o.near_final_m = 0.8;
  EXPECT_THROW(SearchPhaseClock{o}, rgbdvio::ConfigError);
  EXPECT_STREQ(toString(SearchPhase::near), "near");
}

TEST(ClosedLoopOptions, ValidateRejectsBadFields) {
  ClosedLoopOptions o;
  o.detect_every = 0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.period_s = 0.0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.hold_max_ms = 20000;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.hold_settle_s = -0.1;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.walking_speed_m_s = 0.0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.guidance.confirm_window = -2;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.aim_max_pitch_deg = 0.0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.lost_back_step_m = 0.0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.reached_min_m = -0.01;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  o = ClosedLoopOptions();
  o.policy.heading_dead_deg = 90.0;
  EXPECT_THROW(o.validate(), rgbdvio::ConfigError);
  EXPECT_NO_THROW(ClosedLoopOptions().validate());
  EXPECT_TRUE(ClosedLoopOptions().glazed_bowl);
}

}  // namespace
}  // namespace wroma
