// Trajectory evaluation: association, Umeyama alignment, ATE and RPE on constructed cases
// whose answers are known by hand, and the report writers.
#include <rgbdvio/error.h>
#include <rgbdvio/eval/alignment.h>
#include <rgbdvio/eval/association.h>
#include <rgbdvio/eval/comparison.h>
#include <rgbdvio/eval/oracle_tracks.h>
#include <rgbdvio/eval/report.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/geometry/so3.h>

#include <gtest/gtest.h>

#include "test_helpers.h"
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "shared_data.h"

namespace rgbdvio {
namespace {
using test::kPi;
using test::stampedPose;


/// A 3-D wandering trajectory at 10 Hz (not planar, so every alignment is unique).
Trajectory wanderingTrajectory(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.02);
  Trajectory traj;
  for (int i = 0; i < n; ++i) {
    const double t = 0.1 * i;
    const Eigen::Vector3d p(2.0 * std::cos(0.3 * t), 1.5 * std::sin(0.5 * t), 0.4 * std::sin(0.9 * t) + 0.05 * t);
    const Eigen::Vector3d phi(0.2 * std::sin(0.4 * t) + noise(rng), 0.1 * std::cos(0.3 * t) + noise(rng), 0.6 * t);
    traj.push_back(stampedPose(static_cast<int64_t>(i) * 100000000, p, expQuaternion(phi)));
  }
  return traj;
}

Transform someRigidTransform() {
  return Transform(expQuaternion(Eigen::Vector3d(0.3, -1.1, 2.0)), Eigen::Vector3d(4.0, -2.5, 1.25));
}

Trajectory transformed(const Trajectory& traj, const Transform& T) {
  Trajectory out = traj;
  for (StampedPose& s : out) s.T_w_b = T * s.T_w_b;
  return out;
}

// ---- association ------------------------------------------------------------------------

TEST(OracleTracks, ReplacesTracksByTheTrueProjectionsOfTheirFirstPoint) {
  const PinholeCamera camera(640, 480, 500.0, 500.0, 320.0, 240.0);
  Trajectory gt(2);
  gt[0].t_ns = 0;
  gt[1].t_ns = 1'000'000'000;
  gt[1].T_w_b = Transform(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_THROW(OracleTracks(Trajectory(1), camera, Transform()), InputError);
  OracleTracks oracle(gt, camera, Transform());

  const auto feature = [&](uint64_t id, int length, const Eigen::Vector2d& xy, double depth) {
    TrackedFeature f;
    f.id = id;
    f.track_length = length;
    f.xy = xy;
    f.uv = camera.normalizedToPixel(xy);
    f.depth_m = depth;
    return f;
  };
  FrameFeatures first;
  first.features = {feature(1, 1, {0.1, -0.05}, 2.0), feature(2, 1, {0.0, 0.0}, 0.0)};  // 2: no depth, no point
  oracle.apply(0, first);
  ASSERT_EQ(first.features.size(), 1u);
  EXPECT_EQ(first.num_with_depth, 1);

  // Half-way the camera is at x = 0.5 m: the point (0.2, −0.1, 2) is seen at (−0.15, −0.05), 2 m
  // away. The tracker's pixel was 1 px off in u and its depth read 0.1 m long, which the
  // statistics record.
  FrameFeatures later;
  const Eigen::Vector2d truth(-0.15, -0.05);
  later.features = {feature(1, 2, truth + Eigen::Vector2d(1.0 / 500.0, 0.0), 2.1)};
  oracle.apply(500'000'000, later);
  ASSERT_EQ(later.features.size(), 1u);
  EXPECT_LT((later.features[0].xy - truth).norm(), 1e-12);
  EXPECT_LT((later.features[0].uv - camera.normalizedToPixel(truth)).norm(), 1e-9);
  EXPECT_NEAR(later.features[0].depth_m, 2.0, 1e-12);
  ASSERT_FALSE(oracle.trackErrors().empty());
  ASSERT_EQ(oracle.trackErrors()[0].errors_px.size(), 1u);  // tracks 2 frames long
  EXPECT_NEAR(oracle.trackErrors()[0].errors_px[0], 1.0, 1e-4);
  ASSERT_EQ(oracle.trackErrors()[0].depth_errors_m.size(), 1u);
  EXPECT_NEAR(oracle.trackErrors()[0].depth_errors_m[0], 0.1, 1e-6);  // signed: the reading was long
  ASSERT_EQ(oracle.describeTrackErrors().size(), 1u);
  EXPECT_NE(oracle.describeTrackErrors()[0].find("median |error| 100.00 mm, mean +100.00 mm"), std::string::npos)
      << oracle.describeTrackErrors()[0];

  // A frame without a depth reading of the point adds a pixel error but no depth error.
  FrameFeatures no_reading;
  no_reading.features = {feature(1, 3, truth, 0.0)};
  oracle.apply(500'000'000, no_reading);
  ASSERT_EQ(no_reading.features.size(), 1u);
  EXPECT_EQ(no_reading.num_with_depth, 0);
  EXPECT_EQ(oracle.trackErrors()[1].errors_px.size(), 1u);  // tracks 3-4 frames long
  EXPECT_TRUE(oracle.trackErrors()[1].depth_errors_m.empty());

  FrameFeatures outside;  // after the ground truth ends: no true pose, no features
  outside.features = {feature(1, 3, truth, 2.0)};
  oracle.apply(2'000'000'000, outside);
  EXPECT_TRUE(outside.features.empty());
}

TEST(Association, AcceptsUpToToleranceAndUsesEachGroundTruthPoseOnce) {
  Trajectory gt;
  for (int i = 0; i < 6; ++i) gt.push_back(stampedPose(i * 100000000LL, Eigen::Vector3d::Zero()));  // 0, 0.1, ... 0.5 s
  Trajectory est;
  est.push_back(stampedPose(5000000, Eigen::Vector3d::Zero()));    // 5 ms after gt 0 → match
  est.push_back(stampedPose(125000000, Eigen::Vector3d::Zero()));  // 25 ms from gt 1 → rejected
  est.push_back(stampedPose(220000000, Eigen::Vector3d::Zero()));  // exactly 20 ms after gt 2 → accepted (≤)
  est.push_back(stampedPose(297000000, Eigen::Vector3d::Zero()));  // 3 ms before gt 3, but ...
  est.push_back(stampedPose(302000000, Eigen::Vector3d::Zero()));  // ... 2 ms after gt 3 wins it
  est.push_back(stampedPose(420000001, Eigen::Vector3d::Zero()));  // 20 ms + 1 ns → rejected
  est.push_back(stampedPose(480000000, Eigen::Vector3d::Zero()));  // exactly 20 ms before gt 5 → accepted
  const std::vector<PoseMatch> m = associate(gt, est, AssociationOptions{0.02});
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[0].gt_index, 0u);
  EXPECT_EQ(m[0].est_index, 0u);
  EXPECT_EQ(m[0].dt_ns, 5000000);
  EXPECT_EQ(m[1].gt_index, 2u);
  EXPECT_EQ(m[1].est_index, 2u);
  EXPECT_EQ(m[2].gt_index, 3u);
  EXPECT_EQ(m[2].est_index, 4u);
  EXPECT_EQ(m[2].dt_ns, 2000000);
  EXPECT_EQ(m[3].gt_index, 5u);
  EXPECT_EQ(m[3].est_index, 6u);
  EXPECT_EQ(m[3].dt_ns, -20000000);
  // A wider tolerance picks up the 25 ms and 20.000001 ms pairs too but still never reuses gt 3.
  const std::vector<PoseMatch> wide = associate(gt, est, AssociationOptions{0.03});
  ASSERT_EQ(wide.size(), 6u);  // + 125 ms ↔ gt 1 and 420 ms ↔ gt 4
  for (std::size_t k = 1; k < wide.size(); ++k) {
    EXPECT_LT(wide[k - 1].gt_index, wide[k].gt_index);
    EXPECT_LT(wide[k - 1].est_index, wide[k].est_index);
  }
}

TEST(Association, DropsACrossingPairSoThatMatchesStayInTimeOrder) {
  // gt at 0 and 10 ms, est at 11 and 15 ms, tolerance 20 ms: greedy takes 11↔10 (1 ms) first;
  // 15↔0 would cross it and is dropped.
  const Trajectory gt = {stampedPose(0, Eigen::Vector3d::Zero()), stampedPose(10000000, Eigen::Vector3d::Zero())};
  const Trajectory est = {stampedPose(11000000, Eigen::Vector3d::Zero()), stampedPose(15000000, Eigen::Vector3d::Zero())};
  const std::vector<PoseMatch> m = associate(gt, est, AssociationOptions{0.02});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].gt_index, 1u);
  EXPECT_EQ(m[0].est_index, 0u);
}

