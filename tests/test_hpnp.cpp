// Two-view relative pose: HybridPnP (the paper's HPnP) and the EPnP baseline on synthetic
// problems: exact recovery, the minimal case, degenerate input, noise, outliers.
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/init/epnp_ransac.h>
#include <rgbdvio/init/hybrid_pnp.h>
#include <rgbdvio/init/two_view_synthesis.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace rgbdvio;

namespace {

constexpr double kRadPerDeg = M_PI / 180.0;

double rotationError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return logSO3(a.transpose() * b).norm();
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TwoViewSynthesisOptions noiseFree(int num_depth) {
  TwoViewSynthesisOptions o;
  o.num_depth = num_depth;
  return o;
}

HybridPnPOptions hpnpOptions() {
  HybridPnPOptions o;
  o.focal_length_px = 459.357;
  return o;
}

}  // namespace

TEST(HybridPnP, RecoversExactPoseFromNoiseFreeViews) {
  std::mt19937_64 rng(1);
  const HybridPnP solver(hpnpOptions());
  for (int trial = 0; trial < 10; ++trial) {
    const TwoViewProblem p = makeTwoViewProblem(noiseFree(20), rng);
    const RelativePoseResult r = solver.solve(p.correspondences);
    ASSERT_TRUE(r.ok) << r.message;
    // Noise-free data: the 5-point solution and the linear translation are exact up to
    // floating-point round-off (~1e-12 here); 1e-9 leaves room for conditioning.
    EXPECT_LT(rotationError(r.R_ji, p.R_ji), 1e-9) << "trial " << trial;
    EXPECT_LT((r.t_ji - p.t_ji).norm(), 1e-9) << "trial " << trial;
    EXPECT_EQ(r.num_inliers, static_cast<int>(p.correspondences.size()));
    EXPECT_EQ(r.num_depth_inliers, p.num_depth);
  }
}

TEST(HybridPnP, TwoDepthPointsSufficeForMetricTranslation) {
  std::mt19937_64 rng(2);
  const HybridPnP solver(hpnpOptions());
  for (int trial = 0; trial < 10; ++trial) {
    const TwoViewProblem p = makeTwoViewProblem(noiseFree(2), rng);
    ASSERT_EQ(p.num_depth, 2);
    const RelativePoseResult r = solver.solve(p.correspondences);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_LT(rotationError(r.R_ji, p.R_ji), 1e-9);
    EXPECT_LT((r.t_ji - p.t_ji).norm(), 1e-9);
    EXPECT_EQ(r.num_depth_inliers, 2);
  }
}

TEST(HybridPnP, FixedRotationVariantIsExactOnNoiseFreeViews) {
  std::mt19937_64 rng(3);
  HybridPnPOptions o = hpnpOptions();
  o.refine_rotation = false;  // the paper's eq. 3 alone: t refined, R kept from E
  const HybridPnP solver(o);
  const TwoViewProblem p = makeTwoViewProblem(noiseFree(3), rng);
  const RelativePoseResult r = solver.solve(p.correspondences);
  ASSERT_TRUE(r.ok) << r.message;
  // LM starts at the exact solution (zero cost) and must stay there.
  EXPECT_LT(rotationError(r.R_ji, p.R_ji), 1e-9);
  EXPECT_LT((r.t_ji - p.t_ji).norm(), 1e-9);
}

TEST(HybridPnP, OneDepthPointIsRefusedWithReason) {
  std::mt19937_64 rng(4);
  const HybridPnP solver(hpnpOptions());
  const TwoViewProblem p = makeTwoViewProblem(noiseFree(1), rng);
  const RelativePoseResult r = solver.solve(p.correspondences);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, RelativePoseFailure::too_few_depth_points) << r.message;
  EXPECT_FALSE(r.message.empty());
}

TEST(HybridPnP, PureRotationIsRefusedWithReason) {
  std::mt19937_64 rng(5);
  const HybridPnP solver(hpnpOptions());
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.05, -0.1, 0.08));
  TwoViewSynthesisOptions o = noiseFree(20);
  o.pixel_sigma_px = 0.2;  // a little noise, as a real pure rotation has
  const TwoViewProblem p = makeTwoViewProblem(o, R, Eigen::Vector3d::Zero(), rng);
  const RelativePoseResult r = solver.solve(p.correspondences);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, RelativePoseFailure::pure_rotation) << r.message;
}

