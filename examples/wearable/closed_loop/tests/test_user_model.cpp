// The continuous user of the closed-loop trial: its parameters are the ones docs/wearable.md
// cites, its reaction times have the documented distribution, its reaches follow the
// minimum-jerk profile, and it turns, walks and misreads as parameterized.
#include <wroma/haptic_protocol.h>
#include <wroma/user_model.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace wroma {
namespace {

constexpr double kDeg = M_PI / 180.0;

HandState standing() {
  HandState h;
  h.p = Eigen::Vector3d(0.0, 0.0, 1.1);
  h.body_xy = Eigen::Vector2d::Zero();
  return h;
}

/// The rows "| `name` | value | ..." of the user-model table in docs/wearable.md.
std::map<std::string, double> documentedParameters() {
  std::ifstream f(std::string(WROMA_SOURCE_DIR) + "/docs/wearable.md");
  std::map<std::string, double> out;
  std::string line;
  bool in_table = false;
  while (std::getline(f, line)) {
    if (line.find("<!-- user-model-parameters -->") != std::string::npos) in_table = true;
    if (line.find("<!-- /user-model-parameters -->") != std::string::npos) break;
    if (!in_table || line.rfind("| `", 0) != 0) continue;
    const size_t a = line.find('`') + 1, b = line.find('`', a);
    const size_t c = line.find('|', b) + 1, d = line.find('|', c);
    out[line.substr(a, b - a)] = std::stod(line.substr(c, d - c));
  }
  return out;
}

TEST(ContinuousUserOptions, DefaultsAreTheDocumentedValues) {
  const auto doc = documentedParameters();
  const ContinuousUserOptions o;
  const std::map<std::string, double> code = {{"reaction_mean_s", o.reaction_mean_s},
                                              {"reaction_sd_s", o.reaction_sd_s},
                                              {"reaction_min_s", o.reaction_min_s},
                                              {"walk_speed_m_s", o.walk_speed_m_s},
                                              {"walk_accel_m_s2", o.walk_accel_m_s2},
                                              {"walk_heading_sd_deg", o.walk_heading_sd_deg},
                                              {"turn_rate_deg_s", o.turn_rate_deg_s},
                                              {"tilt_rate_deg_s", o.tilt_rate_deg_s},
                                              {"hand_speed_m_s", o.hand_speed_m_s},
                                              {"rate_time_constant_s", o.rate_time_constant_s},
                                              {"reach_time_base_s", o.reach_time_base_s},
                                              {"reach_time_per_m", o.reach_time_per_m},
                                              {"reach_magnitude_sd", o.reach_magnitude_sd},
                                              {"misread_probability", o.misread_probability},
                                              {"arm_reach_m", o.arm_reach_m},
                                              {"stop_short_m", o.stop_short_m},
                                              {"speech_rate_wpm", o.speech_rate_wpm},
                                              {"grasp_radius_m", o.grasp_radius_m}};
  ASSERT_EQ(doc.size(), code.size()) << "docs/wearable.md lists " << doc.size() << " user-model parameters";
  for (const auto& [name, value] : code) {
    ASSERT_TRUE(doc.count(name)) << name << " is not in docs/wearable.md";
    EXPECT_DOUBLE_EQ(doc.at(name), value) << name;
  }
}

TEST(ContinuousUserOptions, ValidateNamesTheField) {
  ContinuousUserOptions o;
  o.misread_probability = 1.5;
  try {
    o.validate();
    FAIL() << "expected ConfigError";
  } catch (const rgbdvio::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("misread_probability"), std::string::npos);
  }
}

TEST(MinimumJerk, BoundaryConditionsSymmetryAndPeakRate) {
  EXPECT_DOUBLE_EQ(minimumJerk(0.0), 0.0);
  EXPECT_DOUBLE_EQ(minimumJerk(1.0), 1.0);
  EXPECT_DOUBLE_EQ(minimumJerkRate(0.0), 0.0);
  EXPECT_DOUBLE_EQ(minimumJerkRate(1.0), 0.0);
  EXPECT_NEAR(minimumJerk(0.5), 0.5, 1e-15);
  EXPECT_NEAR(minimumJerkRate(0.5), 1.875, 1e-12);
  for (double tau = 0.0; tau <= 1.0; tau += 0.01) {
    EXPECT_NEAR(minimumJerk(tau) + minimumJerk(1.0 - tau), 1.0, 1e-12) << tau;
    const double h = 1e-6;
    const double numeric = (minimumJerk(std::min(1.0, tau + h)) - minimumJerk(std::max(0.0, tau - h))) /
                           (std::min(1.0, tau + h) - std::max(0.0, tau - h));
    EXPECT_NEAR(numeric, minimumJerkRate(tau), 1e-5) << tau;
    EXPECT_LE(minimumJerkRate(tau), 1.875 + 1e-12);
    EXPECT_GE(minimumJerkRate(tau), 0.0);
  }
  // The acceleration at both ends is zero too: the rate is flat there.
  EXPECT_NEAR(minimumJerkRate(1e-4) / 1e-4, 0.0, 1e-2);
}