TEST(Association, RejectsABadTolerance) {
  EXPECT_THROW(AssociationOptions{-0.01}.validate(), ConfigError);
  EXPECT_THROW(AssociationOptions{std::nan("")}.validate(), ConfigError);
  EXPECT_NO_THROW(AssociationOptions{0.0}.validate());
}

// ---- Umeyama ----------------------------------------------------------------------------

std::vector<Eigen::Vector3d> positions(const Trajectory& traj) {
  std::vector<Eigen::Vector3d> p;
  for (const StampedPose& s : traj) p.push_back(s.T_w_b.translation());
  return p;
}

TEST(Umeyama, RecoversAKnownRotationAndTranslation) {
  const std::vector<Eigen::Vector3d> x_est = positions(wanderingTrajectory(50, 1));
  const Transform T = someRigidTransform();
  std::vector<Eigen::Vector3d> x_gt;
  for (const Eigen::Vector3d& x : x_est) x_gt.push_back(T * x);
  const Similarity3 S = umeyamaAlignment(x_est, x_gt, false);
  // Noise-free data: the closed form is exact up to rounding (1e-9 over a few metres).
  EXPECT_LT((S.R_gt_est - T.rotationMatrix()).norm(), 1e-9);
  EXPECT_LT((S.p_gt_est - T.translation()).norm(), 1e-9);
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_NEAR(S.R_gt_est.determinant(), 1.0, 1e-12);
}