TEST(HybridPnP, TranslationStepGivesZeroForPureRotationWithKnownRotation) {
  // The translation step alone, with the true rotation, is well posed for a pure rotation:
  // the depth points pin t to zero (this is what makes HPnP's scale independent of E).
  std::mt19937_64 rng(6);
  const HybridPnP solver(hpnpOptions());
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.05, -0.1, 0.08));
  const TwoViewProblem p = makeTwoViewProblem(noiseFree(5), R, Eigen::Vector3d::Zero(), rng);
  const RelativePoseResult r =
      solver.solveTranslation(p.correspondences, R, std::vector<uint8_t>(p.correspondences.size(), 1));
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_LT(r.t_ji.norm(), 1e-9);
}

TEST(HybridPnP, PointsCoplanarWithBaselineAreDegenerate) {
  // Every point in one plane through both camera centres: all of them lie on one epipolar
  // line in each image, and E is not determined.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), z(1.0, 5.0);
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.0, 0.1, 0.0));  // rotation about the plane normal
  const Eigen::Vector3d t(0.2, 0.0, 0.05);                           // centre of j in the plane y = 0
  std::vector<TwoViewCorrespondence> c;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d P(u(rng) * 2.0, 0.0, z(rng));
    const Eigen::Vector3d Pj = R * P + t;
    c.push_back({static_cast<uint64_t>(k), P.head<2>() / P.z(), Pj.head<2>() / Pj.z(), k < 10 ? P.z() : 0.0, 0.0});
  }
  const HybridPnP solver(hpnpOptions());
  const RelativePoseResult r = solver.solve(c);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, RelativePoseFailure::degenerate_configuration) << r.message;
}

TEST(HybridPnP, UnrelatedPointsFailRansacWithReason) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::vector<TwoViewCorrespondence> c;
  for (int k = 0; k < 60; ++k) {
    c.push_back({static_cast<uint64_t>(k), {u(rng), u(rng)}, {u(rng), u(rng)}, 2.0, 0.0});
  }
  HybridPnPOptions o = hpnpOptions();
  o.min_inliers = 15;  // a 5-point sample plus a few lucky points must not pass
  const RelativePoseResult r = HybridPnP(o).solve(c);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, RelativePoseFailure::ransac_failed) << r.message;
}

TEST(HybridPnP, TooFewCorrespondencesAreRefused) {
  std::mt19937_64 rng(9);
  TwoViewSynthesisOptions o = noiseFree(5);
  o.num_features = 6;
  const TwoViewProblem p = makeTwoViewProblem(o, rng);
  const RelativePoseResult r = HybridPnP(hpnpOptions()).solve(p.correspondences);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, RelativePoseFailure::too_few_correspondences);
}

TEST(HybridPnP, AccurateUnderRealisticNoiseWithFewDepthPoints) {
  std::mt19937_64 rng(10);
  const HybridPnP solver(hpnpOptions());
  for (int num_depth : {3, 20}) {
    std::vector<double> rot, trans;
    int failures = 0;
    for (int trial = 0; trial < 60; ++trial) {
      TwoViewSynthesisOptions o = noiseFree(num_depth);
      o.pixel_sigma_px = 1.0;
      o.depth_noise = true;
      const TwoViewProblem p = makeTwoViewProblem(o, rng);
      const RelativePoseResult r = solver.solve(p.correspondences);
      if (!r.ok) {
        ++failures;
        continue;
      }
      rot.push_back(rotationError(r.R_ji, p.R_ji) / kRadPerDeg);
      trans.push_back((r.t_ji - p.t_ji).norm() / p.t_ji.norm());
    }
    // With 1 px noise on ~100 points the essential-matrix rotation is good to a few tenths
    // of a degree; the translation's relative error is set by the depth noise (σ_z ≈ 1-3 cm
    // at 2-4 m) over 5-30 cm baselines. Bounds are ~2x the medians measured with this seed.
    EXPECT_LE(failures, 3) << "num_depth " << num_depth;
    EXPECT_LT(median(rot), 0.3) << "num_depth " << num_depth;
    EXPECT_LT(median(trans), num_depth == 3 ? 0.25 : 0.12) << "num_depth " << num_depth;
  }
}

TEST(HybridPnP, RejectsCorruptedDepthReadings) {
  std::mt19937_64 rng(11);
  TwoViewSynthesisOptions o = noiseFree(20);
  o.pixel_sigma_px = 0.5;
  o.depth_noise = true;
  int ok = 0;
  std::vector<double> trans;
  for (int trial = 0; trial < 30; ++trial) {
    TwoViewProblem p = makeTwoViewProblem(o, rng);
    // Three depth readings 50 % too far (a depth taken across an object edge).
    int corrupted = 0;
    for (auto& c : p.correspondences) {
      if (c.depth_i_m > 0.0 && corrupted < 3) {
        c.depth_i_m *= 1.5;
        ++corrupted;
      }
    }
    const RelativePoseResult r = HybridPnP(hpnpOptions()).solve(p.correspondences);
    if (!r.ok) continue;
    ++ok;
    trans.push_back((r.t_ji - p.t_ji).norm() / p.t_ji.norm());
  }
  EXPECT_GE(ok, 28);
  // The Cauchy loss and the 5σ rejection must keep the scale: without them the three bad
  // points bias the translation by tens of percent.
  EXPECT_LT(median(trans), 0.12);
}

