// The closed-loop trial: deterministic per seed, guidance helps, the pieces behave.
#include <wroma/trial.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

namespace wroma {
namespace {

TEST(Trial, SameSeedSameResult) {
  const TrialOptions o;
  for (bool guided : {true, false}) {
    const TrialResult a = runTrial(o, 17, guided);
    const TrialResult b = runTrial(o, 17, guided);
    EXPECT_EQ(a.success, b.success);
    EXPECT_DOUBLE_EQ(a.time_s, b.time_s);
    EXPECT_DOUBLE_EQ(a.final_distance_m, b.final_distance_m);
    EXPECT_EQ(a.commands, b.commands);
  }
  EXPECT_NE(runTrial(o, 17, true).final_distance_m, runTrial(o, 18, true).final_distance_m);
}

TEST(Trial, AFewGuidedTrialsReachTheObjectAndLogTheirCommands) {
  const TrialOptions o;
  std::vector<TrialEvent> events;
  const TrialResult r = runTrial(o, 3, true, &events);
  ASSERT_FALSE(events.empty());
  EXPECT_DOUBLE_EQ(events.front().t_s, 0.0);  // the first command comes at once
  // Commands come every 2 s, sooner only when the target is found again or tracking is lost.
  for (size_t i = 1; i < events.size(); ++i) EXPECT_LE(events[i].t_s - events[i - 1].t_s, 2.0 + 1e-6);
  EXPECT_GE(r.start_distance_m, 3.0);
  // Eight guided trials: the simulated user, guided, gets there in most of them and ends close.
  const auto results = runTrials(o, 8, 100, true);
  const TrialSummary s = summarize(results);
  EXPECT_GE(s.successes, 6);
  for (const auto& x : results) {
    if (x.success) {
      EXPECT_LE(x.final_distance_m, o.user.grasp_radius_m + 1e-9);
      EXPECT_LE(x.time_s, o.time_limit_s);
      EXPECT_GT(x.frames_case[static_cast<int>(TargetCase::remembered)], 0);  // case III was used
    }
  }
}

TEST(Trial, GuidanceSucceedsMoreOftenThanTheSearchFromMemory) {
  // Same 20 start points with and without the device.
  const TrialOptions o;
  const TrialSummary with = summarize(runTrials(o, 20, 500, true));
  const TrialSummary without = summarize(runTrials(o, 20, 500, false));
  EXPECT_GT(with.success_rate, without.success_rate);
}

TEST(Trial, HugeDriftHurtsGuidance) {
  TrialOptions o;
  const TrialSummary good = summarize(runTrials(o, 20, 900, true));
  o.pose_error.position_drift_per_sqrt_m = 1.0;  // 1 m after 1 m walked: useless pose
  o.pose_error.yaw_drift_deg_per_sqrt_m = 20.0;
  const TrialSummary bad = summarize(runTrials(o, 20, 900, true));
  EXPECT_LT(bad.success_rate, good.success_rate);
}

TEST(Trial, SummaryStatistics) {
  std::vector<TrialResult> r(4);
  r[0].success = true;
  r[0].time_s = 10.0;
  r[1].success = true;
  r[1].time_s = 20.0;
  r[2].success = true;
  r[2].time_s = 40.0;
  r[3].time_s = 120.0;
  const TrialSummary s = summarize(r);
  EXPECT_EQ(s.successes, 3);
  EXPECT_DOUBLE_EQ(s.success_rate, 0.75);
  EXPECT_NEAR(s.mean_time_s, 70.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.median_time_s, 20.0);
  EXPECT_NEAR(s.sd_time_s,
              std::sqrt(((10 - 70.0 / 3) * (10 - 70.0 / 3) + (20 - 70.0 / 3) * (20 - 70.0 / 3) +
                         (40 - 70.0 / 3) * (40 - 70.0 / 3)) /
                        2.0),
              1e-9);
  TrialOptions bad;
  bad.dt_s = 0.0;
  EXPECT_THROW(runTrial(bad, 1, true), rgbdvio::ConfigError);
}

}  // namespace
}  // namespace wroma
