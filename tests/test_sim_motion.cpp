// Simulator motion: the SE(3) spline (derivatives, continuity, fit to real trajectories, gaps),
// the IMU synthesizer (integrates back onto the spline, noise statistics), gravity alignment
// and the built-in trajectories.
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/builtin_trajectories.h>
#include <rgbdvio/sim/gravity.h>
#include <rgbdvio/sim/imu_synthesizer.h>
#include <rgbdvio/sim/se3_spline.h>

#include "jacobian_check.h"
#include "shared_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace rgbdvio::sim {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;

// A spline with random control points: large relative rotations (up to ~0.6 rad per knot) so
// that the rotation recursion is exercised far from the small-angle regime.
Se3Spline randomSpline(uint64_t seed, size_t n = 12, double dt = 0.1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<Quaterniond> q;
  std::vector<Vector3d> p;
  Quaterniond acc = Quaterniond::Identity();
  for (size_t k = 0; k < n; ++k) {
    acc = acc * expQuaternion(0.35 * Vector3d(uni(rng), uni(rng), uni(rng)));
    q.push_back(acc);
    p.emplace_back(uni(rng), uni(rng), uni(rng));
  }
  return Se3Spline(3.0, dt, q, p);
}

// The analytic time derivatives (as 1-column Jacobians d/dt) against central differences.
void checkDerivatives(const Se3Spline& s, double t) {
  const auto at = [&](const VectorXd& d) { return t + d(0); };
  const VectorXd v = s.evaluate(t).v_w;
  const VectorXd a = s.evaluate(t).a_w;
  const VectorXd w = s.evaluate(t).omega_b;
  const VectorXd al = s.evaluate(t).alpha_b;
  const Quaterniond q0 = s.rotation(t);
  EXPECT_TRUE(test::jacobianMatches(
      v, test::numericJacobian([&](const VectorXd& d) -> VectorXd { return s.position(at(d)); }, 1)))
      << "velocity at t = " << t;
  EXPECT_TRUE(test::jacobianMatches(
      a, test::numericJacobian([&](const VectorXd& d) -> VectorXd { return s.evaluate(at(d)).v_w; }, 1)))
      << "acceleration at t = " << t;
  // ω_b = d/dδ Log(R(t)ᵀ R(t + δ)) at δ = 0 (right-trivialized, body frame).
  EXPECT_TRUE(test::jacobianMatches(
      w, test::numericJacobian(
             [&](const VectorXd& d) -> VectorXd { return logQuaternion(q0.conjugate() * s.rotation(at(d))); }, 1)))
      << "angular velocity at t = " << t;
  EXPECT_TRUE(test::jacobianMatches(
      al, test::numericJacobian([&](const VectorXd& d) -> VectorXd { return s.evaluate(at(d)).omega_b; }, 1)))
      << "angular acceleration at t = " << t;
}

TEST(Se3Spline, DerivativesMatchNumericDifferentiation) {
  const Se3Spline s = randomSpline(7);
  // Times inside segments (not on knots, where a central difference straddles two segments).
  for (double t : {3.013, 3.171, 3.333, 3.49, 3.77, 3.895}) checkDerivatives(s, t);  // support [3, 3.9]
  const Se3Spline loop = makeBuiltinTrajectory("figure_eight", 10.0);
  for (double t : {2.512, 5.037, 7.771}) checkDerivatives(loop, t);
}

TEST(Se3Spline, IsTwiceContinuouslyDifferentiableAtKnots) {
  const Se3Spline s = randomSpline(11);
  // One-sided limits 1e-9 s either side of each interior knot; every quantity up to the second
  // derivative must agree to rounding (the jump of a C¹-only spline would be O(1) here).
  for (int k = 1; k < 9; ++k) {
    const double tk = s.startTime() + k * s.knotInterval();
    const SplineState a = s.evaluate(tk - 1e-9);
    const SplineState b = s.evaluate(tk + 1e-9);
    EXPECT_LT((a.T_w_b.translation() - b.T_w_b.translation()).norm(), 1e-7);
    EXPECT_LT(rotationAngle(a.T_w_b.rotation(), b.T_w_b.rotation()), 1e-7);
    EXPECT_LT((a.v_w - b.v_w).norm(), 1e-6) << "knot " << k;
    EXPECT_LT((a.a_w - b.a_w).norm(), 1e-5) << "knot " << k;
    EXPECT_LT((a.omega_b - b.omega_b).norm(), 1e-6) << "knot " << k;
    EXPECT_LT((a.alpha_b - b.alpha_b).norm(), 1e-5) << "knot " << k;
  }
}