TEST(Umeyama, RecoversAKnownScaleWithSim3AndKeepsUnitScaleWithSe3) {
  const std::vector<Eigen::Vector3d> x_est = positions(wanderingTrajectory(50, 2));
  const Transform T = someRigidTransform();
  const double s = 0.37;
  std::vector<Eigen::Vector3d> x_gt;
  for (const Eigen::Vector3d& x : x_est) x_gt.push_back(s * (T.rotationMatrix() * x) + T.translation());
  const Similarity3 S = umeyamaAlignment(x_est, x_gt, true);
  EXPECT_NEAR(S.scale, s, 1e-12);
  EXPECT_LT((S.R_gt_est - T.rotationMatrix()).norm(), 1e-9);
  EXPECT_LT((S.p_gt_est - T.translation()).norm(), 1e-9);
  for (std::size_t i = 0; i < x_est.size(); ++i) EXPECT_LT((S * x_est[i] - x_gt[i]).norm(), 1e-9);
  // Without scale the fit cannot be exact, and the scale stays 1.
  const Similarity3 R = umeyamaAlignment(x_est, x_gt, false);
  EXPECT_EQ(R.scale, 1.0);
  EXPECT_GT((R * x_est[0] - x_gt[0]).norm(), 1e-3);
}

TEST(Umeyama, ReturnsARotationNotAReflectionForMirroredPoints) {
  // Mirrored points (z → −z) of a 3-D set: the best reflection has det −1; the result must be a rotation.
  const std::vector<Eigen::Vector3d> x_est = positions(wanderingTrajectory(40, 3));
  std::vector<Eigen::Vector3d> x_gt;
  for (const Eigen::Vector3d& x : x_est) x_gt.emplace_back(x.x(), x.y(), -x.z());
  const Similarity3 S = umeyamaAlignment(x_est, x_gt, false);
  EXPECT_NEAR(S.R_gt_est.determinant(), 1.0, 1e-12);
  EXPECT_LT((S.R_gt_est * S.R_gt_est.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(Umeyama, RejectsTooFewMismatchedOrDegeneratePoints) {
  const std::vector<Eigen::Vector3d> three(3, Eigen::Vector3d(1, 2, 3));
  const std::vector<Eigen::Vector3d> two = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};
  EXPECT_THROW(umeyamaAlignment(two, two, false), InputError);
  EXPECT_THROW(umeyamaAlignment(three, two, false), InputError);
  EXPECT_THROW(umeyamaAlignment(three, three, false), InputError);  // no spread
  std::vector<Eigen::Vector3d> with_nan = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(),
                                           Eigen::Vector3d(std::nan(""), 0, 0)};
  EXPECT_THROW(umeyamaAlignment(with_nan, with_nan, false), InputError);
}

// ---- ATE --------------------------------------------------------------------------------

TEST(Ate, IsZeroForARigidTransformOfTheGroundTruth) {
  const Trajectory gt = wanderingTrajectory(120, 4);
  const Transform T = someRigidTransform();
  const Trajectory est = transformed(gt, T);
  const EvaluationResult r = evaluateTrajectory(gt, est);
  EXPECT_EQ(r.ate.matched, gt.size());
  // Rounding only: positions of a few metres, 1e-9 m.
  EXPECT_LT(r.ate.position_m.rmse, 1e-9);
  EXPECT_LT(r.ate.position_m.max, 1e-9);
  EXPECT_LT((r.ate.alignment.R_gt_est - T.inverse().rotationMatrix()).norm(), 1e-9);
  EXPECT_LT(r.rpe_m.translation_m.max, 1e-9);
  EXPECT_LT(r.rpe_s.rotation_deg.max, 1e-6);
}

TEST(Ate, IsInvariantToARigidTransformOfTheEstimate) {
  const Trajectory gt = wanderingTrajectory(150, 5);
  Trajectory est = gt;
  std::mt19937 rng(55);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (StampedPose& s : est) s.T_w_b.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  for (bool sim3 : {false, true}) {
    EvaluationOptions o;
    o.sim3 = sim3;
    const EvaluationResult a = evaluateTrajectory(gt, est, o);
    const EvaluationResult b = evaluateTrajectory(gt, transformed(est, someRigidTransform()), o);
    EXPECT_GT(a.ate.position_m.rmse, 0.03);  // the noise is really there (σ√3 ≈ 0.087 m)
    EXPECT_NEAR(a.ate.position_m.rmse, b.ate.position_m.rmse, 1e-9);
    EXPECT_NEAR(a.ate.position_m.max, b.ate.position_m.max, 1e-9);
    EXPECT_NEAR(a.rpe_m.translation_m.rmse, b.rpe_m.translation_m.rmse, 1e-9);
  }
}

TEST(Ate, MatchesAHandComputedCase) {
  // Ground truth: an inner square (±1, ±1, 0) then an outer one (±2, ±2, 0), in this order:
  // (1,1) (1,−1) (−1,−1) (−1,1), then ×2. The estimate lifts the corners by z = +a,−a,+a,−a
  // (inner) and +b,−b,+b,−b (outer), then is moved by a rigid transform. For these offsets
  // Σ z = Σ x z = Σ y z = 0, so the centroids agree and Σ = (1/n) Σ y_gt y_estᵀ (before the
  // transform) is diag(5, 5, 0): the best alignment undoes the transform and nothing else, and
  // the errors are exactly a (4×) and b (4×).
  const double a = 0.1;
  const double b = 0.3;
  const Eigen::Vector2d corners[4] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};
  const Transform T = someRigidTransform();
  Trajectory gt;
  Trajectory est;
  for (int k = 0; k < 8; ++k) {
    const double r = k < 4 ? 1.0 : 2.0;
    const double z = (k < 4 ? a : b) * (k % 2 == 0 ? 1.0 : -1.0);
    const Eigen::Vector3d p(r * corners[k % 4].x(), r * corners[k % 4].y(), 0.0);
    gt.push_back(stampedPose(k * 250000000LL, p));
    est.push_back(stampedPose(k * 250000000LL + 3000000, T * (p + Eigen::Vector3d(0, 0, z))));
  }
  const EvaluationResult res = evaluateTrajectory(gt, est);
  const ErrorStats& e = res.ate.position_m;
  EXPECT_EQ(res.ate.matched, 8u);
  EXPECT_NEAR(e.rmse, std::sqrt((a * a + b * b) / 2.0), 1e-12);
  EXPECT_NEAR(e.mean, (a + b) / 2.0, 1e-12);
  EXPECT_NEAR(e.median, (a + b) / 2.0, 1e-12);  // even count: mean of the two middle values
  EXPECT_NEAR(e.std, (b - a) / 2.0, 1e-12);
  EXPECT_NEAR(e.min, a, 1e-12);
  EXPECT_NEAR(e.max, b, 1e-12);
  // Path: 3 inner sides of 2 m, (−1,1)→(2,2) = √10, 3 outer sides of 4 m.
  const double length = 6.0 + std::sqrt(10.0) + 12.0;
  EXPECT_NEAR(res.ate.gt_length_m, length, 1e-12);
  EXPECT_NEAR(res.ate.rmse_percent_of_length, 100.0 * e.rmse / length, 1e-12);
  EXPECT_NEAR(res.ate.duration_s, 1.75, 1e-12);
}