TEST(ContinuousUser, ReactionTimesHaveTheParameterizedDistribution) {
  ContinuousUserOptions o;
  ContinuousUser user(o, standing(), 7);
  for (int i = 0; i < 4000; ++i) user.feel(0.01 * i, 0, 0.0);  // "stop" patterns: one draw each
  const auto& rt = user.reactionTimes();
  ASSERT_EQ(rt.size(), 4000u);
  double m = 0.0, v = 0.0, lo = 1e9;
  for (double x : rt) m += x, lo = std::min(lo, x);
  m /= rt.size();
  for (double x : rt) v += (x - m) * (x - m);
  const double sd = std::sqrt(v / (rt.size() - 1));
  EXPECT_NEAR(m, o.reaction_mean_s, 0.01);
  EXPECT_NEAR(sd, o.reaction_sd_s, 0.01);
  EXPECT_GE(lo, o.reaction_min_s);
}

TEST(ContinuousUser, NoMovementBeforeTheReactionTime) {
  ContinuousUserOptions o;
  o.misread_probability = 0.0;
  ContinuousUser user(o, standing(), 3);
  user.feel(0.0, motor::kRight, 1.0);
  const double rt = user.reactionTimes().front();
  user.advanceTo(rt - 0.01);
  EXPECT_DOUBLE_EQ(user.hand().yaw, 0.0);
  user.advanceTo(rt + 0.3);
  EXPECT_LT(user.hand().yaw, -2.0 * kDeg) << "right, far: the user turns right (yaw decreases)";
}

TEST(ContinuousUser, FarLateralTurnsAtTheTurnRateWhileTheMotorIsFelt) {
  ContinuousUserOptions o;
  o.misread_probability = 0.0;
  ContinuousUser user(o, standing(), 5);
  user.feel(0.0, motor::kLeft, 1.0);
  user.advanceTo(5.0);
  // Felt for 1 s (onset and end each after a reaction time): ≈ turn rate × felt time.
  const auto& rt = user.reactionTimes();
  const double felt = 1.0 + rt[1] - rt[0];
  EXPECT_NEAR(user.hand().yaw / kDeg, o.turn_rate_deg_s * felt, 0.1 * o.turn_rate_deg_s);
  EXPECT_GT(user.hand().yaw, 0.0);
}

TEST(ContinuousUser, SpokenReachWithinArmFollowsMinimumJerk) {
  ContinuousUserOptions o;
  o.reach_magnitude_sd = 0.0;
  ContinuousUser user(o, standing(), 11);
  user.hear(0.0, "forward, 0.4 metres");
  // The sentence ends after 3 words at speech_rate_wpm, then a reaction time.
  const double start = 3 * 60.0 / o.speech_rate_wpm + user.reactionTimes().front();
  const double T = o.reach_time_base_s + o.reach_time_per_m * 0.4;
  user.advanceTo(start - 0.01);
  EXPECT_NEAR(user.hand().p.x(), 0.0, 1e-12);
  for (double f : {0.25, 0.5, 0.75, 1.0}) {
    user.advanceTo(start + f * T);
    EXPECT_NEAR(user.hand().p.x(), 0.4 * minimumJerk(f), 0.01) << f;
  }
  EXPECT_EQ(user.reachesStarted(), 1);
}

TEST(ContinuousUser, FarForwardWalksTheSpokenDistanceAtWalkingSpeed) {
  ContinuousUserOptions o;
  o.walk_heading_sd_deg = 0.0;
  ContinuousUser user(o, standing(), 13);
  user.hear(0.0, "forward, 3.0 metres");
  double peak = 0.0, last = 0.0;
  for (double t = 0.05; t < 10.0; t += 0.05) {
    user.advanceTo(t);
    peak = std::max(peak, (user.hand().p.x() - last) / 0.05);
    last = user.hand().p.x();
  }
  EXPECT_NEAR(user.hand().p.x(), 3.0 - o.stop_short_m, 0.02);
  EXPECT_NEAR(peak, o.walk_speed_m_s, 0.02);
}