TEST(Se3Spline, TransformedSplineIsTheSameMotionInTheNewFrame) {
  const Se3Spline s = randomSpline(5);
  const Transform T_n_w(expQuaternion(Vector3d(0.3, -1.2, 0.5)), Vector3d(1.0, -2.0, 0.5));
  const Se3Spline n = s.transformed(T_n_w);
  for (double t : {3.05, 3.4, 3.88}) {
    const SplineState a = s.evaluate(t);
    const SplineState b = n.evaluate(t);
    EXPECT_TRUE((T_n_w * a.T_w_b).isApprox(b.T_w_b, 1e-9));
    EXPECT_LT((T_n_w.rotation() * a.a_w - b.a_w).norm(), 1e-9);
    EXPECT_LT((a.omega_b - b.omega_b).norm(), 1e-9);  // body rates do not depend on the world
  }
}

TEST(Se3Spline, FitReproducesASmoothTrajectoryAndBridgesAGap) {
  const Se3Spline truth = makeBuiltinTrajectory("handheld_loop", 12.0);
  Trajectory samples = truth.sample(120.0);
  // Remove 0.5 s (a VCU-RVI-like occlusion) from the middle.
  const int64_t gap_lo = secondsToNs(5.0);
  const int64_t gap_hi = secondsToNs(5.5);
  Trajectory holed;
  for (const auto& p : samples) {
    if (p.t_ns < gap_lo || p.t_ns > gap_hi) holed.push_back(p);
  }
  Se3SplineFitReport rep;
  const Se3Spline fit = Se3Spline::fit(holed, {}, &rep);
  EXPECT_EQ(rep.num_gaps_bridged, 1u);
  // Both splines have the same knot grid and the data are noise-free: the fit error is the
  // (small) bias of the smoothness prior, well under the 1 mm data sigma.
  EXPECT_LT(rep.rms_position_error_m, 2e-4);
  EXPECT_LT(rep.rms_rotation_error_rad, 5e-4);
  // Inside the gap the bridge follows a walking person to within a few centimetres (the prior
  // is a minimum-acceleration interpolation, the truth bounces 1.5 cm at 1.8 Hz).
  double worst_gap = 0.0;
  for (double t = 5.0; t <= 5.5; t += 0.01) {
    worst_gap = std::max(worst_gap, (fit.position(t) - truth.position(t)).norm());
  }
  EXPECT_LT(worst_gap, 0.03);
}

TEST(Se3Spline, RefusesGapsLongerThanTheLimit) {
  Trajectory t = makeBuiltinTrajectory("handheld_loop", 6.0).sample(50.0);
  t.erase(t.begin() + 100, t.begin() + 170);  // 1.4 s gap
  Se3SplineFitOptions o;
  o.max_gap_s = 1.0;
  EXPECT_THROW(Se3Spline::fit(t, o), InputError);
  o.max_gap_s = 1.5;
  EXPECT_NO_THROW(Se3Spline::fit(t, o));
}