TEST(Ate, GravityDirectionIsTheAlignmentRotationOfMinusZ) {
  // The estimate's z axis (up) is the ground truth's x axis, so gravity (−z_est) is −x_gt.
  Similarity3 S;
  S.R_gt_est = expSO3(Eigen::Vector3d(0.0, kPi / 2.0, 0.0));  // z_est → x_gt
  const Eigen::Vector3d g = gravityInGroundTruthFrame(S);
  EXPECT_LT((g - Eigen::Vector3d(-1.0, 0.0, 0.0)).norm(), 1e-12);
}

// ---- RPE --------------------------------------------------------------------------------

TEST(Rpe, TranslationErrorIsExactOnAScaledStraightLine) {
  // 1 m/s along x sampled every 0.125 s (binary-exact steps of 0.125 m); the estimate covers
  // 1.1 m per metre. Segments of 1 m, evo's rule: the first starts where the path reaches 1 m
  // (index 8) → pairs (8,16), (16,24), ..., (72,80), each 0.1 m off.
  Trajectory gt;
  Trajectory est;
  for (int i = 0; i <= 80; ++i) {
    const double x = 0.125 * i;
    gt.push_back(stampedPose(i * 125000000LL, Eigen::Vector3d(x, 0, 0)));
    est.push_back(stampedPose(i * 125000000LL, Eigen::Vector3d(1.1 * x, 0, 0)));
  }
  RpeResult r;
  ASSERT_TRUE(computeRpe(gt, est, RpeUnit::meters, 1.0, 1.0, &r));
  ASSERT_EQ(r.first.size(), 9u);
  for (std::size_t k = 0; k < r.first.size(); ++k) {
    EXPECT_EQ(r.first[k], 8 * k + 8);
    EXPECT_EQ(r.second[k], 8 * k + 16);
    EXPECT_NEAR(r.translation_errors_m[k], 0.1, 1e-12);
    EXPECT_NEAR(r.rotation_errors_deg[k], 0.0, 1e-12);
  }
  EXPECT_NEAR(r.translation_m.rmse, 0.1, 1e-12);
  // The Sim(3) scale multiplies the estimate's relative translations: 1/1.1 removes the error.
  ASSERT_TRUE(computeRpe(gt, est, RpeUnit::meters, 1.0, 1.0 / 1.1, &r));
  EXPECT_LT(r.translation_m.max, 1e-12);
  // A 2.5 m segment: pairs (20,40), (40,60), (60,80), each 0.25 m off.
  ASSERT_TRUE(computeRpe(gt, est, RpeUnit::meters, 2.5, 1.0, &r));
  ASSERT_EQ(r.first.size(), 3u);
  EXPECT_EQ(r.first[0], 20u);
  EXPECT_NEAR(r.translation_m.mean, 0.25, 1e-12);
  // 5 m: one pair (40,80); 5.5 m: the second segment cannot be completed, no pair.
  ASSERT_TRUE(computeRpe(gt, est, RpeUnit::meters, 5.0, 1.0, &r));
  EXPECT_EQ(r.first.size(), 1u);
  EXPECT_FALSE(computeRpe(gt, est, RpeUnit::meters, 5.5, 1.0, &r));
}