TEST(HybridPnP, OptionsAreValidated) {
  HybridPnPOptions o;
  o.min_depth_points = 1;
  EXPECT_THROW(HybridPnP{o}, ConfigError);
  o = HybridPnPOptions{};
  o.focal_length_px = -1.0;
  EXPECT_THROW(HybridPnP{o}, ConfigError);
}

TEST(HybridPnP, NonFiniteInputThrows) {
  std::vector<TwoViewCorrespondence> c(10);
  c[3].xy_j.x() = std::nan("");
  EXPECT_THROW(HybridPnP().solve(c), InputError);
}

TEST(EpnpRansac, RecoversExactPoseFromNoiseFreeViews) {
  std::mt19937_64 rng(12);
  EpnpRansacOptions o;
  o.focal_length_px = 459.357;
  const EpnpRansac solver(o);
  for (int trial = 0; trial < 10; ++trial) {
    const TwoViewProblem p = makeTwoViewProblem(noiseFree(20), rng);
    const RelativePoseResult r = solver.solve(p.correspondences);
    ASSERT_TRUE(r.ok) << r.message;
    // EPnP followed by LM on exact 3D-2D data converges to round-off.
    EXPECT_LT(rotationError(r.R_ji, p.R_ji), 1e-9);
    EXPECT_LT((r.t_ji - p.t_ji).norm(), 1e-9);
    EXPECT_EQ(r.num_depth_inliers, 20);
    EXPECT_EQ(r.num_inliers, static_cast<int>(p.correspondences.size()));
  }
}

TEST(EpnpRansac, NeedsFourDepthPoints) {
  std::mt19937_64 rng(13);
  const TwoViewProblem p = makeTwoViewProblem(noiseFree(3), rng);
  const RelativePoseResult r = EpnpRansac().solve(p.correspondences);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, RelativePoseFailure::too_few_depth_points);
}

TEST(EpnpRansac, AccurateUnderRealisticNoiseWithManyDepthPoints) {
  std::mt19937_64 rng(14);
  EpnpRansacOptions eo;
  eo.focal_length_px = 459.357;
  const EpnpRansac solver(eo);
  std::vector<double> rot, trans;
  for (int trial = 0; trial < 60; ++trial) {
    TwoViewSynthesisOptions o = noiseFree(50);
    o.pixel_sigma_px = 1.0;
    o.depth_noise = true;
    const TwoViewProblem p = makeTwoViewProblem(o, rng);
    const RelativePoseResult r = solver.solve(p.correspondences);
    ASSERT_TRUE(r.ok) << r.message;
    rot.push_back(rotationError(r.R_ji, p.R_ji) / kRadPerDeg);
    trans.push_back((r.t_ji - p.t_ji).norm() / p.t_ji.norm());
  }
  // Bounds ~2x the medians measured with this seed (50 depth points: EPnP is at its best).
  EXPECT_LT(median(rot), 0.5);
  EXPECT_LT(median(trans), 0.15);
}

TEST(TwoView, MatchFramesPairsByIdAndRejectsDuplicates) {
  FrameObservations a = {{1, {0.1, 0.2}, 2.0}, {2, {0.3, 0.4}, 0.0}, {5, {0.0, 0.0}, 1.0}};
  FrameObservations b = {{5, {0.5, 0.5}, 0.0}, {1, {0.11, 0.21}, 2.1}};
  const auto c = matchFrames(a, b);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].id, 1u);
  EXPECT_DOUBLE_EQ(c[0].depth_j_m, 2.1);
  EXPECT_EQ(c[1].id, 5u);
  EXPECT_DOUBLE_EQ(c[1].depth_i_m, 1.0);
  b.push_back({1, {0.0, 0.0}, 0.0});
  EXPECT_THROW(matchFrames(a, b), InputError);
}

TEST(TwoView, DepthNoiseModelMatchesStructureCoreFit) {
  const DepthNoiseModel m;
  EXPECT_DOUBLE_EQ(m.sigmaDepth(0.5), 0.0007);
  EXPECT_NEAR(m.sigmaDepth(2.0), 0.00155816 * 4 - 0.00362021 * 2 + 0.00452812, 1e-15);
}