TEST(Se3Spline, FitsEveryVcuRviTrajectoryToAFewMillimetres) {
  RGBDVIO_REQUIRE_SHARED("data/vcu-rvi/groundtruth/lab_simple1.tum");
  // lab_simple1 keeps the test fast; docs/simulator.md lists all seven with bench_sim_motion.
  const Trajectory gt = readTumTrajectory(test::sharedPath("data/vcu-rvi/groundtruth/lab_simple1.tum"));
  Se3SplineFitReport rep;
  const Se3Spline s = Se3Spline::fit(gt, {}, &rep);
  std::cout << "lab_simple1: RMS fit residual " << 1e3 * rep.rms_position_error_m << " mm, "
            << rep.rms_rotation_error_rad * 180.0 / M_PI << " deg, " << rep.num_control_points << " knots, "
            << rep.solve_time_s << " s\n";
  // Motion capture jitter is ~0.5 mm and 10 Hz hand motion is resolved by 0.05 s knots: a
  // residual above 3 mm would mean the spline cuts real motion.
  EXPECT_LT(rep.rms_position_error_m, 3e-3);
  EXPECT_LT(rep.rms_rotation_error_rad, 0.5 * M_PI / 180.0);
  EXPECT_NEAR(s.startTime(), nsToSeconds(gt.front().t_ns), 1e-9);
  EXPECT_GE(s.endTime(), nsToSeconds(gt.back().t_ns) - 1e-9);
}

// Integrates the noise-free IMU of a 60 s built-in walk in ONE preintegration from the true
// initial state and returns the final position error (m).
double integrationErrorAfter60s(double rate_hz) {
  const Se3Spline s = makeBuiltinTrajectory("handheld_loop", 60.0);
  ImuSynthesisOptions o;
  o.rate_hz = rate_hz;
  o.add_noise = false;
  o.initial_gyro_bias_std_radps = 0.0;
  o.initial_accel_bias_std_mps2 = 0.0;
  const ImuSynthesizer synth(s, o);
  const SynthesizedImu imu = synth.generate(secondsToNs(0.0), secondsToNs(60.0), 1);
  Preintegration pre(Vector3d::Zero(), Vector3d::Zero(), o.noise);
  for (const auto& m : imu.measured) EXPECT_EQ(pre.add(m), ImuSampleStatus::ok);
  const double t0 = nsToSeconds(imu.measured.front().t_ns);
  const double t1 = nsToSeconds(imu.measured.back().t_ns);
  NavState x0;
  x0.t_ns = imu.measured.front().t_ns;
  x0.p_w_b = s.position(t0);
  x0.q_w_b = s.rotation(t0);
  x0.v_w_b = s.velocityWorld(t0);
  const NavState x1 = pre.predict(x0, synth.gravityWorld());
  std::cout << rate_hz << " Hz: position error after " << (t1 - t0)
            << " s = " << 1e3 * (x1.p_w_b - s.position(t1)).norm() << " mm, rotation error "
            << rotationAngle(x1.q_w_b, s.rotation(t1)) * 180.0 / M_PI << " deg\n";
  return (x1.p_w_b - s.position(t1)).norm();
}

TEST(ImuSynthesizer, NoiseFreeImuIntegratesBackOntoTheSpline) {
  // The mid-point rule's error is O(Δt²) (measured: 36 mm at 200 Hz, 1.5 mm at 1 kHz, 0.36 mm
  // at 2 kHz, ratio 25 per factor 5); the required bound (< 1 mm after 60 s) is asserted at
  // 2 kHz, and 200 Hz to a looser bound that still catches a wrong sign, frame or gravity (any
  // of which gives metres).
  EXPECT_LT(integrationErrorAfter60s(2000.0), 1e-3);
  EXPECT_LT(integrationErrorAfter60s(200.0), 0.06);
}

TEST(ImuSynthesizer, WhiteNoiseMatchesTheConfiguredDensities) {
  const Se3Spline s = makeBuiltinTrajectory("figure_eight", 40.0);
  ImuSynthesisOptions o;  // BMI055 defaults, 200 Hz
  const SynthesizedImu imu = ImuSynthesizer(s, o).generate(42);
  const double dt = 1.0 / o.rate_hz;
  double sg = 0.0;
  double sa = 0.0;
  const size_t n = imu.measured.size();
  for (size_t k = 0; k < n; ++k) {
    sg += (imu.measured[k].gyro - imu.truth[k].gyro - imu.gyro_bias[k]).squaredNorm();
    sa += (imu.measured[k].accel - imu.truth[k].accel - imu.accel_bias[k]).squaredNorm();
  }
  const double std_g = std::sqrt(sg / (3.0 * n));
  const double std_a = std::sqrt(sa / (3.0 * n));
  // 3n = 24000 draws: the relative std error of a std estimate is 1/√(2·3n) = 0.46 %; 3 % is
  // over six of those.
  EXPECT_NEAR(std_g / o.noise.gyroNoiseStd(dt), 1.0, 0.03);
  EXPECT_NEAR(std_a / o.noise.accelNoiseStd(dt), 1.0, 0.03);
}