TEST(Rpe, RotationErrorIsExactForAConstantYawDriftOverTime) {
  // Same line, 10 Hz, 1 m/s; the estimate's orientation drifts at ω = 0.1 rad/s about z while its
  // positions are exact. Over 1 s: E = (I, d)⁻¹ (Rz(ω), Rz(−ω t_i) d) gives rotation error ω
  // and translation |Rz(−ω t_i) d − d| = 2 |d| sin(ω t_i / 2) with d = (1, 0, 0).
  const double omega = 0.1;
  Trajectory gt;
  Trajectory est;
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 * i;
    gt.push_back(stampedPose(i * 100000000LL, Eigen::Vector3d(t, 0, 0)));
    est.push_back(stampedPose(i * 100000000LL, Eigen::Vector3d(t, 0, 0), expQuaternion(Eigen::Vector3d(0, 0, omega * t))));
  }
  RpeResult r;
  ASSERT_TRUE(computeRpe(gt, est, RpeUnit::seconds, 1.0, 1.0, &r));
  ASSERT_EQ(r.first.size(), 5u);  // (0,10), (10,20), ..., (40,50): integer-ns stamps, exact
  for (std::size_t k = 0; k < r.first.size(); ++k) {
    const double t_i = 0.1 * static_cast<double>(r.first[k]);
    EXPECT_EQ(r.second[k], r.first[k] + 10);
    EXPECT_NEAR(r.rotation_errors_deg[k], omega * 180.0 / kPi, 1e-9);
    EXPECT_NEAR(r.translation_errors_m[k], 2.0 * std::sin(omega * t_i / 2.0), 1e-12);
  }
}

TEST(Rpe, RejectsBadArguments) {
  const Trajectory gt = wanderingTrajectory(10, 6);
  RpeResult r;
  EXPECT_THROW(computeRpe(gt, gt, RpeUnit::meters, 0.0, 1.0, &r), InputError);
  EXPECT_THROW(computeRpe(gt, Trajectory(gt.begin(), gt.begin() + 5), RpeUnit::meters, 1.0, 1.0, &r), InputError);
}

// ---- bad input --------------------------------------------------------------------------

TEST(Evaluation, ThrowsAClearErrorForEmptyNoOverlapOrTooFewMatches) {
  const Trajectory gt = wanderingTrajectory(30, 7);  // 0 … 2.9 s
  EXPECT_THROW(evaluateTrajectory(Trajectory(), gt), InputError);
  EXPECT_THROW(evaluateTrajectory(gt, Trajectory()), InputError);

  Trajectory late = gt;
  for (StampedPose& s : late) s.t_ns += 100000000000LL;  // +100 s
  try {
    evaluateTrajectory(gt, late);
    FAIL() << "no overlap must throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no time overlap"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[100.000, 102.900] s"), std::string::npos) << e.what();
  }

  // Overlapping but offset by 50 ms: nothing within 20 ms.
  Trajectory shifted = gt;
  for (StampedPose& s : shifted) s.t_ns += 50000000;
  try {
    evaluateTrajectory(gt, shifted);
    FAIL() << "no pose within tolerance must throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("within"), std::string::npos) << e.what();
  }

  const Trajectory two(gt.begin(), gt.begin() + 2);
  try {
    evaluateTrajectory(gt, two);
    FAIL() << "two matches must throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 2 pose pair(s)"), std::string::npos) << e.what();
  }

  EvaluationOptions bad;
  bad.association.max_diff_s = -1.0;
  EXPECT_THROW(evaluateTrajectory(gt, gt, bad), ConfigError);
}

