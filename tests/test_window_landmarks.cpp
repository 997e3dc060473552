// The window's landmarks on their own: the depth policy's decisions per mode, the sliding
// window's moves (keyframes in, the oldest out with re-anchoring, triangulation), the outlier
// test's threshold in pixels and the track noise measured from the kept errors.
#include "window_test_scene.h"

#include <rgbdvio/estimator/depth_policy.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/outlier_rejection.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/factors/bearing_noise.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::feature;
using rgbdvio::test::kS;
using rgbdvio::test::makeFeatures;
using rgbdvio::test::project;
using rgbdvio::test::rotation;
using rgbdvio::test::stateAt;

namespace {

EstimatorOptions optionsFor(EstimatorMode mode) {
  EstimatorOptions o;
  o.mode = mode;
  return o;
}

Landmark landmarkWithDepth(double depth_m) {
  Landmark lm;
  lm.id = 1;
  LandmarkObservation o;
  o.keyframe_id = 0;
  o.depth_m = depth_m;
  lm.observations.push_back(o);
  return lm;
}

// A keyframe whose camera is at T_w_c (the body placed through T_b_c), with `features`.
Keyframe& addCameraKeyframe(SlidingWindow& w, const Transform& T_w_c, const Transform& T_b_c,
                            const std::vector<TrackedFeature>& features, int64_t t_ns) {
  const Transform T_w_b = T_w_c * T_b_c.inverse();
  return w.addKeyframe(makeFeatures(t_ns, features), t_ns, stateAt(T_w_b.translation(), T_w_b.rotation(), t_ns),
                       nullptr, 0.3, 5.0);
}

Transform camera(const Eigen::Vector3d& p, const Eigen::Vector3d& phi = Eigen::Vector3d::Zero()) {
  return Transform(rotation(phi), p);
}

}  // namespace

// ---- depth policy --------------------------------------------------------------------------

TEST(DepthPolicy, NearIsNearUseAndFarIsFarUseAtTheBoundary) {
  for (const EstimatorMode mode : {EstimatorMode::rgbdvio, EstimatorMode::epnp_init}) {
    EstimatorOptions o = optionsFor(mode);
    ASSERT_EQ(o.near_depth_use, DepthUse::fixed);
    ASSERT_EQ(o.far_depth_use, DepthUse::prior);
    ASSERT_EQ(o.near_depth_m, 3.0);
    const DepthPolicy p(o);
    EXPECT_EQ(p.use(0.4), DepthUse::fixed) << toString(mode);
    EXPECT_EQ(p.use(3.0), DepthUse::fixed) << toString(mode);  // the boundary is near
    EXPECT_EQ(p.use(std::nextafter(3.0, 4.0)), DepthUse::prior) << toString(mode);
    EXPECT_EQ(p.use(4.9), DepthUse::prior) << toString(mode);
    EXPECT_TRUE(p.readsDepth());
    // The uses and the split are the options', not built in.
    o.near_depth_use = DepthUse::prior;
    o.far_depth_use = DepthUse::ignore;
    o.near_depth_m = 1.5;
    const DepthPolicy q(o);
    EXPECT_EQ(q.use(1.5), DepthUse::prior);
    EXPECT_EQ(q.use(1.6), DepthUse::ignore);
  }
}

TEST(DepthPolicy, FixedDepthFixesEveryReadingAndNoDepthIgnoresThem) {
  const DepthPolicy fixed(optionsFor(EstimatorMode::fixed_depth));
  EXPECT_EQ(fixed.use(0.5), DepthUse::fixed);
  EXPECT_EQ(fixed.use(4.5), DepthUse::fixed);
  EXPECT_TRUE(fixed.readsDepth());
  const DepthPolicy none(optionsFor(EstimatorMode::no_depth));
  EXPECT_EQ(none.use(0.5), DepthUse::ignore);
  EXPECT_EQ(none.use(4.5), DepthUse::ignore);
  EXPECT_FALSE(none.readsDepth());
}

TEST(DepthPolicy, ApplySetsLambdaFromTheReadingAndTheScale) {
  const DepthPolicy p(optionsFor(EstimatorMode::rgbdvio));
  Landmark near = landmarkWithDepth(2.0);
  p.apply(near, 1.03);
  EXPECT_DOUBLE_EQ(near.inverse_depth, 1.03 / 2.0);
  EXPECT_EQ(near.state, LambdaState::fixed);
  EXPECT_FALSE(near.has_depth_prior);
  Landmark far = landmarkWithDepth(4.0);
  far.has_depth_prior = false;
  p.apply(far, 0.98);
  EXPECT_DOUBLE_EQ(far.inverse_depth, 0.98 / 4.0);
  EXPECT_EQ(far.state, LambdaState::free);
  EXPECT_TRUE(far.has_depth_prior);
  // no_depth: the reading is ignored, the landmark stays unknown.
  Landmark ignored = landmarkWithDepth(2.0);
  DepthPolicy(optionsFor(EstimatorMode::no_depth)).apply(ignored, 1.0);
  EXPECT_EQ(ignored.state, LambdaState::unknown);
  EXPECT_EQ(ignored.inverse_depth, 0.0);
  // fixed_depth: far readings are fixed too.
  Landmark far_fixed = landmarkWithDepth(4.5);
  DepthPolicy(optionsFor(EstimatorMode::fixed_depth)).apply(far_fixed, 1.0);
  EXPECT_EQ(far_fixed.state, LambdaState::fixed);
  EXPECT_DOUBLE_EQ(far_fixed.inverse_depth, 1.0 / 4.5);
}

TEST(DepthPolicy, NoReadingLeavesTheLandmarkUnknown) {
  const DepthPolicy p(optionsFor(EstimatorMode::rgbdvio));
  Landmark lm = landmarkWithDepth(0.0);
  lm.inverse_depth = 0.7;
  lm.has_depth_prior = true;
  p.apply(lm, 1.0);
  EXPECT_EQ(lm.state, LambdaState::unknown);
  EXPECT_EQ(lm.inverse_depth, 0.7);  // untouched
  EXPECT_FALSE(lm.has_depth_prior);  // but no prior without a reading
}

TEST(DepthPolicy, FixedBecomesPriorWhenTheDepthScaleIsEstimated) {
  EstimatorOptions o = optionsFor(EstimatorMode::rgbdvio);
  o.estimate_depth_scale = true;
  ASSERT_TRUE(o.depthScaleEstimated());
  const DepthPolicy p(o);
  EXPECT_EQ(p.use(1.0), DepthUse::fixed);  // the use as configured...
  Landmark lm = landmarkWithDepth(1.0);
  p.apply(lm, 1.02);
  EXPECT_EQ(lm.state, LambdaState::free);  // ...but a fixed λ could not follow s
  EXPECT_TRUE(lm.has_depth_prior);
  EXPECT_DOUBLE_EQ(lm.inverse_depth, 1.02);
  // fixed_depth never estimates the scale: its λ stays fixed.
  EstimatorOptions f = optionsFor(EstimatorMode::fixed_depth);
  f.estimate_depth_scale = true;
  ASSERT_FALSE(f.depthScaleEstimated());
  Landmark lf = landmarkWithDepth(1.0);
  DepthPolicy(f).apply(lf, 1.0);
  EXPECT_EQ(lf.state, LambdaState::fixed);
}