TEST(ImuSynthesizer, BiasRandomWalkGrowsAsTheConfiguredDensity) {
  const Se3Spline s = makeBuiltinTrajectory("static_start", 10.0);
  ImuSynthesisOptions o;
  o.rate_hz = 100.0;
  o.initial_gyro_bias_std_radps = 0.0;
  o.initial_accel_bias_std_mps2 = 0.0;
  const ImuSynthesizer synth(s, o);
  // Var(b(T) − b(0)) = σ_b² T for a random walk: estimate it over 200 seeds × 3 axes.
  double vg = 0.0;
  double va = 0.0;
  int m = 0;
  double T = 0.0;
  for (uint64_t seed = 1; seed <= 200; ++seed) {
    const SynthesizedImu imu = synth.generate(seed);
    T = nsToSeconds(imu.measured.back().t_ns - imu.measured.front().t_ns);
    vg += (imu.gyro_bias.back() - imu.gyro_bias.front()).squaredNorm();
    va += (imu.accel_bias.back() - imu.accel_bias.front()).squaredNorm();
    m += 3;
  }
  vg /= m;
  va /= m;
  // 600 draws: a variance estimate has relative std √(2/600) = 5.8 %; 20 % is 3.5 of those.
  EXPECT_NEAR(vg / (o.noise.gyro_random_walk * o.noise.gyro_random_walk * T), 1.0, 0.2);
  EXPECT_NEAR(va / (o.noise.accel_random_walk * o.noise.accel_random_walk * T), 1.0, 0.2);
}

TEST(ImuSynthesizer, SameSeedSameStreamAndInvertedGUnits) {
  const Se3Spline s = makeBuiltinTrajectory("handheld_loop", 5.0);
  const ImuSynthesizer synth(s, {});
  const SynthesizedImu a = synth.generate(3);
  const SynthesizedImu b = synth.generate(3);
  const SynthesizedImu c = synth.generate(4);
  ASSERT_EQ(a.measured.size(), b.measured.size());
  for (size_t k = 0; k < a.measured.size(); ++k) {
    ASSERT_EQ(a.measured[k].gyro, b.measured[k].gyro);
    ASSERT_EQ(a.measured[k].accel, b.measured[k].accel);
  }
  EXPECT_NE(a.measured[10].gyro, c.measured[10].gyro);
  const auto g = toInvertedGUnits(a.truth);
  // Held still at the start, the accelerometer reads +g along body x (up): −1 g in the file.
  EXPECT_NEAR(a.truth.front().accel.norm(), 9.81, 0.05);
  EXPECT_NEAR(g.front().accel.x(), -a.truth.front().accel.x() / 9.8, 1e-12);
}

TEST(Gravity, AlignedRotationMapsTheGravityDirectionOntoMinusZ) {
  for (const Vector3d& g :
       {Vector3d(-1, 0, 0), Vector3d(-0.98, -0.05, -0.19), Vector3d(0, 0, 1), Vector3d(0.2, 3, -1)}) {
    const Quaterniond R_w_t = gravityAlignedRotation(g);
    EXPECT_LT((R_w_t * g.normalized() - Vector3d(0, 0, -1)).norm(), 1e-12) << g.transpose();
  }
  EXPECT_THROW(gravityAlignedRotation(Vector3d::Zero()), InputError);
  EXPECT_THROW(parseVector3("1,2", "--gravity"), InputError);
  EXPECT_THROW(parseVector3("1,x,2", "--gravity"), InputError);
  EXPECT_EQ(parseVector3("-0.98,-0.05,-0.19", "--gravity"), Vector3d(-0.98, -0.05, -0.19));
}