TEST(Evaluation, ReadsFilesOfBothFormatsAndReportsUnreadableOnes) {
  const std::string dir = test::scratchDir("eval_formats");
  const Trajectory gt = wanderingTrajectory(40, 8);
  const Trajectory est = transformed(gt, someRigidTransform());
  writeTumTrajectory(dir + "/gt.tum", gt);
  writeVinsCsvTrajectory(dir + "/est.csv", est);
  TrajectoryFormat f_gt{};
  TrajectoryFormat f_est{};
  const EvaluationResult r =
      evaluateTrajectory(readTrajectory(dir + "/gt.tum", &f_gt), readTrajectory(dir + "/est.csv", &f_est));
  EXPECT_EQ(f_gt, TrajectoryFormat::tum);
  EXPECT_EQ(f_est, TrajectoryFormat::vins_csv);
  EXPECT_LT(r.ate.position_m.rmse, 1e-6);  // files keep 9 significant digits
  EXPECT_THROW(readTrajectory(dir + "/missing.tum"), DataError);
}

TEST(Evaluation, DetectsAndReadsTheEurocGroundTruthCsv) {
  // state_groundtruth_estimate0/data.csv: a '#' header, then t_ns, p, q (w x y z), v, b_w, b_a.
  const std::string dir = test::scratchDir("eval_euroc");
  const Trajectory gt = wanderingTrajectory(30, 10);
  std::ofstream out(dir + "/data.csv");
  out << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
         "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
         "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  out.precision(12);
  for (const StampedPose& s : gt) {
    NavState state;
    state.t_ns = s.t_ns;
    state.p_w_b = s.T_w_b.translation();
    state.q_w_b = s.T_w_b.rotation();
    state.v_w_b = Eigen::Vector3d(0.5, -0.25, 0.125);
    writeEurocStateRow(out, state);
    out << "\n";
  }
  out.close();
  TrajectoryFormat format{};
  const Trajectory read = readTrajectory(dir + "/data.csv", &format);
  EXPECT_EQ(format, TrajectoryFormat::euroc_csv);
  EXPECT_STREQ(trajectoryFormatName(format), "euroc_csv");
  ASSERT_EQ(read.size(), gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_EQ(read[i].t_ns, gt[i].t_ns);
    EXPECT_LT((read[i].T_w_b.translation() - gt[i].T_w_b.translation()).norm(), 1e-9);  // 12 digits written
    EXPECT_LT(read[i].T_w_b.rotation().angularDistance(gt[i].T_w_b.rotation()), 1e-9);
    EXPECT_NEAR(read[i].v_w_b.x(), 0.5, 1e-12);
  }
  // A VINS csv (11 fields) is still read as such.
  writeVinsCsvTrajectory(dir + "/vins.csv", gt);
  readTrajectory(dir + "/vins.csv", &format);
  EXPECT_EQ(format, TrajectoryFormat::vins_csv);
}

// ---- comparison of several estimates ----------------------------------------------------

/// Two circles (radius 1 m, then 2 m, 40 poses each, z = 0, 10 Hz) and an estimate of them
/// lifted by z = +a, −a, … on the inner and +b, −b, … on the outer circle, then moved by a rigid
/// transform. With an even count per circle Σz = Σxz = Σyz = 0, so (as in
/// Ate.MatchesAHandComputedCase) the best alignment undoes the transform and nothing else:
/// the errors are exactly a and b and the ATE RMSE is √((a² + b²)/2).
void twoCircles(double a, double b, const Transform& T_est_gt, Trajectory* gt, Trajectory* est) {
  const int n = 40;
  for (int k = 0; k < 2 * n; ++k) {
    const double r = k < n ? 1.0 : 2.0;
    const double th = 2.0 * kPi * (k % n) / n;
    const double z = (k < n ? a : b) * (k % 2 == 0 ? 1.0 : -1.0);
    const Eigen::Vector3d p_gt(r * std::cos(th), r * std::sin(th), 0.0);
    const Eigen::Quaterniond q_gt = expQuaternion(Eigen::Vector3d(0.0, 0.0, th));
    gt->push_back(stampedPose(100000000000LL + k * 100000000LL, p_gt, q_gt));
    const Transform T_gt_b(q_gt, p_gt + Eigen::Vector3d(0.0, 0.0, z));
    const Transform T_est_b = T_est_gt * T_gt_b;
    est->push_back(stampedPose(100000000000LL + k * 100000000LL + 3000000, T_est_b.translation(), T_est_b.rotation()));
  }
}

