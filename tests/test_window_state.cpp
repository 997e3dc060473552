// The window's state classes on their own: mid-point propagation, the IMU interval buffer
// (splits at keyframes, held samples, gaps), the keyframe's IMU-factor rule and the session
// frame that keeps the output continuous across a loss.
#include "window_test_scene.h"

#include <rgbdvio/estimator/keyframe.h>
#include <rgbdvio/estimator/session_frame.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/imu_interval_buffer.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/imu/propagation.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::kMs;
using rgbdvio::test::yaw;

namespace {

const Eigen::Vector3d kG = gravityVector(9.81);

using rgbdvio::test::stateAt;

NavState stateAtTime(const Eigen::Quaterniond& q, int64_t t_ns) {
  return stateAt(Eigen::Vector3d::Zero(), q, t_ns);
}

// Samples every `step_ns` from t0 to t1 (inclusive) with constant readings.
std::vector<ImuSample> constantSamples(int64_t t0, int64_t t1, int64_t step_ns, const Eigen::Vector3d& gyro,
                                       const Eigen::Vector3d& accel) {
  std::vector<ImuSample> out;
  for (int64_t t = t0; t <= t1; t += step_ns) out.push_back({t, gyro, accel});
  return out;
}

struct Deltas {
  Eigen::Vector3d p, v;
  Eigen::Quaterniond q;
  double T;
};

// Two consecutive preintegrations composed into one: ΔR = ΔR₁ΔR₂, Δv = Δv₁ + ΔR₁Δv₂,
// Δp = Δp₁ + Δv₁T₂ + ΔR₁Δp₂.
Deltas compose(const Preintegration& a, const Preintegration& b) {
  Deltas d;
  d.q = a.deltaQ() * b.deltaQ();
  d.v = a.deltaV() + a.deltaQ() * b.deltaV();
  d.p = a.deltaP() + a.deltaV() * b.deltaTime() + a.deltaQ() * b.deltaP();
  d.T = a.deltaTime() + b.deltaTime();
  return d;
}

ImuIntervalOptions intervalOptions() {
  ImuIntervalOptions o;
  o.max_gap_s = 5.0;
  o.gap_step_s = 0.03;
  return o;
}

}  // namespace

// ---- propagation ---------------------------------------------------------------------------

TEST(Propagation, HeldSampleKeepsTheReadingAtTheNewTime) {
  const ImuSample s{100, Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(1, 2, 3)};
  const ImuSample h = heldSample(s, 250);
  EXPECT_EQ(h.t_ns, 250);
  EXPECT_EQ(h.gyro, s.gyro);
  EXPECT_EQ(h.accel, s.accel);
}

TEST(Propagation, ConstantAccelerationIsExact) {
  // Attitude fixed (no rotation), specific force such that the world acceleration is a0:
  // f = Rᵀ(a0 − g) + b_a, the state knowing b_a.
  const Eigen::Quaterniond q = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.2, -0.1, 0.5))).normalized();
  const Eigen::Vector3d a0(0.3, -0.4, 0.25);
  const Eigen::Vector3d ba(0.05, -0.02, 0.03);
  const Eigen::Vector3d bg(0.01, 0.02, -0.01);
  NavState x = stateAtTime(q, 0);
  x.v_w_b = Eigen::Vector3d(0.5, 0.1, -0.2);
  x.accel_bias = ba;
  x.gyro_bias = bg;
  const Eigen::Vector3d f = q.conjugate() * (a0 - kG) + ba;
  const Eigen::Vector3d v0 = x.v_w_b;
  const std::vector<ImuSample> s = constantSamples(0, 500 * kMs, 5 * kMs, bg, f);
  for (size_t k = 1; k < s.size(); ++k) propagateMidpoint(s[k - 1], s[k], kG, &x);
  const double T = 0.5;
  EXPECT_EQ(x.t_ns, 500 * kMs);
  EXPECT_LT((x.p_w_b - (v0 * T + 0.5 * a0 * T * T)).norm(), 1e-12);
  EXPECT_LT((x.v_w_b - (v0 + a0 * T)).norm(), 1e-12);
  EXPECT_LT(rotationAngle(x.q_w_b, q), 1e-12);
}