// ---- sliding window: keyframes in ------------------------------------------------------------

TEST(SlidingWindow, AddKeyframeDropsDepthOutsideTheRangeAndRecordsTdReference) {
  SlidingWindow w;
  const std::vector<TrackedFeature> features = {feature(10, {0.0, 0.0}, 0.29), feature(11, {0.1, 0.0}, 0.3),
                                                feature(12, {0.2, 0.0}, 5.0), feature(13, {0.3, 0.0}, 5.01),
                                                feature(14, {0.4, 0.0}, 0.0)};
  FrameFeatures f = makeFeatures(1 * kS, features);
  auto pre = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  Keyframe& k0 = w.addKeyframe(f, 1 * kS + 3'000'000, stateAt(Eigen::Vector3d(1, 2, 3)), pre, 0.3, 5.0);
  EXPECT_EQ(k0.id, 0u);
  EXPECT_EQ(k0.t_ns, 1 * kS + 3'000'000);
  EXPECT_DOUBLE_EQ(k0.td_reference_s, 0.003);
  EXPECT_EQ(k0.preint, nullptr);  // the first keyframe of the window has no IMU factor
  EXPECT_EQ(k0.state().p_w_b, Eigen::Vector3d(1, 2, 3));
  ASSERT_EQ(w.landmarks().size(), 5u);
  EXPECT_EQ(w.landmarks().find(10)->anchor().depth_m, 0.0);
  EXPECT_EQ(w.landmarks().find(11)->anchor().depth_m, 0.3);
  EXPECT_EQ(w.landmarks().find(12)->anchor().depth_m, 5.0);
  EXPECT_EQ(w.landmarks().find(13)->anchor().depth_m, 0.0);
  EXPECT_EQ(w.landmarks().find(14)->anchor().depth_m, 0.0);
  EXPECT_EQ(w.landmarks().find(12)->anchor().xy, Eigen::Vector2d(0.2, 0.0));
  f.t_ns = 2 * kS;
  Keyframe& k1 = w.addKeyframe(f, 2 * kS - 1'000'000, stateAt(Eigen::Vector3d::Zero()), pre, 0.3, 5.0);
  EXPECT_EQ(k1.id, 1u);
  EXPECT_DOUBLE_EQ(k1.td_reference_s, -0.001);
  EXPECT_EQ(k1.preint, pre);
  EXPECT_EQ(w.landmarks().find(12)->observations.size(), 2u);
  EXPECT_EQ(w.landmarks().find(12)->observations[1].keyframe_id, 1u);
  EXPECT_EQ(w.keyframeById(1), &k1);
  EXPECT_EQ(w.keyframeById(7), nullptr);
}

// ---- triangulation ---------------------------------------------------------------------------

namespace {

// A window of cameras at `centres` (identity rotation, T_b_c = sceneExtrinsic) observing
// point P without depth; returns the landmark (id 1).
struct TwoViewCase {
  SlidingWindow w;
  Transform T_b_c = test::sceneExtrinsic();
  Landmark* lm = nullptr;
};

void buildViews(TwoViewCase* c, const Eigen::Vector3d& P, const std::vector<Transform>& cameras,
                const std::vector<Eigen::Vector2d>& offsets = {}) {
  for (size_t k = 0; k < cameras.size(); ++k) {
    Eigen::Vector2d xy = project(cameras[k], P);
    if (k < offsets.size()) xy += offsets[k];
    addCameraKeyframe(c->w, cameras[k], c->T_b_c, {feature(1, xy)}, static_cast<int64_t>(k + 1) * kS);
  }
  c->lm = c->w.landmarks().find(1);
}

}  // namespace

TEST(SlidingWindow, IsOverfullBeyondItsSizeUnlessItsKeyframesSpanTooShortATime) {
  // Keyframes 0.1 s apart: four of them after the oldest span 0.3 s.
  SlidingWindow w;
  for (int k = 0; k < 5; ++k) {
    addCameraKeyframe(w, camera({0.01 * k, 0, 0}), Transform(), {feature(1, {0.0, 0.0})}, kS + k * kS / 10);
  }
  ASSERT_EQ(w.size(), 5u);
  EXPECT_NEAR(w.spanWithoutOldestS(), 0.3, 1e-9);
  EXPECT_FALSE(w.overfull(5, 0.0, 30));  // not beyond its size
  EXPECT_TRUE(w.overfull(4, 0.0, 30));   // no span asked: the size decides
  EXPECT_TRUE(w.overfull(4, 0.3, 30));   // the rest spans the 0.3 s asked
  EXPECT_FALSE(w.overfull(4, 0.5, 30));  // it would span less: the oldest stays
  EXPECT_TRUE(w.overfull(3, 0.5, 4));    // but never beyond max_keep
}

TEST(SlidingWindow, TriangulationRecoversTheDepthOfExactRays) {
  TwoViewCase c;
  const Transform c0 = camera({0.1, 0.2, 0.3}, {0.05, -0.1, 0.02});
  const Transform c1 = camera({0.6, 0.15, 0.4}, {0.0, -0.15, 0.05});
  const Eigen::Vector3d P = c0 * Eigen::Vector3d(0.3, -0.2, 4.0);
  buildViews(&c, P, {c0, c1});
  ASSERT_TRUE(c.w.triangulate(*c.lm, c.T_b_c));
  EXPECT_NEAR(c.lm->inverse_depth, 1.0 / 4.0, 1e-12);
  EXPECT_EQ(c.lm->state, LambdaState::free);
}

TEST(SlidingWindow, TriangulationNeedsTheMinimumParallax) {
  // A point 5 m ahead: a baseline b across the ray gives a parallax of about b/5 rad.
  const Eigen::Vector3d P(0.0, 0.0, 5.0);
  const auto attempt = [&](double baseline, const TriangulationLimits& limits) {
    TwoViewCase c;
    buildViews(&c, P, {camera({0, 0, 0}), camera({baseline, 0, 0})});
    const bool ok = c.w.triangulate(*c.lm, c.T_b_c, limits);
    if (!ok) {
      EXPECT_EQ(c.lm->state, LambdaState::unknown);
      EXPECT_EQ(c.lm->inverse_depth, 0.0);
    } else {
      EXPECT_NEAR(c.lm->inverse_depth, 0.2, 1e-12);
    }
    return ok;
  };
  EXPECT_FALSE(attempt(0.085, {}));  // 0.97°
  EXPECT_TRUE(attempt(0.090, {}));   // 1.03°
  TriangulationLimits loose;
  loose.min_parallax_deg = 0.5;
  EXPECT_TRUE(attempt(0.050, loose));   // 0.57°
  EXPECT_FALSE(attempt(0.040, loose));  // 0.46°
}