TEST(Comparison, ScoresTwoEstimatesOfOneGroundTruthWithTheirKnownAte) {
  const std::string dir = test::scratchDir("eval_compare");
  const double a = 0.1;
  const double b = 0.3;
  Trajectory gt;
  Trajectory est_offset;
  twoCircles(a, b, someRigidTransform(), &gt, &est_offset);
  Trajectory unused;
  Trajectory est_rigid;
  twoCircles(0.0, 0.0, someRigidTransform().inverse(), &unused, &est_rigid);
  writeTumTrajectory(dir + "/gt.tum", gt);
  writeVinsCsvTrajectory(dir + "/rigid.csv", est_rigid);
  writeTumTrajectory(dir + "/offset.tum", est_offset);

  const Trajectory gt_read = readTrajectory(dir + "/gt.tum");
  const ComparedEstimate rigid = evaluateEstimateFile(gt_read, dir + "/gt.tum", dir + "/rigid.csv", "rigid");
  const ComparedEstimate offset = evaluateEstimateFile(gt_read, dir + "/gt.tum", dir + "/offset.tum", "offset");
  ASSERT_TRUE(rigid.scored) << rigid.error;
  ASSERT_TRUE(offset.scored) << offset.error;
  EXPECT_EQ(rigid.format, "vins_csv");
  EXPECT_EQ(offset.format, "tum");
  EXPECT_EQ(rigid.poses, 80u);
  EXPECT_EQ(rigid.result.ate.matched, 80u);
  EXPECT_EQ(offset.result.ate.matched, 80u);
  // The files keep 9 decimals, so the positions are exact to ~1e-9 m.
  EXPECT_LT(rigid.result.ate.position_m.rmse, 1e-7);
  EXPECT_NEAR(offset.result.ate.position_m.rmse, std::sqrt((a * a + b * b) / 2.0), 1e-7);
  EXPECT_NEAR(offset.result.ate.position_m.min, a, 1e-7);
  EXPECT_NEAR(offset.result.ate.position_m.max, b, 1e-7);
  // Each estimate is aligned on its own: the two alignments are different transforms.
  EXPECT_GT((rigid.result.ate.alignment.p_gt_est - offset.result.ate.alignment.p_gt_est).norm(), 1.0);
}

TEST(Comparison, AnEstimateThatCannotBeScoredIsKeptWithItsFileNamed) {
  const std::string dir = test::scratchDir("eval_compare_bad");
  Trajectory gt;
  Trajectory est;
  twoCircles(0.1, 0.3, someRigidTransform(), &gt, &est);
  for (StampedPose& s : est) s.t_ns += 1000000000000LL;  // 1000 s later: no overlap
  writeTumTrajectory(dir + "/late.tum", est);
  test::writeFile(dir + "/bad.csv", "123,1,2\n");

  const ComparedEstimate missing = evaluateEstimateFile(gt, "gt.tum", dir + "/missing.tum", "m");
  EXPECT_FALSE(missing.scored);
  EXPECT_NE(missing.error.find(dir + "/missing.tum: cannot open"), std::string::npos) << missing.error;
  const ComparedEstimate bad = evaluateEstimateFile(gt, "gt.tum", dir + "/bad.csv", "b");
  EXPECT_FALSE(bad.scored);
  EXPECT_NE(bad.error.find(dir + "/bad.csv:1:"), std::string::npos) << bad.error;
  const ComparedEstimate late = evaluateEstimateFile(gt, "gt.tum", dir + "/late.tum", "l");
  EXPECT_FALSE(late.scored);
  EXPECT_EQ(late.poses, 80u);
  EXPECT_NE(late.error.find("evaluating " + dir + "/late.tum against gt.tum: no time overlap"), std::string::npos)
      << late.error;
  // A bad option is the caller's error, not the estimate's.
  EvaluationOptions bad_options;
  bad_options.association.max_diff_s = -1.0;
  EXPECT_THROW(evaluateEstimateFile(gt, "gt.tum", dir + "/late.tum", "l", bad_options), ConfigError);
}

TEST(Comparison, DefaultLabelIsTheFileNameWithoutFolderAndExtension) {
  EXPECT_EQ(fileStem("peers/vins-rgbd/lab_simple1.csv"), "lab_simple1");
  EXPECT_EQ(fileStem("run.2.tum"), "run.2");
  EXPECT_EQ(fileStem("/tmp/noext"), "noext");
  EXPECT_EQ(fileStem(".hidden"), ".hidden");
}

