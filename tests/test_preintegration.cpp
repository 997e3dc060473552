// Preintegration: closed-form motions, bias Jacobians against numeric differentiation, the
// propagated covariance against Monte Carlo, bad input, and real EuRoC IMU data against Vicon.
#include "jacobian_check.h"
#include "shared_data.h"

#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/io/imu_csv.h>
#include <rgbdvio/io/trajectory_io.h>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace rgbdvio;
using namespace rgbdvio::imu_block;
using rgbdvio::test::jacobianMatches;
using rgbdvio::test::numericJacobian;
using rgbdvio::test::sharedPath;

namespace {

constexpr int64_t kDt200Hz = 5'000'000;

// Samples of a smooth, strongly rotating motion (body-frame rates and specific forces).
std::vector<ImuSample> wigglyMotion(int n, int64_t dt_ns) {
  std::vector<ImuSample> out;
  for (int k = 0; k < n; ++k) {
    const double t = 1e-9 * static_cast<double>(k * dt_ns);
    ImuSample s;
    s.t_ns = k * dt_ns;
    s.gyro = Eigen::Vector3d(0.8 * std::sin(2.1 * t), -0.5 + 0.6 * std::cos(1.3 * t), 1.1 * std::sin(0.7 * t + 0.4));
    s.accel = Eigen::Vector3d(1.5 * std::cos(1.7 * t), 9.3 + 0.8 * std::sin(2.9 * t), -2.0 * std::sin(1.1 * t));
    out.push_back(s);
  }
  return out;
}

Preintegration integrate(const std::vector<ImuSample>& samples, const Eigen::Vector3d& ba, const Eigen::Vector3d& bg,
                         const ImuNoise& noise = {}) {
  Preintegration p(ba, bg, noise);
  for (const ImuSample& s : samples) EXPECT_EQ(p.add(s), ImuSampleStatus::ok);
  return p;
}

}  // namespace