TEST(SlidingWindow, TriangulationRejectsDepthsOutsideTheLimits) {
  const auto attempt = [](double z, double baseline, const TriangulationLimits& limits) {
    TwoViewCase c;
    buildViews(&c, Eigen::Vector3d(0.0, 0.1, z), {camera({0, 0, 0}), camera({baseline, 0, 0})});
    return c.w.triangulate(*c.lm, c.T_b_c, limits);
  };
  TriangulationLimits limits;
  EXPECT_TRUE(attempt(8.0, 1.0, limits));
  limits.max_depth_m = 7.0;
  EXPECT_FALSE(attempt(8.0, 1.0, limits));
  EXPECT_TRUE(attempt(0.15, 0.05, TriangulationLimits{}));
  TriangulationLimits near_limit;
  near_limit.min_depth_m = 0.2;
  EXPECT_FALSE(attempt(0.15, 0.05, near_limit));
  EXPECT_FALSE(attempt(70.0, 5.0, TriangulationLimits{}));  // beyond the default 60 m
  EXPECT_TRUE(attempt(50.0, 5.0, TriangulationLimits{}));
}

TEST(SlidingWindow, TriangulationUsesTheWidestBaseline) {
  // Three views; the middle one (short baseline) is 4 px off, the widest exact.
  const Eigen::Vector3d P(0.2, -0.1, 3.0);
  const std::vector<Transform> cams = {camera({0, 0, 0}), camera({0.3, 0, 0}), camera({1.0, 0.1, 0})};
  const Eigen::Vector2d off(4.0 / test::kSceneFocal, 0.0);
  TwoViewCase c;
  buildViews(&c, P, cams, {Eigen::Vector2d::Zero(), off, Eigen::Vector2d::Zero()});
  ASSERT_TRUE(c.w.triangulate(*c.lm, c.T_b_c));
  EXPECT_NEAR(c.lm->inverse_depth, 1.0 / 3.0, 1e-12);
  // The short pair alone says something else: the choice matters.
  TwoViewCase short_pair;
  buildViews(&short_pair, P, {cams[0], cams[1]}, {Eigen::Vector2d::Zero(), off});
  ASSERT_TRUE(short_pair.w.triangulate(*short_pair.lm, short_pair.T_b_c));
  EXPECT_GT(std::abs(short_pair.lm->inverse_depth - 1.0 / 3.0), 0.01);
}

TEST(SlidingWindow, TriangulationRefusesRaysThatMeetBehindACamera) {
  // The second view's ray diverges from the first: the least-squares point lies behind.
  TwoViewCase c;
  const std::vector<Transform> cams = {camera({0, 0, 0}), camera({0.5, 0, 0})};
  addCameraKeyframe(c.w, cams[0], c.T_b_c, {feature(1, {0.1, 0.0})}, 1 * kS);
  addCameraKeyframe(c.w, cams[1], c.T_b_c, {feature(1, {0.4, 0.0})}, 2 * kS);
  EXPECT_FALSE(c.w.triangulate(*c.w.landmarks().find(1), c.T_b_c));
}

// ---- landmark initialization -----------------------------------------------------------------

namespace {

// Two cameras 1 m apart; landmark 1 at z = 2.5 with a reading of 2.0 (a wrong reading tells
// the reading from the geometry), 2 at z = 4.0 with a reading of 4.0, 3 at z = 3.0 without a
// reading, 4 seen in the first camera only, 5 already estimated.
struct PolicyCase {
  SlidingWindow w;
  Transform T_b_c = test::sceneExtrinsic();
  PolicyCase() {
    const Transform c0 = camera({0, 0, 0});
    const Transform c1 = camera({1.0, 0, 0});
    const Eigen::Vector3d P1(0.1, 0.1, 2.5), P2(-0.3, 0.2, 4.0), P3(0.2, -0.2, 3.0), P4(0, 0, 2.0), P5(0.1, 0, 3.5);
    addCameraKeyframe(w, c0, T_b_c,
                      {feature(1, project(c0, P1), 2.0), feature(2, project(c0, P2), 4.0), feature(3, project(c0, P3)),
                       feature(4, project(c0, P4)), feature(5, project(c0, P5), 3.5)},
                      1 * kS);
    addCameraKeyframe(w, c1, T_b_c,
                      {feature(1, project(c1, P1)), feature(2, project(c1, P2)), feature(3, project(c1, P3)),
                       feature(5, project(c1, P5))},
                      2 * kS);
    Landmark* l5 = w.landmarks().find(5);
    l5->inverse_depth = 0.123;
    l5->state = LambdaState::free;
  }
  const Landmark& lm(uint64_t id) { return *w.landmarks().find(id); }
};

}  // namespace

TEST(SlidingWindow, InitializeLandmarksFollowsThePolicy) {
  PolicyCase c;
  c.w.initializeLandmarks(DepthPolicy(optionsFor(EstimatorMode::rgbdvio)), 1.0, c.T_b_c);
  EXPECT_EQ(c.lm(1).state, LambdaState::fixed);
  EXPECT_DOUBLE_EQ(c.lm(1).inverse_depth, 1.0 / 2.0);  // the reading, not the geometry
  EXPECT_FALSE(c.lm(1).has_depth_prior);
  EXPECT_EQ(c.lm(2).state, LambdaState::free);
  EXPECT_TRUE(c.lm(2).has_depth_prior);
  EXPECT_DOUBLE_EQ(c.lm(2).inverse_depth, 1.0 / 4.0);
  EXPECT_EQ(c.lm(3).state, LambdaState::free);  // triangulated
  EXPECT_NEAR(c.lm(3).inverse_depth, 1.0 / 3.0, 1e-12);
  EXPECT_FALSE(c.lm(3).has_depth_prior);
  EXPECT_EQ(c.lm(4).state, LambdaState::unknown);
  EXPECT_EQ(c.lm(5).inverse_depth, 0.123);  // had an estimate: untouched
}

TEST(SlidingWindow, InitializeLandmarksPerMode) {
  {  // no_depth: the reading is not used at all; the geometry places landmark 1.
    PolicyCase c;
    c.w.initializeLandmarks(DepthPolicy(optionsFor(EstimatorMode::no_depth)), 1.0, c.T_b_c);
    EXPECT_EQ(c.lm(1).state, LambdaState::free);
    EXPECT_NEAR(c.lm(1).inverse_depth, 1.0 / 2.5, 1e-12);
    EXPECT_FALSE(c.lm(1).has_depth_prior);
    EXPECT_NEAR(c.lm(2).inverse_depth, 1.0 / 4.0, 1e-12);
    EXPECT_FALSE(c.lm(2).has_depth_prior);
  }
  {  // fixed_depth: every reading fixes λ.
    PolicyCase c;
    c.w.initializeLandmarks(DepthPolicy(optionsFor(EstimatorMode::fixed_depth)), 1.0, c.T_b_c);
    EXPECT_EQ(c.lm(1).state, LambdaState::fixed);
    EXPECT_EQ(c.lm(2).state, LambdaState::fixed);
    EXPECT_FALSE(c.lm(2).has_depth_prior);
  }
  {  // a far reading ignored by the policy still starts a free λ, with the scale, and no prior.
    EstimatorOptions o = optionsFor(EstimatorMode::rgbdvio);
    o.far_depth_use = DepthUse::ignore;
    PolicyCase c;
    c.w.initializeLandmarks(DepthPolicy(o), 1.04, c.T_b_c);
    EXPECT_EQ(c.lm(2).state, LambdaState::free);
    EXPECT_FALSE(c.lm(2).has_depth_prior);
    EXPECT_DOUBLE_EQ(c.lm(2).inverse_depth, 1.04 / 4.0);
    EXPECT_DOUBLE_EQ(c.lm(1).inverse_depth, 1.04 / 2.0);
  }
}