TEST(Propagation, ConstantRotationRateIsExact) {
  // A turn at a constant rate about body axis u, with a specific force along u: the world
  // acceleration R f u + g stays constant (the rotation leaves u fixed), so the mid-point rule
  // is exact in attitude, velocity and position.
  const Eigen::Vector3d u = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  const double rate = 0.8;  // rad/s
  const double f_u = 12.0;  // m/s²
  const Eigen::Quaterniond q0 = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.1, 0.3, -0.2))).normalized();
  NavState x = stateAtTime(q0, 0);
  const std::vector<ImuSample> s = constantSamples(0, 1000 * kMs, 5 * kMs, rate * u, f_u * u);
  for (size_t k = 1; k < s.size(); ++k) propagateMidpoint(s[k - 1], s[k], kG, &x);
  const double T = 1.0;
  const Eigen::Vector3d a_w = q0 * (f_u * u) + kG;
  EXPECT_LT(rotationAngle(x.q_w_b, q0 * expQuaternion(rate * T * u)), 1e-12);
  EXPECT_LT((x.v_w_b - a_w * T).norm(), 1e-11);
  EXPECT_LT((x.p_w_b - 0.5 * a_w * T * T).norm(), 1e-11);
}

TEST(Propagation, AStateBetweenTwoSamplesMovesOverTheRestOfTheInterval) {
  const ImuSample a{0, Eigen::Vector3d::Zero(), -kG};  // at rest: f = −g
  const ImuSample b{10 * kMs, Eigen::Vector3d::Zero(), -kG + Eigen::Vector3d(0, 0, 0)};
  NavState x = stateAtTime(Eigen::Quaterniond::Identity(), 4 * kMs);
  x.v_w_b = Eigen::Vector3d(1.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(midpointStepSeconds(a, b, x), 0.006);
  NavState y = stateAtTime(Eigen::Quaterniond::Identity(), -5 * kMs);  // before a: the step starts at a
  EXPECT_DOUBLE_EQ(midpointStepSeconds(a, b, y), 0.010);
  propagateMidpoint(a, b, kG, &x);
  EXPECT_EQ(x.t_ns, 10 * kMs);
  EXPECT_NEAR(x.p_w_b.x(), 0.006, 1e-15);
  EXPECT_LT(x.p_w_b.tail<2>().norm(), 1e-15);
  NavState z = stateAtTime(Eigen::Quaterniond::Identity(), 12 * kMs);  // past b: no step forward
  EXPECT_LT(midpointStepSeconds(a, b, z), 0.0);
}

// ---- IMU interval buffer -------------------------------------------------------------------

TEST(ImuIntervalBuffer, ConstantRateSplitAtAKeyframeEqualsOnePreintegration) {
  // Constant readings every 5 ms; keyframes at 0, 102.3 ms (between samples: an interpolated
  // start and a held end) and 250 ms. The two intervals composed equal one preintegration
  // from the first keyframe to the last: the rotation to rounding, velocity and position to
  // the mid-point rule's discretization over the two shorter steps at the split (measured
  // 2.6e-8 m, bound 1e-6; a lost or doubled 2.3 ms piece would be 2e-2 m/s).
  const Eigen::Vector3d gyro(0.3, -0.2, 0.5);
  const Eigen::Vector3d accel(0.4, 0.1, 9.7);
  ImuIntervalBuffer buffer(intervalOptions());
  const std::vector<ImuSample> samples = constantSamples(0, 300 * kMs, 5 * kMs, gyro, accel);
  for (const ImuSample& s : samples) buffer.push(s);
  const NavState biases;
  const int64_t t0 = 0, t1 = 102'300'000, t2 = 250 * kMs;
  ASSERT_TRUE(buffer.integrateUpTo(t0, biases, true));
  buffer.closeInterval(t0);
  const ImuInterval first = buffer.integrateUpTo(t1, biases, true);
  ASSERT_TRUE(first) << first.problem;
  EXPECT_EQ(first.preint->startTimeNs(), t0);
  EXPECT_EQ(first.preint->endTimeNs(), t1);
  buffer.closeInterval(t1);
  const ImuInterval second = buffer.integrateUpTo(t2, biases, true);
  ASSERT_TRUE(second) << second.problem;
  EXPECT_EQ(second.preint->startTimeNs(), t1);
  EXPECT_EQ(second.preint->endTimeNs(), t2);
  EXPECT_EQ(second.gap_s, 0.0);

  Preintegration whole(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  for (const ImuSample& s : samples) {
    if (s.t_ns <= t2) {
      ASSERT_EQ(whole.add(s), ImuSampleStatus::ok);
    }
  }
  const Deltas d = compose(*first.preint, *second.preint);
  EXPECT_NEAR(d.T, whole.deltaTime(), 1e-15);
  EXPECT_NEAR(d.T, 0.25, 1e-15);
  EXPECT_LT(rotationAngle(d.q, whole.deltaQ()), 1e-13);
  EXPECT_LT((d.v - whole.deltaV()).norm(), 1e-6);
  EXPECT_LT((d.p - whole.deltaP()).norm(), 1e-6);
}

TEST(ImuIntervalBuffer, VaryingReadingsSplitAtSampleTimesEqualOnePreintegration) {
  // Readings that change every sample; keyframes on sample times: the split loses nothing.
  ImuIntervalBuffer buffer(intervalOptions());
  std::vector<ImuSample> samples;
  for (int k = 0; k <= 80; ++k) {
    const double t = 0.005 * k;
    samples.push_back({k * 5 * kMs, Eigen::Vector3d(0.5 * std::sin(3 * t), 0.2 * std::cos(2 * t), 0.1 + t),
                       Eigen::Vector3d(1.0 * std::cos(4 * t), 0.3, 9.81 + 0.5 * std::sin(5 * t))});
  }
  for (const ImuSample& s : samples) buffer.push(s);
  const NavState biases;
  ASSERT_TRUE(buffer.integrateUpTo(0, biases, true));
  buffer.closeInterval(0);
  const ImuInterval a = buffer.integrateUpTo(150 * kMs, biases, true);
  ASSERT_TRUE(a);
  buffer.closeInterval(150 * kMs);
  const ImuInterval b = buffer.integrateUpTo(400 * kMs, biases, true);
  ASSERT_TRUE(b);
  Preintegration whole(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  for (const ImuSample& s : samples) ASSERT_EQ(whole.add(s), ImuSampleStatus::ok);
  const Deltas d = compose(*a.preint, *b.preint);
  EXPECT_NEAR(d.T, 0.4, 1e-15);
  EXPECT_LT(rotationAngle(d.q, whole.deltaQ()), 1e-13);
  EXPECT_LT((d.v - whole.deltaV()).norm(), 1e-13);
  EXPECT_LT((d.p - whole.deltaP()).norm(), 1e-13);
}

TEST(ImuIntervalBuffer, HoldsTheLastSampleUpToTheFrameTime) {
  ImuIntervalBuffer buffer(intervalOptions());
  const Eigen::Vector3d gyro(0.0, 0.0, 0.4);
  const Eigen::Vector3d accel(0.0, 0.0, 9.81);
  for (const ImuSample& s : constantSamples(0, 100 * kMs, 5 * kMs, gyro, accel)) buffer.push(s);
  const ImuInterval r = buffer.integrateUpTo(103 * kMs, NavState{}, false);
  ASSERT_TRUE(r) << r.problem;
  EXPECT_EQ(r.preint->endTimeNs(), 103 * kMs);
  EXPECT_EQ(r.preint->samples().back().gyro, gyro);  // the 100 ms reading, held
  EXPECT_NEAR(r.preint->deltaTime(), 0.103, 1e-15);
  EXPECT_LT(rotationAngle(r.preint->deltaQ(), expQuaternion(Eigen::Vector3d(0, 0, 0.4 * 0.103))), 1e-13);
  ASSERT_TRUE(buffer.lastIntegratedSample().has_value());
  EXPECT_EQ(buffer.lastIntegratedSample()->t_ns, 100 * kMs);  // the held copy is not a real sample
  EXPECT_EQ(r.gap_s, 0.0);
  // Samples after the frame stay pending for the next one.
  buffer.push({105 * kMs, gyro, accel});
  const ImuInterval next = buffer.integrateUpTo(105 * kMs, NavState{}, false);
  ASSERT_TRUE(next);
  EXPECT_EQ(buffer.lastIntegratedSample()->t_ns, 105 * kMs);
}

TEST(ImuIntervalBuffer, NoSampleBeforeTheFirstFrameIsAProblem) {
  ImuIntervalBuffer buffer(intervalOptions());
  const ImuInterval r = buffer.integrateUpTo(42, NavState{}, true);
  EXPECT_FALSE(r);
  EXPECT_EQ(r.problem, "no IMU sample before the frame at t_ns=42");
  buffer.push({100, Eigen::Vector3d::Zero(), -kG});  // after the frame: still none before it
  EXPECT_FALSE(buffer.integrateUpTo(50, NavState{}, true));
}

TEST(ImuIntervalBuffer, GapIsReportedBeforeInitializationAndCarriedAfter) {
  // Samples every 5 ms up to 100 ms, none until 300 ms (a 0.2 s gap), then on again.
  const Eigen::Vector3d accel(0, 0, 9.81);
  std::vector<ImuSample> samples = constantSamples(0, 100 * kMs, 5 * kMs, Eigen::Vector3d::Zero(), accel);
  for (const ImuSample& s : constantSamples(300 * kMs, 400 * kMs, 5 * kMs, Eigen::Vector3d::Zero(), accel)) {
    samples.push_back(s);
  }
  // A frame inside the gap: 150 ms since the last real sample.
  {
    ImuIntervalBuffer buffer(intervalOptions());
    for (const ImuSample& s : samples) buffer.push(s);
    const ImuInterval before_init = buffer.integrateUpTo(250 * kMs, NavState{}, true);
    EXPECT_FALSE(before_init);
    EXPECT_NE(before_init.problem.find("IMU gap before initialization"), std::string::npos) << before_init.problem;
    EXPECT_NE(before_init.problem.find("no sample for 0.150000 s"), std::string::npos) << before_init.problem;
  }
  {
    ImuIntervalBuffer buffer(intervalOptions());
    for (const ImuSample& s : samples) buffer.push(s);
    const ImuInterval tracking = buffer.integrateUpTo(250 * kMs, NavState{}, false);
    ASSERT_TRUE(tracking) << tracking.problem;
    EXPECT_NEAR(tracking.gap_s, 0.150, 1e-12);
    EXPECT_EQ(tracking.preint->endTimeNs(), 250 * kMs);
    EXPECT_NEAR(tracking.preint->gapTime(), 0.150, 1e-12);  // the held step carries the gap
  }
  // A frame after the gap: the interval spans it (its gap time), the last sample is recent.
  {
    ImuIntervalBuffer buffer(intervalOptions());
    for (const ImuSample& s : samples) buffer.push(s);
    const ImuInterval tracking = buffer.integrateUpTo(350 * kMs, NavState{}, false);
    ASSERT_TRUE(tracking) << tracking.problem;
    EXPECT_EQ(tracking.gap_s, 0.0);
    EXPECT_NEAR(tracking.preint->gapTime(), 0.200, 1e-12);
    ImuIntervalBuffer before(intervalOptions());
    for (const ImuSample& s : samples) before.push(s);
    const ImuInterval refused = before.integrateUpTo(350 * kMs, NavState{}, true);
    EXPECT_FALSE(refused);
    EXPECT_NE(refused.problem.find("no sample for 0.200000 s"), std::string::npos) << refused.problem;
  }
}

TEST(ImuIntervalBuffer, NoSampleForLongerThanMaxGapBreaksTheInterval) {
  ImuIntervalOptions o = intervalOptions();
  o.max_gap_s = 1.0;
  ImuIntervalBuffer buffer(o);
  for (const ImuSample& s : constantSamples(0, 100 * kMs, 5 * kMs, Eigen::Vector3d::Zero(), -kG)) buffer.push(s);
  const ImuInterval within = buffer.integrateUpTo(1099 * kMs, NavState{}, false);
  EXPECT_TRUE(within) << within.problem;  // 0.999 s since the last sample
  ImuIntervalBuffer late(o);
  for (const ImuSample& s : constantSamples(0, 100 * kMs, 5 * kMs, Eigen::Vector3d::Zero(), -kG)) late.push(s);
  const ImuInterval r = late.integrateUpTo(1101 * kMs, NavState{}, false);
  EXPECT_FALSE(r);
  EXPECT_NE(r.problem.find("no IMU sample for 1.001000 s"), std::string::npos) << r.problem;
  EXPECT_NE(r.problem.find("imu_max_gap_s 1.000000"), std::string::npos) << r.problem;
  // A sample after a hole longer than max_gap_s inside the interval is refused by it.
  ImuIntervalBuffer hole(o);
  hole.push({0, Eigen::Vector3d::Zero(), -kG});
  hole.push({1500 * kMs, Eigen::Vector3d::Zero(), -kG});
  const ImuInterval h = hole.integrateUpTo(1500 * kMs, NavState{}, false);
  EXPECT_FALSE(h);
  EXPECT_FALSE(h.problem.empty());
}

TEST(ImuIntervalBuffer, NewIntervalIsLinearizedAtTheBiasSource) {
  ImuIntervalBuffer buffer(intervalOptions());
  for (const ImuSample& s : constantSamples(0, 200 * kMs, 5 * kMs, Eigen::Vector3d::Zero(), -kG)) buffer.push(s);
  NavState src;
  src.accel_bias = Eigen::Vector3d(0.1, 0.2, 0.3);
  src.gyro_bias = Eigen::Vector3d(0.01, 0.02, 0.03);
  ASSERT_TRUE(buffer.integrateUpTo(0, src, true));
  buffer.closeInterval(0);
  const ImuInterval r = buffer.integrateUpTo(100 * kMs, src, true);
  ASSERT_TRUE(r);
  EXPECT_EQ(r.preint->linearizationAccelBias(), src.accel_bias);
  EXPECT_EQ(r.preint->linearizationGyroBias(), src.gyro_bias);
}

// ---- keyframe ------------------------------------------------------------------------------

TEST(Keyframe, ImuFactorOnlyUpToTheMaximumInterval) {
  EXPECT_EQ(kMaxImuFactorInterval_s, 10.0);
  PreintegrationOptions po;
  po.max_gap_s = 20.0;
  const auto interval = [&](double seconds) {
    auto p = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{}, po);
    EXPECT_EQ(p->add({0, Eigen::Vector3d::Zero(), -kG}), ImuSampleStatus::ok);
    EXPECT_EQ(p->add({static_cast<int64_t>(seconds * 1e9), Eigen::Vector3d::Zero(), -kG}), ImuSampleStatus::ok);
    return p;
  };
  Keyframe kf;
  EXPECT_FALSE(kf.hasImuFactor());  // the first of the window
  kf.preint = interval(10.0);
  EXPECT_TRUE(kf.hasImuFactor());
  kf.preint = interval(10.001);
  EXPECT_FALSE(kf.hasImuFactor());
}

TEST(Keyframe, StateRoundTripsThroughItsBlocks) {
  NavState s;
  s.t_ns = 77;
  s.p_w_b = Eigen::Vector3d(1, 2, 3);
  s.q_w_b = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.3, -0.2, 0.1))).normalized();
  s.v_w_b = Eigen::Vector3d(0.1, 0.2, 0.3);
  s.accel_bias = Eigen::Vector3d(0.01, 0.02, 0.03);
  s.gyro_bias = Eigen::Vector3d(-0.01, -0.02, -0.03);
  Keyframe kf;
  kf.t_ns = 77;
  kf.setState(s);
  const NavState r = kf.state();
  EXPECT_EQ(r.t_ns, 77);
  EXPECT_EQ(r.p_w_b, s.p_w_b);
  EXPECT_LT(rotationAngle(r.q_w_b, s.q_w_b), 1e-15);
  EXPECT_EQ(r.v_w_b, s.v_w_b);
  EXPECT_EQ(r.accel_bias, s.accel_bias);
  EXPECT_EQ(r.gyro_bias, s.gyro_bias);
  const Transform T_b_c = test::sceneExtrinsic();
  const Transform T_w_c = kf.T_w_c(T_b_c);
  const Transform expected = s.T_w_b() * T_b_c;
  EXPECT_LT((T_w_c.translation() - expected.translation()).norm(), 1e-15);
  EXPECT_LT(rotationAngle(T_w_c.rotation(), expected.rotation()), 1e-15);
}