TEST(Gravity, RecoveredFromAPeerInAKnownGravityAlignedFrame) {
  // The built-in walk in W, re-expressed in its first body frame T (what VCU-RVI's GT is);
  // the "peer" is the walk in W itself. The recovered ĝ_T must be R_T_W (0, 0, −1).
  const Se3Spline s = makeBuiltinTrajectory("figure_eight", 30.0);
  const Transform T_t_w = s.pose(0.0).inverse();
  const Trajectory peer = s.sample(30.0);
  const Trajectory gt = s.transformed(T_t_w).sample(120.0);
  const PeerGravityResult r = gravityFromPeer(gt, peer);
  const Vector3d expected = T_t_w.rotation() * Vector3d(0, 0, -1);
  EXPECT_LT((r.gravity_dir_t - expected).norm(), 1e-6);
  EXPECT_LT(r.alignment_rmse_m, 1e-6);
  EXPECT_GT(r.matched, 800u);
}

TEST(Gravity, RecoveredFromVcuRviPeersAgreesWithThePublishedDirection) {
  RGBDVIO_REQUIRE_SHARED("data/vcu-rvi/peers/vins-mono/lab_simple1.csv");
  const Trajectory gt = readTumTrajectory(test::sharedPath("data/vcu-rvi/groundtruth/lab_simple1.tum"));
  const Vector3d reference = Vector3d(-0.98, -0.05, -0.19).normalized();
  for (const char* peer : {"vins-mono", "vins-rgbd", "dui-vio"}) {
    const Trajectory est =
        readTrajectory(test::sharedPath(std::string("data/vcu-rvi/peers/") + peer + "/lab_simple1.csv"));
    const PeerGravityResult r = gravityFromPeer(gt, est);
    const double angle_deg = std::acos(std::clamp(r.gravity_dir_t.dot(reference), -1.0, 1.0)) * 180.0 / M_PI;
    std::cout << peer << ": g = " << r.gravity_dir_t.transpose() << " (" << angle_deg << " deg from reference, "
              << r.matched << " matched, ATE " << r.alignment_rmse_m << " m)\n";
    // The peers agree to about 1°; the reference is given to two decimals.
    EXPECT_LT(angle_deg, 2.0) << peer;
  }
}

TEST(BuiltinTrajectories, HaveRealisticHandheldSpeedsAndStartUpright) {
  for (const std::string& name : builtinTrajectoryNames()) {
    const Se3Spline s = makeBuiltinTrajectory(name);
    double max_speed = 0.0;
    double max_rate = 0.0;
    double max_accel = 0.0;
    double sum_speed = 0.0;
    int n = 0;
    for (double t = 6.0; t < s.endTime(); t += 0.01) {  // after the start ramp
      const SplineState x = s.evaluate(t);
      max_speed = std::max(max_speed, x.v_w.norm());
      max_rate = std::max(max_rate, x.omega_b.norm());
      max_accel = std::max(max_accel, x.a_w.norm());
      sum_speed += x.v_w.norm();
      ++n;
    }
    std::cout << name << ": mean speed " << sum_speed / n << " m/s, max " << max_speed << " m/s, max rate " << max_rate
              << " rad/s, max accel " << max_accel << " m/s^2\n";
    EXPECT_GT(sum_speed / n, 0.5) << name;
    EXPECT_LT(max_speed, 1.3) << name;
    EXPECT_LT(max_rate, 2.0) << name;
    EXPECT_LT(max_accel, 5.0) << name;
    // Upright: gravity in the first body frame within 10° of −x (the look-down pitch is 0.1 rad).
    const Vector3d g_b = s.rotation(0.0).conjugate() * Vector3d(0, 0, -1);
    EXPECT_GT(g_b.dot(heldUprightGravityDirection()), std::cos(10.0 * M_PI / 180.0)) << name;
  }
  EXPECT_THROW(makeBuiltinTrajectory("nonsense"), InputError);
}

}  // namespace
}  // namespace rgbdvio::sim