namespace {

// Two cameras at one place, the second turned: nothing triangulates. Landmarks 1..n_read carry
// a reading at depths 1.0, 1.1, …; landmark 100 has none and is seen by both; 101 has none and
// is seen by the first only.
struct RotationOnlyCase {
  SlidingWindow w;
  Transform T_b_c = test::sceneExtrinsic();
  explicit RotationOnlyCase(int n_read) {
    const Transform c0 = camera({0, 0, 0});
    const Transform c1 = camera({0, 0, 0}, {0.0, 0.1, 0.0});
    std::vector<TrackedFeature> f0, f1;
    for (int k = 1; k <= n_read; ++k) {
      const double z = 1.0 + 0.1 * (k - 1);
      const Eigen::Vector3d P(0.02 * k - 0.1, 0.05, z);
      f0.push_back(feature(static_cast<uint64_t>(k), project(c0, P), z));
      f1.push_back(feature(static_cast<uint64_t>(k), project(c1, P)));
    }
    const Eigen::Vector3d P100(0.1, -0.1, 2.0), P101(-0.1, 0.1, 2.0);
    f0.push_back(feature(100, project(c0, P100)));
    f0.push_back(feature(101, project(c0, P101)));
    f1.push_back(feature(100, project(c1, P100)));
    addCameraKeyframe(w, c0, T_b_c, f0, 1 * kS);
    addCameraKeyframe(w, c1, T_b_c, f1, 2 * kS);
  }
  const Landmark& lm(uint64_t id) { return *w.landmarks().find(id); }
};

}  // namespace

TEST(SlidingWindow, WithoutParallaxALandmarkWaitsUnlessADepthIsAssumed) {
  const DepthPolicy policy(optionsFor(EstimatorMode::rgbdvio));
  {
    RotationOnlyCase c(3);
    c.w.initializeLandmarks(policy, 1.0, c.T_b_c);
    EXPECT_EQ(c.lm(100).state, LambdaState::unknown);
    EXPECT_EQ(c.lm(100).assumed_inverse_depth, 0.0);
  }
  {  // Three readings are too few to say how deep the scene is: the option's depth.
    RotationOnlyCase c(3);
    c.w.initializeLandmarks(policy, 1.0, c.T_b_c, AssumedDepth{2.5, 0.0});
    EXPECT_EQ(c.lm(100).state, LambdaState::free);
    EXPECT_DOUBLE_EQ(c.lm(100).inverse_depth, 1.0 / 2.5);
    EXPECT_DOUBLE_EQ(c.lm(100).assumed_inverse_depth, 1.0 / 2.5);
    EXPECT_FALSE(c.lm(100).has_depth_prior);
    EXPECT_EQ(c.lm(101).state, LambdaState::unknown);  // one observation: nothing to hold
    EXPECT_EQ(c.lm(1).assumed_inverse_depth, 0.0);     // read, not assumed
  }
  {  // Eleven readings (1.0 … 2.0 m): the median of their λ, that of 1.5 m.
    RotationOnlyCase c(11);
    c.w.initializeLandmarks(policy, 1.0, c.T_b_c, AssumedDepth{2.5, 0.0});
    EXPECT_DOUBLE_EQ(c.lm(100).inverse_depth, 1.0 / 1.5);
    EXPECT_DOUBLE_EQ(c.lm(100).assumed_inverse_depth, 1.0 / 1.5);
  }
  {  // no_depth ignores the readings: the option's depth again.
    RotationOnlyCase c(11);
    c.w.initializeLandmarks(DepthPolicy(optionsFor(EstimatorMode::no_depth)), 1.0, c.T_b_c, AssumedDepth{2.5, 0.0});
    EXPECT_EQ(c.lm(1).state, LambdaState::free);
    EXPECT_DOUBLE_EQ(c.lm(1).inverse_depth, 1.0 / 2.5);
    EXPECT_DOUBLE_EQ(c.lm(100).inverse_depth, 1.0 / 2.5);
  }
}

TEST(SlidingWindow, AnAssumedDepthGoesOnceTheParallaxMeasuresIt) {
  // PolicyCase's landmark 3 is seen from two cameras 1 m apart at 3 m: 19° of parallax.
  for (const double release_deg : {0.0, 3.0, 30.0}) {
    PolicyCase c;
    Landmark* l3 = c.w.landmarks().find(3);
    l3->state = LambdaState::free;
    l3->inverse_depth = 0.3;
    l3->assumed_inverse_depth = 0.5;
    c.w.initializeLandmarks(DepthPolicy(optionsFor(EstimatorMode::no_depth)), 1.0, c.T_b_c,
                            AssumedDepth{2.0, release_deg});
    EXPECT_EQ(l3->assumed_inverse_depth, release_deg == 3.0 ? 0.0 : 0.5) << release_deg;
    EXPECT_EQ(l3->inverse_depth, 0.3) << release_deg;  // the estimate stays
  }
}

TEST(EstimatorOptions, AssumedDepthsActInNoDepthUnlessAskedForWithReadings) {
  EstimatorOptions o;
  EXPECT_GT(o.assumed_depth_m, 0.0);
  EXPECT_EQ(o.assumedDepthInForce(), 0.0);  // rgbdvio
  o.mode = EstimatorMode::no_depth;
  EXPECT_EQ(o.assumedDepthInForce(), o.assumed_depth_m);
  EXPECT_EQ(assumedDepthOf(o).release_parallax_deg, o.assumed_depth_release_parallax_deg);
  o.mode = EstimatorMode::fixed_depth;
  o.assumed_depth_with_readings = true;
  EXPECT_EQ(o.assumedDepthInForce(), o.assumed_depth_m);
}

// ---- the oldest keyframe out -----------------------------------------------------------------

namespace {

// Three keyframes (turned cameras, T_b_c = sceneExtrinsic) and landmarks anchored in the first:
//   1: no readings, seen by all three, λ at the truth  → re-anchored by the geometry;
//   2: a near reading (2.02, truth 2.0-ish) in the second → the policy fixes it there;
//   3: a far reading in the second → free with a prior there;
//   4: seen by the first only → erased;
//   5: unknown, no reading in the second → stays unknown;
//   6: seen by the first two, λ at the truth → re-anchored with one observation left.
struct ReanchorCase {
  SlidingWindow w;
  Transform T_b_c = test::sceneExtrinsic();
  std::vector<Transform> cams = {camera({0, 0, 0}, {0.02, 0.05, -0.01}), camera({0.4, 0.05, 0.1}, {0.0, -0.08, 0.03}),
                                 camera({0.8, -0.05, 0.2}, {-0.03, -0.12, 0.0})};
  std::vector<Eigen::Vector3d> P = {{0, 0, 0},       {0.3, 0.2, 3.0},   {-0.2, 0.1, 2.2}, {0.4, -0.3, 4.6},
                                    {0.1, 0.1, 2.0}, {-0.1, -0.2, 2.8}, {0.2, 0.0, 3.3}};
  ReanchorCase() {
    const auto f = [&](uint64_t id, size_t k, double depth = 0.0) {
      return feature(id, project(cams[k], P[id]), depth);
    };
    addCameraKeyframe(w, cams[0], T_b_c, {f(1, 0), f(2, 0), f(3, 0), f(4, 0), f(5, 0), f(6, 0)}, 1 * kS);
    addCameraKeyframe(w, cams[1], T_b_c, {f(1, 1), f(2, 1, 2.02), f(3, 1, 4.5), f(5, 1), f(6, 1)}, 2 * kS);
    addCameraKeyframe(w, cams[2], T_b_c, {f(1, 2), f(2, 2), f(3, 2), f(5, 2)}, 3 * kS);
    w[1].preint = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
    for (uint64_t id : {1, 2, 3, 4, 6}) {
      Landmark* lm = w.landmarks().find(id);
      lm->inverse_depth = 1.0 / (cams[0].inverse() * P[id]).z();
      lm->state = LambdaState::free;
    }
  }
  double depthIn(uint64_t id, size_t k) const { return (cams[k].inverse() * P[id]).z(); }
};

}  // namespace