// ---- session frame -------------------------------------------------------------------------

TEST(SessionFrame, HeadingChangeIsTheTurnAboutTheVertical) {
  const Eigen::Quaterniond tilt = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.3, -0.2, 0.0))).normalized();
  EXPECT_NEAR(headingChange(yaw(0.7) * tilt, tilt), 0.7, 1e-12);
  EXPECT_NEAR(headingChange(yaw(-2.5) * tilt, yaw(0.5) * tilt), -3.0, 1e-12);
}

TEST(SessionFrame, IdentityBeforeAnyLoss) {
  SessionFrame sf;
  EXPECT_FALSE(sf.reinitializing());
  NavState s = stateAtTime(Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.1, 0.2, 0.3))).normalized(), 5);
  s.p_w_b = Eigen::Vector3d(1, -2, 3);
  s.v_w_b = Eigen::Vector3d(0.5, 0.5, 0);
  const NavState o = sf.toOutput(s);
  EXPECT_EQ(o.p_w_b, s.p_w_b);
  EXPECT_EQ(o.v_w_b, s.v_w_b);
  EXPECT_LT(rotationAngle(o.q_w_b, s.q_w_b), 1e-15);
  // No anchor: propagate and tie do nothing.
  sf.propagate({0, Eigen::Vector3d(0, 0, 1), -kG}, {5 * kMs, Eigen::Vector3d(0, 0, 1), -kG}, kG, 0.03);
  Keyframe kf;
  kf.setState(stateAt(Eigen::Vector3d(9, 9, 9), yaw(1.0)));
  sf.tie(kf);
  EXPECT_EQ(sf.toOutput(s).p_w_b, s.p_w_b);
}