TEST(Preintegration, ConstantAccelerationWithoutRotationIsExact) {
  const Eigen::Vector3d f(0.3, -1.2, 9.81);
  std::vector<ImuSample> s;
  for (int k = 0; k <= 200; ++k) s.push_back({k * kDt200Hz, Eigen::Vector3d::Zero(), f});
  const Preintegration p = integrate(s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(p.deltaTime(), 1.0, 1e-12);
  EXPECT_LT((p.deltaV() - f).norm(), 1e-12);
  EXPECT_LT((p.deltaP() - 0.5 * f).norm(), 1e-12);
  EXPECT_LT(rotationAngle(p.deltaQ(), Eigen::Quaterniond::Identity()), 1e-15);
}

TEST(Preintegration, ConstantTwistMatchesClosedForm) {
  // Constant body rate ω and specific force f: ΔR(T) = Exp(ωT), Δv = T Jl(ωT) f and
  // Δp = [T²/2 I + (T − sin(wT)/w)/w² Ω + (wT²/2 + (cos(wT) − 1)/w)/w³ Ω²] f, Ω = [ω]×, w = |ω|.
  const Eigen::Vector3d omega(0.4, -0.9, 0.6);
  const Eigen::Vector3d f(0.5, 9.6, -1.4);
  const int64_t dt_ns = 1'000'000;  // 1 kHz: the mid-point error is O(dt²)
  std::vector<ImuSample> s;
  for (int k = 0; k <= 2000; ++k) s.push_back({k * dt_ns, omega, f});
  const Preintegration p = integrate(s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const double T = 2.0;
  const double w = omega.norm();
  const Eigen::Matrix3d W = skew(omega);
  const Eigen::Vector3d dv = T * leftJacobianSO3(omega * T) * f;
  const Eigen::Matrix3d P = 0.5 * T * T * Eigen::Matrix3d::Identity() + (T - std::sin(w * T) / w) / (w * w) * W +
                            (w * T * T / 2.0 + (std::cos(w * T) - 1.0) / w) / (w * w * w) * W * W;
  const Eigen::Vector3d dp = P * f;
  EXPECT_LT(rotationAngle(p.deltaQ(), expQuaternion(omega * T)), 1e-12);
  // Mid-point (trapezoid) error bound: T · dt² · w² |f| / 12 ≈ 2e-6 m/s.
  EXPECT_LT((p.deltaV() - dv).norm(), 5e-6) << (p.deltaV() - dv).transpose();
  EXPECT_LT((p.deltaP() - dp).norm(), 5e-6) << (p.deltaP() - dp).transpose();
}

TEST(Preintegration, BiasJacobiansMatchNumericDifferentiation) {
  const std::vector<ImuSample> s = wigglyMotion(301, kDt200Hz);  // 1.5 s
  const Eigen::Vector3d ba(0.05, -0.08, 0.12);
  const Eigen::Vector3d bg(0.01, 0.02, -0.015);
  const Preintegration p0 = integrate(s, ba, bg);
  // f(δ) = [Δp, Log(ΔR₀ᵀ ΔR), Δv] re-integrated with biases (ba, bg) + δ.
  const auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
    const Preintegration p = integrate(s, ba + d.head<3>(), bg + d.tail<3>());
    Eigen::VectorXd out(9);
    out << p.deltaP(), logQuaternion(p0.deltaQ().conjugate() * p.deltaQ()), p.deltaV();
    return out;
  };
  const Eigen::MatrixXd numeric = numericJacobian(f, 6, 1e-5);
  Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(9, 6);
  analytic.block<3, 3>(0, 0) = p0.dP_dBa();
  analytic.block<3, 3>(0, 3) = p0.dP_dBg();
  analytic.block<3, 3>(3, 3) = p0.dR_dBg();
  analytic.block<3, 3>(6, 0) = p0.dV_dBa();
  analytic.block<3, 3>(6, 3) = p0.dV_dBg();
  // F is the exact derivative of the discrete map, so only finite-difference error remains.
  EXPECT_TRUE(jacobianMatches(analytic, numeric, 1e-6, 1e-9));
}

TEST(Preintegration, FirstOrderBiasCorrectionApproachesRepropagation) {
  const std::vector<ImuSample> s = wigglyMotion(201, kDt200Hz);
  const Eigen::Vector3d ba0 = Eigen::Vector3d::Zero();
  const Eigen::Vector3d bg0 = Eigen::Vector3d::Zero();
  Preintegration p = integrate(s, ba0, bg0);
  const Eigen::Vector3d ba1(0.02, -0.03, 0.01);
  const Eigen::Vector3d bg1(0.003, -0.002, 0.004);
  const Eigen::Vector3d dp_corr = p.correctedDeltaP(ba1, bg1);
  const Eigen::Vector3d dv_corr = p.correctedDeltaV(ba1, bg1);
  const Eigen::Quaterniond dq_corr = p.correctedDeltaQ(bg1);
  const Eigen::Vector3d dp_before = p.deltaP();
  const Eigen::Vector3d dv_before = p.deltaV();
  const Eigen::Quaterniond dq_before = p.deltaQ();
  p.repropagate(ba1, bg1);
  // The first-order correction leaves an error of second order in δb: at |δb_g| ≈ 5e-3 rad/s
  // and 1 s it must remove at least 98 % of the change that re-integration makes.
  EXPECT_LT((dp_corr - p.deltaP()).norm(), 0.02 * (dp_before - p.deltaP()).norm());
  EXPECT_LT((dv_corr - p.deltaV()).norm(), 0.02 * (dv_before - p.deltaV()).norm());
  EXPECT_LT(rotationAngle(dq_corr, p.deltaQ()), 0.02 * rotationAngle(dq_before, p.deltaQ()));
  EXPECT_EQ(p.linearizationAccelBias(), ba1);
}

TEST(Preintegration, CovarianceMatchesMonteCarlo) {
  // Noisy copies of one motion: white noise σ/√dt per sample, bias random walk σ_b√dt per
  // step (the continuous-time densities of ImuNoise, inflated to make the signal clear).
  ImuNoise noise;
  noise.gyro_noise_density = 2e-3;
  noise.accel_noise_density = 2e-2;
  noise.gyro_random_walk = 2e-3;
  noise.accel_random_walk = 2e-2;
  const int64_t dt_ns = kDt200Hz;
  const double dt = 1e-9 * static_cast<double>(dt_ns);
  const std::vector<ImuSample> truth = wigglyMotion(101, dt_ns);  // 0.5 s
  const Preintegration p_true = integrate(truth, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
  const Matrix15d P = p_true.covariance();

  std::mt19937 rng(42);
  std::normal_distribution<double> n01(0.0, 1.0);
  const auto randn3 = [&] { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  const int runs = 3000;
  std::vector<Vector15d> errors;
  errors.reserve(runs);
  for (int r = 0; r < runs; ++r) {
    Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
    Eigen::Vector3d ba = Eigen::Vector3d::Zero();
    Eigen::Vector3d bg = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < truth.size(); ++k) {
      if (k > 0) {
        ba += noise.accelBiasStepStd(dt) * randn3();
        bg += noise.gyroBiasStepStd(dt) * randn3();
      }
      ImuSample s = truth[k];
      s.accel += ba + noise.accelNoiseStd(dt) * randn3();
      s.gyro += bg + noise.gyroNoiseStd(dt) * randn3();
      ASSERT_EQ(p.add(s), ImuSampleStatus::ok);
    }
    Vector15d e;
    e << p.deltaP() - p_true.deltaP(), logQuaternion(p_true.deltaQ().conjugate() * p.deltaQ()),
        p.deltaV() - p_true.deltaV(), ba, bg;
    errors.push_back(e);
  }
  Matrix15d sample_cov = Matrix15d::Zero();
  for (const Vector15d& e : errors) sample_cov += e * e.transpose();
  sample_cov /= runs;

  // Diagonal: the sampling error of a variance from 3000 runs is √(2/3000) ≈ 2.6 %; the model
  // treats the mid-point noise of neighbouring intervals as independent, a bias of O(1/N) with
  // N = 100 steps. 12 % covers both with margin.
  for (int i = 0; i < 15; ++i) {
    EXPECT_NEAR(sample_cov(i, i) / P(i, i), 1.0, 0.12) << "state " << i;
  }
  // The whole matrix, correlations included: mean NEES must be 15 (its standard error here is
  // √(30/3000) ≈ 0.1; ±0.8 leaves room for the O(1/N) model bias).
  const Eigen::LDLT<Matrix15d> ldlt(P);
  double nees = 0.0;
  for (const Vector15d& e : errors) nees += e.dot(ldlt.solve(e));
  nees /= runs;
  std::cout << "Monte Carlo: mean NEES " << nees << " (expected 15)\n";
  EXPECT_NEAR(nees, 15.0, 0.8);
}

TEST(Preintegration, ResidualIsZeroForTheTrueStatesAndPredictAgrees) {
  const std::vector<ImuSample> s = wigglyMotion(201, kDt200Hz);
  const Eigen::Vector3d ba(0.02, 0.01, -0.03);
  const Eigen::Vector3d bg(0.001, -0.002, 0.003);
  const Preintegration p = integrate(s, ba, bg);
  NavState si;
  si.q_w_b = expQuaternion(Eigen::Vector3d(0.3, -0.2, 1.0));
  si.p_w_b = Eigen::Vector3d(1.0, 2.0, 0.5);
  si.v_w_b = Eigen::Vector3d(0.4, -0.1, 0.2);
  si.accel_bias = ba;
  si.gyro_bias = bg;
  const Eigen::Vector3d g = gravityVector();
  const NavState sj = p.predict(si, g);
  EXPECT_LT(p.residual(si, sj, g).norm(), 1e-12);
  NavState sj_moved = sj;
  sj_moved.p_w_b.x() += 0.01;
  EXPECT_NEAR(p.residual(si, sj_moved, g).segment<3>(kP).norm(), 0.01, 1e-12);
}

TEST(Preintegration, RefusesBadSamplesWithoutIntegratingThem) {
  Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  const Eigen::Vector3d g(0, 0, 9.81);
  ASSERT_EQ(p.add({0, Eigen::Vector3d::Zero(), g}), ImuSampleStatus::ok);
  ASSERT_EQ(p.add({kDt200Hz, Eigen::Vector3d::Zero(), g}), ImuSampleStatus::ok);
  const Eigen::Vector3d dv = p.deltaV();
  EXPECT_EQ(p.add({kDt200Hz, Eigen::Vector3d::Zero(), g}), ImuSampleStatus::duplicate);
  EXPECT_EQ(p.add({kDt200Hz / 2, Eigen::Vector3d::Zero(), g}), ImuSampleStatus::out_of_order);
  EXPECT_EQ(p.add({2 * kDt200Hz, Eigen::Vector3d(NAN, 0, 0), g}), ImuSampleStatus::non_finite);
  EXPECT_EQ(p.add({2 * kDt200Hz, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, INFINITY, 0)}),
            ImuSampleStatus::non_finite);
  EXPECT_EQ(p.add({kDt200Hz + 200'000'000, Eigen::Vector3d::Zero(), g}), ImuSampleStatus::gap_too_large);
  EXPECT_EQ(p.numSamples(), 2u);
  EXPECT_EQ(p.deltaV(), dv);
  const ImuSample prev{kDt200Hz, Eigen::Vector3d::Zero(), g};
  const ImuSample bad{kDt200Hz / 2, Eigen::Vector3d::Zero(), g};
  const std::string msg = describeImuProblem(ImuSampleStatus::out_of_order, bad, &prev);
  EXPECT_NE(msg.find("t_ns=2500000"), std::string::npos) << msg;
  EXPECT_NE(msg.find("goes back"), std::string::npos) << msg;
  EXPECT_THROW(Preintegration(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{0.0, 1, 1, 1}), ConfigError);
}

TEST(Preintegration, AGapStepCarriesTheUncertaintyOfTheMissingMotion) {
  // 2 s of the wiggly motion with no samples in (0.5 s, 0.8 s): the mid-point step across the
  // hole draws a straight line between its ends. Against the preintegration of every sample,
  // that line is wrong by ~0.1 m/s and a few degrees; the gap covariance must cover the error
  // (Mahalanobis distance of the 9-d [δp, δθ, δv] within its 99.9 % bound), the sensor noise
  // alone must not (it says millimetres).
  const std::vector<ImuSample> all = wigglyMotion(401, kDt200Hz);
  std::vector<ImuSample> holed;
  for (const ImuSample& s : all) {
    const double t = 1e-9 * static_cast<double>(s.t_ns);
    if (t <= 0.5 + 1e-9 || t >= 0.8 - 1e-9) holed.push_back(s);
  }
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const Preintegration full = integrate(all, zero, zero);
  PreintegrationOptions with_gap;
  with_gap.max_gap_s = 1.0;
  with_gap.gap_step_s = 0.03;
  PreintegrationOptions without_gap = with_gap;
  without_gap.gap_step_s = 0.0;
  Preintegration bridged(zero, zero, ImuNoise{}, with_gap);
  Preintegration naive(zero, zero, ImuNoise{}, without_gap);
  for (const ImuSample& s : holed) {
    ASSERT_EQ(bridged.add(s), ImuSampleStatus::ok);
    ASSERT_EQ(naive.add(s), ImuSampleStatus::ok);
  }
  EXPECT_NEAR(bridged.gapTime(), 0.3, 1e-9);
  EXPECT_EQ(naive.gapTime(), 0.0);
  EXPECT_NEAR(bridged.deltaTime(), full.deltaTime(), 1e-12);

  Eigen::Matrix<double, 9, 1> e;
  e.segment<3>(0) = bridged.deltaP() - full.deltaP();
  e.segment<3>(3) = logQuaternion(full.deltaQ().conjugate() * bridged.deltaQ());
  e.segment<3>(6) = bridged.deltaV() - full.deltaV();
  const auto mahalanobis = [&](const Preintegration& p) {
    const Eigen::Matrix<double, 9, 9> C = p.covariance().topLeftCorner<9, 9>();
    return e.dot(C.ldlt().solve(e));
  };
  std::printf("[ preint ] 0.3 s gap: |δp| %.4f m, |δθ| %.2f deg, |δv| %.4f m/s; Mahalanobis %.1f with the gap"
              " covariance, %.3g with the sensor noise alone\n",
              e.segment<3>(0).norm(), e.segment<3>(3).norm() * 180.0 / M_PI, e.segment<3>(6).norm(), mahalanobis(bridged),
              mahalanobis(naive));
  ASSERT_GT(e.segment<3>(6).norm(), 0.01) << "the hole must hide some motion for the test to mean anything";
  EXPECT_LT(mahalanobis(bridged), 27.9);  // χ²(9) at 99.9 %
  EXPECT_GT(mahalanobis(naive), 1e3);
  // The gap's own share: velocity variance ≥ (σ_a T)² per axis, rotation ≥ (σ_g T)².
  const Matrix15d& C = bridged.covariance();
  EXPECT_GT(C.block(kV, kV, 3, 3).trace(), 3.0 * std::pow(with_gap.gap_accel_std * 0.3, 2) * 0.9);
  EXPECT_GT(C.block(kR, kR, 3, 3).trace(), 3.0 * std::pow(with_gap.gap_gyro_std * 0.3, 2) * 0.9);
  // Repropagation keeps the gap.
  bridged.repropagate(zero, zero);
  EXPECT_NEAR(bridged.gapTime(), 0.3, 1e-9);
  EXPECT_LT(mahalanobis(bridged), 27.9);
  PreintegrationOptions bad = with_gap;
  bad.gap_step_s = -1.0;
  EXPECT_THROW(bad.validate(), ConfigError);
}

// Real data: EuRoC V1_01 (ADIS16448 at 200 Hz, Vicon at 20 Hz in the body frame). Over
// windows of 1 s the preintegrated rotation must match the Vicon relative rotation.
TEST(Preintegration, RealEurocRotationsMatchVicon) {
  RGBDVIO_REQUIRE_SHARED("data/euroc-v1_01-clip/imu0/data.csv");
  const std::vector<ImuSample> imu = readEurocImuCsv(sharedPath("data/euroc-v1_01-clip/imu0/data.csv"));
  const Trajectory gt = readTumTrajectory(sharedPath("data/euroc-v1_01-clip/groundtruth.tum"));
  ASSERT_GT(gt.size(), 1000u);

  // Rotation of the body at time t from the 20 Hz Vicon track (slerp between neighbours).
  const auto gtRotation = [&](int64_t t) {
    const auto it =
        std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, int64_t v) { return p.t_ns < v; });
    const StampedPose& b = *it;
    const StampedPose& a = *(it - 1);
    const double s = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    return interpolate(a.T_w_b, b.T_w_b, s).rotation();
  };
  const auto windowSamples = [&](int64_t t0, int64_t t1) {
    std::vector<ImuSample> w;
    for (const ImuSample& s : imu) {
      if (s.t_ns >= t0 && s.t_ns <= t1) w.push_back(s);
    }
    return w;
  };
  const auto rotationError = [&](const std::vector<ImuSample>& w, const Eigen::Vector3d& bg) {
    const Preintegration p = integrate(w, Eigen::Vector3d::Zero(), bg);
    const Eigen::Quaterniond dq_gt = gtRotation(w.front().t_ns).conjugate() * gtRotation(w.back().t_ns);
    return logQuaternion(dq_gt.conjugate() * p.deltaQ());
  };

  // The gyro bias is not known a priori: estimate it from the first 20 s (Gauss-Newton on
  // the rotation residuals of 1 s windows, with dR_dBg), then test on the next 100 s.
  const int64_t t_start = gt.front().t_ns + 500'000'000;
  const int64_t one_s = 1'000'000'000;
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
  for (int it = 0; it < 3; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int64_t t0 = t_start; t0 + one_s < t_start + 20 * one_s; t0 += one_s) {
      const std::vector<ImuSample> w = windowSamples(t0, t0 + one_s);
      const Preintegration p = integrate(w, Eigen::Vector3d::Zero(), bg);
      const Eigen::Vector3d r = rotationError(w, bg);
      const Eigen::Matrix3d J = p.dR_dBg();
      H += J.transpose() * J;
      b += J.transpose() * r;
    }
    bg -= H.ldlt().solve(b);
  }
  // EuRoC V1_01's gyro bias is of the order of 0.1 rad/s at most.
  EXPECT_LT(bg.norm(), 0.15) << bg.transpose();

  std::vector<double> errors_deg;
  for (int64_t t0 = t_start + 20 * one_s; t0 + one_s < t_start + 120 * one_s; t0 += one_s) {
    errors_deg.push_back(rotationError(windowSamples(t0, t0 + one_s), bg).norm() * 180.0 / M_PI);
  }
  ASSERT_GT(errors_deg.size(), 90u);
  std::sort(errors_deg.begin(), errors_deg.end());
  const double median = errors_deg[errors_deg.size() / 2];
  const double p95 = errors_deg[errors_deg.size() * 95 / 100];
  // Budget per 1 s window: gyro white noise 1.7e-4 rad/√s → 0.01°, residual bias drift
  // ~2e-3 rad/s → 0.1°, Vicon orientation noise and the ~ms Vicon-IMU offset at rates up to
  // 1 rad/s → a few 0.1°. Median below 0.3°, 95th percentile below 0.6°
  // (measured here: 0.11° and 0.22°).
  std::cout << "EuRoC 1 s windows: median " << median << " deg, p95 " << p95 << " deg, bias " << bg.transpose() << "\n";
  EXPECT_LT(median, 0.3);
  EXPECT_LT(p95, 0.6);
}