TEST(SlidingWindow, RemoveOldestReanchorsWithTheGeometryAndReappliesThePolicy) {
  ReanchorCase c;
  const uint64_t k1_id = c.w[1].id;
  c.w.removeOldest(c.T_b_c, DepthPolicy(optionsFor(EstimatorMode::rgbdvio)), 1.05);
  ASSERT_EQ(c.w.size(), 2u);
  EXPECT_EQ(c.w.front().id, k1_id);
  EXPECT_EQ(c.w.front().preint, nullptr);
  const Landmark* l1 = c.w.landmarks().find(1);
  ASSERT_NE(l1, nullptr);
  EXPECT_EQ(l1->anchorKeyframe(), k1_id);
  EXPECT_EQ(l1->observations.size(), 2u);
  EXPECT_EQ(l1->state, LambdaState::free);
  EXPECT_NEAR(l1->inverse_depth, 1.0 / c.depthIn(1, 1), 1e-12);
  EXPECT_FALSE(l1->has_depth_prior);
  const Landmark* l2 = c.w.landmarks().find(2);
  EXPECT_EQ(l2->state, LambdaState::fixed);
  EXPECT_DOUBLE_EQ(l2->inverse_depth, 1.05 / 2.02);  // the policy, with the scale
  const Landmark* l3 = c.w.landmarks().find(3);
  EXPECT_EQ(l3->state, LambdaState::free);
  EXPECT_TRUE(l3->has_depth_prior);
  EXPECT_DOUBLE_EQ(l3->inverse_depth, 1.05 / 4.5);
  EXPECT_EQ(c.w.landmarks().find(4), nullptr);
  EXPECT_EQ(c.w.landmarks().find(5)->state, LambdaState::unknown);
  const Landmark* l6 = c.w.landmarks().find(6);
  ASSERT_NE(l6, nullptr);
  EXPECT_EQ(l6->observations.size(), 1u);
  EXPECT_EQ(l6->state, LambdaState::free);
  EXPECT_NEAR(l6->inverse_depth, 1.0 / c.depthIn(6, 1), 1e-12);
}

TEST(SlidingWindow, RemoveOldestLeavesUnknownWhatWouldLieBehindTheNewAnchor) {
  ReanchorCase c;
  c.w.landmarks().find(1)->inverse_depth = 1.0 / 0.05;  // 5 cm ahead of the first camera: behind the second
  c.w.removeOldest(c.T_b_c, DepthPolicy(optionsFor(EstimatorMode::rgbdvio)), 1.0);
  EXPECT_EQ(c.w.landmarks().find(1)->state, LambdaState::unknown);
}

TEST(SlidingWindow, DropOldestForgetsTheEstimates) {
  ReanchorCase c;
  c.w.dropOldest();
  ASSERT_EQ(c.w.size(), 2u);
  EXPECT_EQ(c.w.front().preint, nullptr);
  EXPECT_EQ(c.w.landmarks().find(4), nullptr);
  for (uint64_t id : {1, 2, 3, 6}) {
    EXPECT_EQ(c.w.landmarks().find(id)->state, LambdaState::unknown) << id;
    EXPECT_EQ(c.w.landmarks().find(id)->anchorKeyframe(), c.w.front().id) << id;
  }
}

TEST(SlidingWindow, CountUsableLandmarksAndTheirEstimates) {
  PolicyCase c;
  c.w.initializeLandmarks(DepthPolicy(optionsFor(EstimatorMode::no_depth)), 1.0, c.T_b_c);
  // Estimated: 1, 2, 3 (triangulated), 5; 4 unknown; 99 not in the window.
  const FrameFeatures f = makeFeatures(
      3 * kS, {feature(1, {0, 0}), feature(2, {0, 0}), feature(3, {0, 0}), feature(4, {0, 0}), feature(99, {0, 0})});
  EXPECT_EQ(c.w.countUsableLandmarks(f), 3);
  const Transform world_from_session(rotation({0.0, 0.0, 0.8}), Eigen::Vector3d(1.0, -2.0, 0.5));
  const std::vector<LandmarkEstimate> est = c.w.landmarkEstimates(c.T_b_c, world_from_session);
  ASSERT_EQ(est.size(), 4u);
  EXPECT_EQ(est[0].id, 1u);
  EXPECT_EQ(est[1].id, 2u);
  EXPECT_EQ(est[2].id, 3u);
  EXPECT_EQ(est[3].id, 5u);
  // Triangulated landmarks sit at their points, in the output frame.
  EXPECT_LT((est[0].p_w - world_from_session * Eigen::Vector3d(0.1, 0.1, 2.5)).norm(), 1e-10);
  EXPECT_LT((est[2].p_w - world_from_session * Eigen::Vector3d(0.2, -0.2, 3.0)).norm(), 1e-10);
}

// ---- outliers --------------------------------------------------------------------------------

namespace {

// Three cameras (T_b_c identity) and 20 exact landmarks seen by all, at their true λ, plus
// landmark 100 whose two later observations are `error_px` off along x at focal `f`.
struct OutlierCase {
  SlidingWindow w;
  Transform T_b_c;
  std::vector<Transform> cams = {camera({0, 0, 0}), camera({0.5, 0, 0}, {0, -0.05, 0}),
                                 camera({1.0, 0.1, 0.2}, {0.02, -0.1, 0})};
  explicit OutlierCase(double f, double error_px) {
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Eigen::Vector3d> P;
    for (int k = 0; k < 21; ++k) P.emplace_back(0.8 * u(rng), 0.6 * u(rng), 3.0 + u(rng));
    for (size_t c = 0; c < cams.size(); ++c) {
      std::vector<TrackedFeature> feats;
      for (size_t k = 0; k < P.size(); ++k) {
        const uint64_t id = k < 20 ? k : 100;
        Eigen::Vector2d xy = project(cams[c], P[k]);
        if (id == 100 && c > 0) xy.x() += error_px / f;
        feats.push_back(feature(id, xy));
      }
      addCameraKeyframe(w, cams[c], T_b_c, feats, static_cast<int64_t>(c + 1) * kS);
    }
    for (size_t k = 0; k < P.size(); ++k) {
      Landmark* lm = w.landmarks().find(k < 20 ? k : 100);
      lm->inverse_depth = 1.0 / P[k].z();
      lm->state = LambdaState::free;
    }
  }
  bool kept(uint64_t id) const { return w.landmarks().find(id) != nullptr; }
};

}  // namespace