TEST(Comparison, MarkdownTableHasARowPerEstimateWithItsFigures) {
  Trajectory gt;
  Trajectory est;
  twoCircles(0.1, 0.3, someRigidTransform(), &gt, &est);
  ComparedEstimate offset;
  offset.label = "vins|rgbd";
  offset.scored = true;
  offset.result = evaluateTrajectory(gt, est);
  ComparedEstimate failed;
  failed.label = "broken";
  std::vector<ComparedEstimate> rows = {offset, failed};

  const AteResult& a = offset.result.ate;
  char expected_row[256];
  std::snprintf(expected_row, sizeof(expected_row),
                "| vins\\|rgbd | 0.224 | %.2f | %.2f | %.3f | %.2f | %.3f | %.2f | 80 | 7.9 |",
                a.rmse_percent_of_length, a.gt_length_m, offset.result.rpe_m.translation_m.rmse,
                offset.result.rpe_m.rotation_deg.rmse, offset.result.rpe_s.translation_m.rmse,
                offset.result.rpe_s.rotation_deg.rmse);
  std::istringstream table(comparisonMarkdown(rows, EvaluationOptions()));
  std::vector<std::string> lines;
  for (std::string line; std::getline(table, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0],
            "| estimate | ATE RMSE [m] | ATE [% of GT length] | GT length [m] | RPE/1 m [m] | RPE/1 m [deg] | "
            "RPE/1 s [m] | RPE/1 s [deg] | matched poses | duration [s] |");
  EXPECT_EQ(lines[1], "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  EXPECT_EQ(lines[2], expected_row);
  EXPECT_EQ(lines[3], "| broken | failed | – | – | – | – | – | – | – | – |");
  // 39 chords 2 r sin(π/40) on each circle and the step from the last inner pose to (2, 0).
  const double step = (Eigen::Vector2d(2.0, 0.0) - Eigen::Vector2d(std::cos(kPi / 20.0), -std::sin(kPi / 20.0))).norm();
  EXPECT_NEAR(a.gt_length_m, 39.0 * 2.0 * std::sin(kPi / 40.0) * 3.0 + step, 1e-9);

  // A disabled RPE mode drops its columns; a segment longer than the path shows "–".
  EvaluationOptions options;
  options.rpe_delta_s = 0.0;
  options.rpe_delta_m = 100.0;
  offset.result = evaluateTrajectory(gt, est, options);
  rows = {offset};
  const std::string short_table = comparisonMarkdown(rows, options);
  EXPECT_EQ(short_table.substr(0, short_table.find('\n')),
            "| estimate | ATE RMSE [m] | ATE [% of GT length] | GT length [m] | RPE/100 m [m] | RPE/100 m [deg] | "
            "matched poses | duration [s] |");
  EXPECT_NE(short_table.find("| 19.38 | – | – | 80 | 7.9 |"), std::string::npos) << short_table;
}

TEST(Comparison, PlotOfEveryEstimateIsAReadablePng) {
  Trajectory gt;
  Trajectory est;
  twoCircles(0.1, 0.3, someRigidTransform(), &gt, &est);
  ComparedEstimate offset;
  offset.label = "offset";
  offset.scored = true;
  offset.result = evaluateTrajectory(gt, est);
  ComparedEstimate failed;
  failed.label = "broken";
  const std::vector<ComparedEstimate> rows = {offset, failed};
  EvaluationInfo info;
  info.gt_path = "gt.tum";
  const std::string dir = test::scratchDir("eval_compare_plot");
  writeComparisonPlot(dir + "/compare.png", gt, rows, info);
  const cv::Mat img = cv::imread(dir + "/compare.png");
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1200);
  writeComparisonPlot(dir + "/none.png", gt, {failed}, info);  // nothing scored: the ground truth alone
  EXPECT_FALSE(cv::imread(dir + "/none.png").empty());
  EXPECT_THROW(writeComparisonPlot(dir + "/no/such/folder/plot.png", gt, rows, info), DataError);
  EXPECT_THROW(writeComparisonPlot(dir + "/empty.png", Trajectory(), rows, info), InputError);
  info.plot_axes[1] = 0;
  EXPECT_THROW(writeComparisonPlot(dir + "/axes.png", gt, rows, info), InputError);
}

// ---- report -----------------------------------------------------------------------------

TEST(Report, JsonHoldsThePrintedFiguresAndThePlotIsAReadablePng) {
  const Trajectory gt = wanderingTrajectory(200, 9);
  Trajectory est = transformed(gt, someRigidTransform());
  for (std::size_t i = 0; i < est.size(); ++i) est[i].T_w_b.translation() += Eigen::Vector3d(0.001 * i, 0, 0);
  const EvaluationResult r = evaluateTrajectory(gt, est);
  EvaluationInfo info;
  info.gt_path = "dir/gt \"quoted\".tum";
  info.est_path = "est.csv";
  info.gt_format = "tum";
  info.est_format = "vins_csv";
  const std::string json = evaluationJson(r, info);
  char rmse[64];
  std::snprintf(rmse, sizeof(rmse), "\"ate_rmse_m\": %.10g", r.ate.position_m.rmse);
  EXPECT_NE(json.find(rmse), std::string::npos) << json;
  EXPECT_NE(json.find("\"matched\": 200"), std::string::npos) << json;
  EXPECT_NE(json.find("\"length_m\": "), std::string::npos);
  EXPECT_NE(json.find("\"rpe_m\": {"), std::string::npos);
  EXPECT_NE(json.find("gt \\\"quoted\\\".tum"), std::string::npos) << json;  // escaped quotes
  EXPECT_NE(evaluationText(r, info).find("ATE rmse"), std::string::npos);

  const std::string dir = test::scratchDir("eval_report");
  writeEvaluationPlot(dir + "/plot.png", r, info);
  const cv::Mat img = cv::imread(dir + "/plot.png");
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1200);
  EXPECT_THROW(writeEvaluationPlot(dir + "/no/such/folder/plot.png", r, info), DataError);
  info.plot_axes[1] = 0;
  EXPECT_THROW(writeEvaluationPlot(dir + "/plot2.png", r, info), InputError);
}

}  // namespace
}  // namespace rgbdvio