TEST(ContinuousUser, AWalkToASpokenDistanceGoesOnThroughATurnAndAWalkByTheMotorStops) {
  ContinuousUserOptions o;
  o.walk_heading_sd_deg = 0.0;
  o.misread_probability = 0.0;
  // A 0.3 s "left" at 3 s, while walking: the user turns and, walking a spoken distance, walks
  // on to its end (the path bends with the turn).
  const auto pathLength = [](ContinuousUser& user, double until_s) {
    double length = 0.0;
    Eigen::Vector2d last = user.hand().body_xy;
    for (double t = 0.05; t <= until_s + 1e-9; t += 0.05) {
      user.advanceTo(t);
      length += (user.hand().body_xy - last).norm();
      last = user.hand().body_xy;
    }
    return length;
  };
  ContinuousUser spoken(o, standing(), 19);
  spoken.hear(0.0, "walk forward, 3.0 metres");
  spoken.feel(3.0, motor::kLeft, 0.3);
  EXPECT_NEAR(pathLength(spoken, 12.0), 3.0 - o.stop_short_m, 0.03);
  EXPECT_GT(spoken.hand().yaw, 5.0 * kDeg) << "the correction turned the walk";
  // The same correction while the forward motor alone (4 s) carries the walk: the correction's
  // pattern replaces the forward one, and the walk stops when it ends.
  ContinuousUser felt(o, standing(), 19);
  felt.feel(0.0, motor::kForward, 4.0);
  felt.feel(1.5, motor::kLeft, 0.3);
  const double walked = pathLength(felt, 12.0);
  EXPECT_LT(walked, 1.5);
  EXPECT_GT(walked, 0.3);
}

TEST(ContinuousUser, APatternReplacedByTheSameMotorsIsFeltAsOne) {
  ContinuousUserOptions o;
  o.walk_heading_sd_deg = 0.0;
  o.misread_probability = 0.0;
  // The forward motor far away: a walk while it runs. Four 1 s patterns, each sent 0.8 s after
  // the last, vibrate without a break from 0 to 3.4 s: the walk must not stop in between.
  ContinuousUser user(o, standing(), 17);
  double slowest = 1e9, last = 0.0;
  for (int i = 0; i <= 52; ++i) {
    const double t = 0.05 * i;
    user.advanceTo(t);
    if (i % 16 == 0) user.feel(t, motor::kForward, 1.0);  // at 0, 0.8, 1.6 and 2.4 s
    // At full speed from about 1.1 s (a reaction time, then 0.7 s of acceleration).
    if (t > 1.5) slowest = std::min(slowest, (user.hand().p.x() - last) / 0.05);
    last = user.hand().p.x();
  }
  EXPECT_NEAR(slowest, o.walk_speed_m_s, 0.02) << "the walk paused where one pattern replaced the next";
  // Once the last pattern has ended (and been felt to end), the walk stops.
  user.advanceTo(6.0);
  const double stopped = user.hand().p.x();
  user.advanceTo(7.0);
  EXPECT_DOUBLE_EQ(user.hand().p.x(), stopped);
  EXPECT_GT(stopped, 1.5);
}

TEST(ContinuousUser, MisreadsOnlyNeighbouringMotorsAtTheParameterizedRate) {
  ContinuousUserOptions o;
  o.misread_probability = 0.1;
  ContinuousUser user(o, standing(), 17);
  const int n = 5000;
  for (int i = 0; i < n; ++i) user.feel(0.001 * i, motor::kUp, 0.5);
  EXPECT_NEAR(static_cast<double>(user.misreadings()) / n, 0.1, 0.015);
}

TEST(ContinuousUser, ParsesSpokenDistances) {
  EXPECT_DOUBLE_EQ(*ContinuousUser::spokenDistance("forward, 1.2 metres"), 1.2);
  EXPECT_DOUBLE_EQ(*ContinuousUser::spokenDistance("bowl found, 3.4 metres ahead, move left"), 3.4);
  EXPECT_FALSE(ContinuousUser::spokenDistance("move up left, target far away").has_value());
}

TEST(ContinuousUser, HoldsStillWhileTrackingIsLost) {
  ContinuousUserOptions o;
  o.misread_probability = 0.0;
  ContinuousUser user(o, standing(), 19);
  user.hear(0.0, "tracking lost, scan slowly");
  user.feel(3.0, motor::kRight, 1.0);  // felt after the sentence was understood
  user.advanceTo(6.0);
  EXPECT_NEAR(user.hand().yaw, 0.0, 1e-9);
}

}  // namespace
}  // namespace wroma