TEST(RejectOutliers, ThresholdIsInPixelsWhateverTheFocalLength) {
  // 3σ · 1.5 = 4.5σ_τ; the same pixel error gives the same decision at 300 and 600 px.
  for (const double f : {300.0, 600.0}) {
    for (const double e : {3.0, 4.4, 4.6, 6.0}) {
      OutlierCase c(f, e);
      KeptReprojections kept;
      rejectOutliers(c.w, c.T_b_c, f, 1.0, &kept);
      EXPECT_EQ(c.kept(100), e < 4.5) << "f " << f << " px, error " << e << " px";
      EXPECT_EQ(kept.rejected, e < 4.5 ? 0 : 1) << "f " << f << ", error " << e;
      EXPECT_EQ(c.w.landmarks().size(), e < 4.5 ? 21u : 20u);
    }
  }
  // σ_τ scales the threshold: 6 px is within 4.5 · 2 px.
  OutlierCase c(450.0, 6.0);
  rejectOutliers(c.w, c.T_b_c, 450.0, 2.0);
  EXPECT_TRUE(c.kept(100));
  OutlierCase d(450.0, 9.5);
  rejectOutliers(d.w, d.T_b_c, 450.0, 2.0);
  EXPECT_FALSE(d.kept(100));
  // The test's own constants: 3σ without the margin rejects 4 px.
  OutlierCase e(450.0, 4.0);
  OutlierTest strict;
  strict.margin = 1.0;
  rejectOutliers(e.w, e.T_b_c, 450.0, 1.0, nullptr, strict);
  EXPECT_FALSE(e.kept(100));
}

TEST(RejectOutliers, KeptReprojectionsCountWhatWasKept) {
  const double f = 500.0;
  OutlierCase c(f, 3.0);
  c.w.landmarks().find(5)->state = LambdaState::fixed;
  // Seen by the first keyframe only, λ in range: kept, but not a multi-view landmark.
  addCameraKeyframe(c.w, camera({1.2, 0, 0}), c.T_b_c, {feature(200, {0.0, 0.0})}, 9 * kS);
  Landmark* single = c.w.landmarks().find(200);
  single->inverse_depth = 0.5;
  single->state = LambdaState::free;
  // Unknown: skipped, whatever its observations say.
  addCameraKeyframe(c.w, camera({1.3, 0, 0}), c.T_b_c, {feature(300, {0.0, 0.0})}, 10 * kS);
  KeptReprojections kept;
  rejectOutliers(c.w, c.T_b_c, f, 1.0, &kept);
  EXPECT_EQ(kept.rejected, 0);
  EXPECT_EQ(kept.multi_view_inliers, 21);
  EXPECT_EQ(kept.free_lambdas, 20);                     // 21 multi-view, one of them fixed
  ASSERT_EQ(kept.abs_errors_px.size(), 21u * 2u * 2u);  // x and y of two later observations each
  int at_three = 0;
  for (double e : kept.abs_errors_px) {
    if (std::abs(e - 3.0) < 1e-6) {
      ++at_three;
    } else {
      EXPECT_LT(e, 1e-6);
    }
  }
  EXPECT_EQ(at_three, 2);  // landmark 100's x errors, in pixels
  EXPECT_NE(c.w.landmarks().find(200), nullptr);
  EXPECT_NE(c.w.landmarks().find(300), nullptr);
}

TEST(RejectOutliers, CountsTheRejectedLandmarksWhoseDepthWasFixed) {
  const double f = 500.0;
  OutlierCase free_outlier(f, 6.0);  // landmark 100 free: rejected, not counted as fixed
  KeptReprojections kept;
  rejectOutliers(free_outlier.w, free_outlier.T_b_c, f, 1.0, &kept);
  EXPECT_EQ(kept.rejected, 1);
  EXPECT_EQ(kept.rejected_fixed, 0);
  OutlierCase fixed_outlier(f, 6.0);
  fixed_outlier.w.landmarks().find(100)->state = LambdaState::fixed;
  fixed_outlier.w.landmarks().find(3)->state = LambdaState::fixed;  // fixed and right: kept
  kept = KeptReprojections();
  rejectOutliers(fixed_outlier.w, fixed_outlier.T_b_c, f, 1.0, &kept);
  EXPECT_EQ(kept.rejected, 1);
  EXPECT_EQ(kept.rejected_fixed, 1);
  EXPECT_EQ(kept.multi_view_inliers, 20);
  EXPECT_EQ(kept.free_lambdas, 19);
  // A fixed λ out of its range is rejected and counted too.
  OutlierCase far(f, 0.0);
  Landmark* lm = far.w.landmarks().find(7);
  lm->state = LambdaState::fixed;
  lm->inverse_depth = 1e-6;
  kept = KeptReprojections();
  rejectOutliers(far.w, far.T_b_c, f, 1.0, &kept);
  EXPECT_EQ(kept.rejected, 1);
  EXPECT_EQ(kept.rejected_fixed, 1);
}

TEST(RejectOutliers, InverseDepthOutsideItsRangeIsRejected) {
  // Landmarks seen once (no reprojection to test): only the range decides.
  SlidingWindow w;
  const std::vector<double> lambdas = {1.0 / 100.5, 1.0 / 99.0, 1.0 / 0.051,
                                       1.0 / 0.049, -0.1,       std::numeric_limits<double>::quiet_NaN()};
  std::vector<TrackedFeature> feats;
  for (size_t k = 0; k < lambdas.size(); ++k) feats.push_back(feature(k, {0.0, 0.0}));
  addCameraKeyframe(w, camera({0, 0, 0}), Transform(), feats, kS);
  for (size_t k = 0; k < lambdas.size(); ++k) {
    w.landmarks().find(k)->inverse_depth = lambdas[k];
    w.landmarks().find(k)->state = LambdaState::free;
  }
  KeptReprojections kept;
  rejectOutliers(w, Transform(), 500.0, 1.0, &kept);
  EXPECT_EQ(w.landmarks().find(0), nullptr);  // beyond 100 m
  EXPECT_NE(w.landmarks().find(1), nullptr);
  EXPECT_NE(w.landmarks().find(2), nullptr);
  EXPECT_EQ(w.landmarks().find(3), nullptr);  // nearer than 5 cm
  EXPECT_EQ(w.landmarks().find(4), nullptr);
  EXPECT_EQ(w.landmarks().find(5), nullptr);
  EXPECT_EQ(kept.rejected, 4);
}