TEST(SessionFrame, TieToTheDeadReckonedStateKeepsTheOutputContinuous) {
  // The first session's output frame was moved from its session frame (a tie before).
  SessionFrame sf;
  Keyframe first_kf;
  first_kf.setState(stateAt(Eigen::Vector3d(0.2, 0.1, 0.0), yaw(0.3)));
  sf.lose(stateAt(Eigen::Vector3d(1.0, 2.0, 0.5), yaw(0.5)));  // makes the next tie the anchor
  sf.tie(first_kf);
  ASSERT_FALSE(sf.reinitializing());
  // The last state of that session, in its session frame, tilted and moving.
  const Eigen::Quaterniond tilt = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.2, -0.15, 0.0))).normalized();
  NavState last = stateAtTime(yaw(1.1) * tilt, 0);
  last.p_w_b = Eigen::Vector3d(3.0, -1.0, 1.2);
  last.v_w_b = Eigen::Vector3d(0.4, 0.1, 0.0);
  sf.lose(last);
  ASSERT_TRUE(sf.reinitializing());
  const NavState last_out = sf.toOutput(last);  // before the tie, toOutput is the old frame's
  EXPECT_LT((sf.lastOutput().p_w_b - last_out.p_w_b).norm(), 1e-15);
  // Dead reckoning over 0.5 s of a turn and an acceleration.
  const std::vector<ImuSample> s =
      constantSamples(0, 500 * kMs, 5 * kMs, Eigen::Vector3d(0.0, 0.1, 0.6), Eigen::Vector3d(0.5, 0.2, 9.7));
  NavState reference = last_out;
  for (size_t k = 1; k < s.size(); ++k) {
    sf.propagate(s[k - 1], s[k], kG, 0.03);
    propagateMidpoint(s[k - 1], s[k], kG, &reference);
  }
  const NavState dr = sf.deadReckoned();
  EXPECT_LT((dr.p_w_b - reference.p_w_b).norm(), 1e-15);
  EXPECT_GT((dr.p_w_b - last_out.p_w_b).norm(), 0.1);  // it did move
  // A step longer than max_step_s is not taken.
  sf.propagate(s.back(), {s.back().t_ns + 40 * kMs, s.back().gyro, s.back().accel}, kG, 0.03);
  EXPECT_EQ(sf.deadReckoned().t_ns, dr.t_ns);

  // The new session: its own origin and heading, gravity-aligned (its own roll and pitch).
  const Eigen::Quaterniond new_tilt = Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.18, -0.17, 0.0))).normalized();
  Keyframe kf;
  kf.t_ns = dr.t_ns;
  NavState ns = stateAtTime(yaw(-0.4) * new_tilt, dr.t_ns);
  ns.p_w_b = Eigen::Vector3d(0.01, 0.02, -0.03);
  kf.setState(ns);
  kf.dead_reckoned = dr;
  sf.tie(kf);
  EXPECT_FALSE(sf.reinitializing());
  const NavState out = sf.toOutput(kf.state());
  EXPECT_LT((out.p_w_b - dr.p_w_b).norm(), 1e-12);
  EXPECT_NEAR(headingChange(out.q_w_b, dr.q_w_b), 0.0, 1e-12);
  // Roll and pitch are the new session's: gravity in the body frame is unchanged by the tie.
  const Eigen::Vector3d up_body_session = ns.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_body_out = out.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((up_body_out - up_body_session).norm(), 1e-12);
  // The frame is a turn about the vertical only.
  const Eigen::Vector3d z_moved = sf.worldFromSession().rotation() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((z_moved - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(SessionFrame, TieWithoutADeadReckonedStateUsesTheLastOutput) {
  SessionFrame sf;
  NavState last = stateAtTime(yaw(0.9), 0);
  last.p_w_b = Eigen::Vector3d(2, 3, 4);
  sf.lose(last);
  Keyframe kf;
  kf.setState(stateAt(Eigen::Vector3d(-1, 0, 0), yaw(0.2)));
  sf.tie(kf);
  const NavState out = sf.toOutput(kf.state());
  EXPECT_LT((out.p_w_b - last.p_w_b).norm(), 1e-12);
  EXPECT_NEAR(headingChange(out.q_w_b, last.q_w_b), 0.0, 1e-12);
}