TEST(RejectOutliers, AnObservationBehindItsCameraIsRejected) {
  // The point is 3 m ahead of the first camera and 2 m behind the second, which looks the
  // same way from 5 m further.
  const auto run = [](const OutlierTest& test) {
    SlidingWindow w;
    addCameraKeyframe(w, camera({0, 0, 0}), Transform(), {feature(1, {0.1, 0.0})}, kS);
    addCameraKeyframe(w, camera({0, 0, 5.0}), Transform(), {feature(1, {-0.15, 0.0})}, 2 * kS);
    Landmark* lm = w.landmarks().find(1);
    lm->inverse_depth = 1.0 / 3.0;
    lm->state = LambdaState::free;
    rejectOutliers(w, Transform(), 500.0, 1.0, nullptr, test);
    return w.landmarks().find(1) != nullptr;
  };
  EXPECT_FALSE(run(OutlierTest{}));
  OutlierTest no_charge;
  no_charge.behind_camera_error = 0.0;
  EXPECT_TRUE(run(no_charge));  // the charge is what rejects it
}

// ---- track noise ---------------------------------------------------------------------------

namespace {

KeptReprojections gaussianErrors(double sigma_px, size_t n, uint64_t seed, int free_lambdas = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma_px);
  KeptReprojections k;
  for (size_t i = 0; i < n; ++i) k.abs_errors_px.push_back(std::abs(g(rng)));
  k.free_lambdas = free_lambdas;
  return k;
}

double medianTimes1_4826(std::vector<double> e) {
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
  return 1.4826 * e[e.size() / 2];
}

}  // namespace

TEST(TrackNoiseEstimator, MeasuresTheSigmaOfGaussianErrors) {
  for (const double sigma : {0.4, 1.7, 3.9}) {
    TrackNoiseEstimator est(1.0, 500.0, true);
    KeptReprojections k = gaussianErrors(sigma, 20000, 11);
    est.update(k, 1);  // one keyframe, no free λ: nothing absorbed
    EXPECT_NEAR(est.measuredPx(), sigma, 0.03 * sigma) << sigma;
  }
}

TEST(TrackNoiseEstimator, CorrectsForTheAbsorbedDegreesOfFreedom) {
  const KeptReprojections base = gaussianErrors(1.5, 4000, 12, 500);
  const double raw = medianTimes1_4826(base.abs_errors_px);
  // 500 free λ and 6 per pose beyond the first of 11: 560 of 4000 absorbed.
  TrackNoiseEstimator est(0.5, 500.0, true);
  KeptReprojections k = base;
  est.update(k, 11);
  EXPECT_NEAR(est.measuredPx(), raw * std::sqrt(4000.0 / (4000.0 - 560.0)), 1e-12);
  // Half the errors absorbed or more: no update.
  TrackNoiseEstimator none(0.5, 500.0, true);
  KeptReprojections many = base;
  many.free_lambdas = 2000 - 6 * 10;
  none.update(many, 11);
  EXPECT_EQ(none.measuredPx(), 0.0);
  KeptReprojections just_below = base;
  just_below.free_lambdas = 2000 - 6 * 10 - 1;
  none.update(just_below, 11);
  EXPECT_GT(none.measuredPx(), 0.0);
}

TEST(TrackNoiseEstimator, SmoothsOverKeyframes) {
  TrackNoiseEstimator est(0.1, 500.0, true);
  KeptReprojections a = gaussianErrors(1.0, 2000, 13);
  const double m1 = medianTimes1_4826(a.abs_errors_px);
  est.update(a, 1);
  EXPECT_NEAR(est.measuredPx(), m1, 1e-12);  // the first measurement is taken as it is
  KeptReprojections b = gaussianErrors(3.0, 2000, 14);
  const double m2 = medianTimes1_4826(b.abs_errors_px);
  est.update(b, 1);
  EXPECT_NEAR(est.measuredPx(), m1 + 0.2 * (m2 - m1), 1e-12);
}

TEST(TrackNoiseEstimator, AdaptsUpwardsOnlyWhenAsked) {
  const double f = 460.0;
  TrackNoiseEstimator adapt(1.0, f, true);
  TrackNoiseEstimator fixed(1.0, f, false);
  EXPECT_EQ(adapt.sigmaPx(), 1.0);  // the configured σ before any measurement
  EXPECT_DOUBLE_EQ(adapt.sigmaNormalized(), 1.0 / f);
  KeptReprojections k = gaussianErrors(2.5, 3000, 15);
  KeptReprojections k2 = k;
  adapt.update(k, 1);
  fixed.update(k2, 1);
  EXPECT_NEAR(adapt.measuredPx(), 2.5, 0.1);
  EXPECT_EQ(adapt.sigmaPx(), adapt.measuredPx());
  EXPECT_DOUBLE_EQ(adapt.sigmaNormalized(), adapt.measuredPx() / f);
  EXPECT_EQ(fixed.measuredPx(), adapt.measuredPx());  // measured all the same
  EXPECT_EQ(fixed.sigmaPx(), 1.0);
  EXPECT_DOUBLE_EQ(fixed.sigmaNormalized(), 1.0 / f);
  // Below the configured σ: the configured σ is a floor.
  TrackNoiseEstimator low(1.0, f, true);
  KeptReprojections small = gaussianErrors(0.3, 3000, 16);
  low.update(small, 1);
  EXPECT_LT(low.measuredPx(), 0.4);
  EXPECT_EQ(low.sigmaPx(), 1.0);
}

TEST(TrackNoiseEstimator, NoUpdateFromFewerThan100Errors) {
  TrackNoiseEstimator est(1.0, 500.0, true);
  KeptReprojections k = gaussianErrors(3.0, 99, 17);
  est.update(k, 1);
  EXPECT_EQ(est.measuredPx(), 0.0);
  EXPECT_EQ(est.sigmaPx(), 1.0);
  KeptReprojections k100 = gaussianErrors(3.0, 100, 17);
  est.update(k100, 1);
  EXPECT_GT(est.measuredPx(), 1.0);
}

// ---- track noise growing along the motion ---------------------------------------------------

namespace {

/// Errors of `n` observations whose sights move at up to 1200 px/s in random directions, drawn
/// from bearingCovariance (px units), a fraction `outliers` of them uniform in ±40 px instead.
KeptReprojections speedErrors(double sigma_px, double kappa_s, size_t n, uint64_t seed, double outliers = 0.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  KeptReprojections k;
  k.collect_speed_components = true;
  for (size_t i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * u(rng), b = a + 0.4 * g(rng);
    const Eigen::Vector2d vi = 1200.0 * u(rng) * Eigen::Vector2d(std::cos(a), std::sin(a));
    const Eigen::Vector2d vj = 1200.0 * u(rng) * Eigen::Vector2d(std::cos(b), std::sin(b));
    const Eigen::Matrix2d L = bearingCovariance(sigma_px, kappa_s, vi, vj).llt().matrixL();
    Eigen::Vector2d e = L * Eigen::Vector2d(g(rng), g(rng));
    if (u(rng) < outliers) e = Eigen::Vector2d(80.0 * u(rng) - 40.0, 80.0 * u(rng) - 40.0);
    k.abs_errors_px.push_back(std::abs(e.x()));
    k.abs_errors_px.push_back(std::abs(e.y()));
    appendSpeedComponents(e, vi, vj, &k.speed_components);
  }
  return k;
}

}  // namespace

TEST(FitSpeedNoise, RecoversSigmaAndKappaOfErrorsThatGrowAlongTheMotion) {
  for (const auto& [sigma, kappa] : {std::pair{1.2, 0.006}, std::pair{0.5, 0.003}, std::pair{2.0, 0.0}}) {
    KeptReprojections k = speedErrors(sigma, kappa, 8000, 21);
    double s = 0.0, kp = 0.0;
    ASSERT_TRUE(fitSpeedNoise(k.speed_components, 1.0, 0.03, &s, &kp));
    EXPECT_NEAR(s, sigma, 0.08 * sigma) << sigma << " " << kappa;
    EXPECT_NEAR(kp, kappa, std::max(0.1 * kappa, 0.0003)) << sigma << " " << kappa;
  }
  // One error in ten far off moves neither by much.
  KeptReprojections k = speedErrors(1.2, 0.006, 8000, 22, 0.1);
  double s = 0.0, kp = 0.0;
  ASSERT_TRUE(fitSpeedNoise(k.speed_components, 1.0, 0.03, &s, &kp));
  EXPECT_NEAR(s, 1.2, 0.25 * 1.2);
  EXPECT_NEAR(kp, 0.006, 0.25 * 0.006);
  // Too few to fit.
  std::vector<SpeedErrorComponent> few(19);
  EXPECT_FALSE(fitSpeedNoise(few, 1.0, 0.03, &s, &kp));
}

TEST(TrackNoiseEstimator, MeasuresKappaWhenAskedWithTheConfiguredOneAsAFloor) {
  TrackNoiseEstimator measuring(1.0, 460.0, true, 0.0, true);
  ASSERT_TRUE(measuring.measuresKappa());
  EXPECT_EQ(measuring.kappaS(), 0.0);
  // The first fit is taken as it is, later ones smoothed like σ_τ.
  KeptReprojections first = speedErrors(1.2, 0.006, 8000, 23);
  measuring.update(first, 1);
  EXPECT_NEAR(measuring.kappaS(), 0.006, 0.0006);
  EXPECT_NEAR(measuring.sigmaPx(), 1.2, 0.1);  // the noise across the motion, not the mixture
  const double kappa_1 = measuring.measuredKappaS();
  KeptReprojections second = speedErrors(1.2, 0.003, 8000, 24);
  double s2 = 0.0, k2 = 0.0;
  std::vector<SpeedErrorComponent> copy = second.speed_components;
  ASSERT_TRUE(fitSpeedNoise(copy, 1.0, 0.03, &s2, &k2));
  measuring.update(second, 1);
  EXPECT_NEAR(measuring.kappaS(), kappa_1 + 0.2 * (k2 - kappa_1), 1e-12);
  // Without adapt_kappa, σ_τ is the mixture's spread and κ stays as configured.
  TrackNoiseEstimator plain(1.0, 460.0, true, 0.002, false);
  EXPECT_FALSE(plain.measuresKappa());
  KeptReprojections k_plain = speedErrors(1.2, 0.006, 8000, 25);
  plain.update(k_plain, 1);
  EXPECT_EQ(plain.kappaS(), 0.002);
  EXPECT_GT(plain.sigmaPx(), 2.0);
  // The fit stops at its ceiling, 30 ms.
  TrackNoiseEstimator ceiling(1.0, 460.0, true, 0.0, true);
  KeptReprojections k_wild = speedErrors(1.2, 0.05, 8000, 26);
  ceiling.update(k_wild, 1);
  EXPECT_DOUBLE_EQ(ceiling.kappaS(), 0.03);
  // A configured κ above the measured one holds.
  TrackNoiseEstimator floored(1.0, 460.0, true, 0.004, true);
  for (uint64_t seed = 60; seed < 70; ++seed) {
    KeptReprojections k = speedErrors(1.2, 0.001, 8000, seed);
    floored.update(k, 1);
  }
  EXPECT_EQ(floored.kappaS(), 0.004);
  EXPECT_LT(floored.measuredKappaS(), 0.002);
}

TEST(RejectOutliers, WithKappaAFastSightsErrorAlongItsMotionIsNoOutlier) {
  // The landmark 2 m ahead seen from two cameras; the second sight is 8 px off (σ_τ 1 px),
  // along its image motion (1000 px/s in x) or across it.
  const double f = 500.0;
  const auto kept_with = [&](const Eigen::Vector2d& error_px, double kappa_s) {
    SlidingWindow w;
    TrackedFeature a = feature(1, {0.1, 0.0});
    a.velocity_xy_s = {1000.0 / f, 0.0};
    TrackedFeature b = feature(1, Eigen::Vector2d(0.05, 0.0) + error_px / f);
    b.velocity_xy_s = {1000.0 / f, 0.0};
    addCameraKeyframe(w, camera({0, 0, 0}), Transform(), {a}, kS);
    addCameraKeyframe(w, camera({0.1, 0, 0}), Transform(), {b}, 2 * kS);
    Landmark* lm = w.landmarks().find(1);
    lm->inverse_depth = 0.5;
    lm->state = LambdaState::free;
    OutlierTest test;
    test.bearing = {1.0 / f, 1.0 / f, kappa_s};
    rejectOutliers(w, Transform(), f, 1.0, nullptr, test);
    return w.landmarks().find(1) != nullptr;
  };
  EXPECT_TRUE(kept_with({0.0, 0.0}, 0.0));
  EXPECT_FALSE(kept_with({8.0, 0.0}, 0.0));
  EXPECT_TRUE(kept_with({8.0, 0.0}, 0.006));
  EXPECT_FALSE(kept_with({0.0, 8.0}, 0.006));
}

TEST(BearingNoise, NoDirectionIsTrustedBeyondTheSigmaInForce) {
  // The model's 0.2 px across and κ = 1 ms along a sight moving at 500 px/s (f = 500) stay below
  // a 1 px floor: σ_τ alone. At 3000 px/s the model passes it along the motion only.
  const double f = 500.0;
  const BearingNoise noise{1.0 / f, 0.2 / f, 0.001};
  const Eigen::Vector2d slow(500.0 / f, 0.0), fast(0.0, 3000.0 / f), still(0.0, 0.0);
  EXPECT_FALSE(noise.grows(slow, still));
  EXPECT_FALSE((BearingNoise{1.0 / f, 0.2 / f, 0.0}.grows(fast, fast)));
  ASSERT_TRUE(noise.grows(still, fast));
  const Eigen::Matrix2d W = noise.sqrtInformation(still, fast);
  EXPECT_NEAR(W(0, 0), f / 1.0, 1e-9 * f);                              // across: the floor
  EXPECT_NEAR(W(1, 1), 1.0 / std::hypot(0.2 / f, 0.001 * 3000.0 / f), 1e-9 * f);  // along: the model
  EXPECT_NEAR(W(0, 1), 0.0, 1e-9 * f);
  // Above the floor in every direction, the model's own Σ^(-1/2).
  const BearingNoise above{1.0 / f, 2.0 / f, 0.004};
  const Eigen::Vector2d vi(300.0 / f, 400.0 / f), vj(-200.0 / f, 900.0 / f);
  const Eigen::Matrix2d S = bearingCovariance(2.0 / f, 0.004, vi, vj);
  const Eigen::Matrix2d Wa = above.sqrtInformation(vi, vj);
  EXPECT_LT((Wa * S * Wa - Eigen::Matrix2d::Identity()).norm(), 1e-9);
}
