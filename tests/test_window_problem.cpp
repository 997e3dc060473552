// The window's problem classes on their own: which residuals WindowResiduals builds, the
// gauge policy (WindowGauge), the marginalization of the oldest keyframe against a dense
// Schur complement, the motion-only refinement of a frame and the failure checks
// (HealthMonitor), on an exact scene (window_test_scene.h) or hand-made windows.
#include "window_test_scene.h"

#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/frame_refiner.h>
#include <rgbdvio/estimator/health_monitor.h>
#include <rgbdvio/estimator/outlier_rejection.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/estimator/window_gauge.h>
#include <rgbdvio/estimator/window_marginalizer.h>
#include <rgbdvio/estimator/window_problem.h>
#include <rgbdvio/factors/bearing_noise.h>
#include <rgbdvio/factors/heading_position_prior.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/pose_prior.h>
#include <rgbdvio/factors/scalar_prior.h>
#include <rgbdvio/factors/vision_factors.h>

#include <ceres/crs_matrix.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::fillWindow;
using rgbdvio::test::kS;
using rgbdvio::test::makeFeatures;
using rgbdvio::test::makeScene;
using rgbdvio::test::rotation;
using rgbdvio::test::Scene;
using rgbdvio::test::SceneOptions;
using rgbdvio::test::setTrueInverseDepths;
using rgbdvio::test::stateAt;
using rgbdvio::test::yaw;

namespace {

ceres::Problem::Options borrowing() {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return po;
}

// What an add(cost, loss, blocks) call received; owns the costs.
struct Recorded {
  std::unique_ptr<ceres::CostFunction> cost;
  ceres::LossFunction* loss;
  std::vector<double*> blocks;
};
struct Recorder {
  std::vector<Recorded> calls;
  auto add() {
    return [this](ceres::CostFunction* c, ceres::LossFunction* l, const std::vector<double*>& b) {
      calls.push_back({std::unique_ptr<ceres::CostFunction>(c), l, b});
    };
  }
};

template <typename T>
bool is(const Recorded& r) {
  return dynamic_cast<const T*>(r.cost.get()) != nullptr;
}

// A recorded cost's residuals at its blocks' values.
Eigen::VectorXd residualsOf(const Recorded& r) {
  std::vector<const double*> params(r.blocks.begin(), r.blocks.end());
  Eigen::VectorXd res(r.cost->num_residuals());
  r.cost->Evaluate(params.data(), res.data(), nullptr);
  return res;
}

// A scene window with the landmarks at the truth, then the depth policy of `o` on those with a
// reading (exact readings: λ stays at the truth).
Scene sceneWindow(SlidingWindow* w, const EstimatorOptions& o, int keyframes = 3) {
  SceneOptions so;
  so.num_keyframes = keyframes;
  Scene s = makeScene(so);
  fillWindow(s, w);
  setTrueInverseDepths(s, w);
  const DepthPolicy policy(o);
  for (auto& [id, lm] : w->landmarks().landmarks()) {
    if (lm.anchor().depth_m > 0.0) policy.apply(lm, 1.0);
  }
  return s;
}

}  // namespace

// ---- WindowResiduals -------------------------------------------------------------------------

TEST(WindowResiduals, DepthEdgesOnlyWhereTheModeReadsEveryDepth) {
  CalibrationBlocks cal;
  for (const auto& [mode, edges] : std::vector<std::pair<EstimatorMode, bool>>{{EstimatorMode::rgbdvio, true},
                                                                               {EstimatorMode::epnp_init, true},
                                                                               {EstimatorMode::fixed_depth, false},
                                                                               {EstimatorMode::no_depth, false}}) {
    EstimatorOptions o;
    o.mode = mode;
    EXPECT_EQ(WindowResiduals(o, cal).useDepthEdges(), edges) << toString(mode);
    o.use_depth_edges = false;
    EXPECT_FALSE(WindowResiduals(o, cal).useDepthEdges()) << toString(mode);
  }
}

TEST(WindowResiduals, AnObservationWithDepthIsADepthEdgeElseAReprojection) {
  CalibrationBlocks cal;
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, pose_j[7] = {1, 0, 0, 0, 0, 0, 1}, lambda = 0.5;
  ceres::CauchyLoss loss(1.0);
  AnchoredObservation ao;
  ao.xy_j = Eigen::Vector2d(0.1, 0.0);
  const auto run = [&](const EstimatorOptions& o, double depth) {
    WindowResiduals r(o, cal);
    r.setSigmaNormalized(1.0 / 400.0);
    Recorder rec;
    r.addObservation(ao, depth, Eigen::Vector2d::Zero(), &loss, pose_i, pose_j, &lambda, rec.add());
    EXPECT_EQ(rec.calls.size(), 1u);
    return std::move(rec.calls.front());
  };
  EstimatorOptions paper;
  paper.split_depth_edges = false;
  const Recorded a = run(paper, 2.0);
  EXPECT_TRUE(is<DepthEdgeFactor>(a));
  EXPECT_EQ(a.loss, &loss);
  EXPECT_EQ(a.blocks, (std::vector<double*>{pose_i, pose_j, &lambda, cal.td, cal.extrinsic}));
  EstimatorOptions split;  // the default
  ASSERT_TRUE(split.split_depth_edges);
  const Recorded b = run(split, 2.0);
  EXPECT_TRUE(is<RobustDepthEdgeFactor>(b));
  EXPECT_EQ(b.loss, nullptr);  // its rows carry their own losses
  EXPECT_EQ(b.blocks, (std::vector<double*>{pose_i, pose_j, &lambda, cal.td, cal.extrinsic, cal.depth_scale}));
  const Recorded c = run(split, 0.0);
  EXPECT_TRUE(is<ReprojectionFactor>(c));
  EXPECT_EQ(c.loss, &loss);
  EXPECT_EQ(c.blocks, (std::vector<double*>{pose_i, pose_j, &lambda, cal.td, cal.extrinsic}));
  EstimatorOptions fixed;
  fixed.mode = EstimatorMode::fixed_depth;
  EXPECT_TRUE(is<ReprojectionFactor>(run(fixed, 2.0)));
  EstimatorOptions none;
  none.mode = EstimatorMode::no_depth;
  EXPECT_TRUE(is<ReprojectionFactor>(run(none, 2.0)));
  EstimatorOptions no_edges;
  no_edges.use_depth_edges = false;
  EXPECT_TRUE(is<ReprojectionFactor>(run(no_edges, 2.0)));
}

TEST(WindowResiduals, AnObservationsSigmaGrowsAlongTheImageMotionOfItsSights) {
  CalibrationBlocks cal;
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, pose_j[7] = {0.1, 0, 0, 0, 0, 0, 1}, lambda = 0.5;
  AnchoredObservation ao;
  ao.xy_i = Eigen::Vector2d(0.05, -0.02);
  ao.xy_j = Eigen::Vector2d(0.1, 0.03);       // off the prediction, so that the residual is not zero
  ao.velocity_i = Eigen::Vector2d(0.6, 0.8);  // 1 normalized unit per second
  ao.velocity_j = Eigen::Vector2d(0.0, 2.0);
  const double sigma = 1.0 / 400.0;
  const auto residual = [&](double per_speed_s) {
    EstimatorOptions o;
    WindowResiduals r(o, cal);
    r.setSigmaNormalized(sigma);
    r.setSigmaPerSpeed(per_speed_s);
    Recorder rec;
    r.addObservation(ao, 0.0, Eigen::Vector2d::Zero(), nullptr, pose_i, pose_j, &lambda, rec.add());
    EXPECT_TRUE(is<ReprojectionFactor>(rec.calls.front()));
    return Eigen::Vector2d(residualsOf(rec.calls.front()));
  };
  const Eigen::Vector2d plain = residual(0.0);
  ASSERT_GT(plain.norm(), 1.0);
  // κ = 2 ms: Σ = σ_τ² I + κ² (u̇_i u̇_iᵀ + u̇_j u̇_jᵀ), the error σ_τ · plain whitened by it.
  const Eigen::Matrix2d W = bearingSqrtInformation(sigma, 0.002, ao.velocity_i, ao.velocity_j);
  EXPECT_NEAR((residual(0.002) - W * (sigma * plain)).norm(), 0.0, 1e-9 * plain.norm());
  // Along u̇_j (y) the σ grew more than across it.
  EXPECT_LT(std::abs(residual(0.002).y() / plain.y()), std::abs(residual(0.002).x() / plain.x()));
  // A still camera's sights keep σ_τ whatever κ.
  ao.velocity_i.setZero();
  ao.velocity_j.setZero();
  EXPECT_NEAR((residual(0.002) - residual(0.0)).norm(), 0.0, 1e-12 * plain.norm());
}

// depth_noise_from_slope: the depth row's σ_z is √(σ_model(Z)² + ∇Zᵀ Σ ∇Z), Σ = σ_τ² I + κ² u̇ u̇ᵀ
// of the observing sight, so its whitened residual shrinks by σ_model / that; the bearing rows
// and a flat reading keep theirs.
TEST(WindowResiduals, ADepthReadingOnASlopeOwesTheTracksErrorToIt) {
  CalibrationBlocks cal;
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, pose_j[7] = {0.1, 0, 0, 0, 0, 0, 1}, lambda = 0.5;
  AnchoredObservation ao;
  ao.xy_i = Eigen::Vector2d(0.05, -0.02);
  ao.xy_j = Eigen::Vector2d(0.1, 0.03);
  ao.velocity_j = Eigen::Vector2d(0.0, 2.0);
  const double sigma = 1.0 / 400.0, kappa = 0.002, depth = 2.3;
  const Eigen::Vector2d gradient(3.0, 4.0);  // metres per normalized unit: 7.5, 10 mm per px at f = 400
  const auto residual = [&](bool from_slope, const Eigen::Vector2d& g) {
    EstimatorOptions o;
    o.depth_noise_from_slope = from_slope;
    o.split_depth_edges = false;  // the paper's factor: its depth row is the whitened residual itself
    WindowResiduals r(o, cal);
    r.setSigmaNormalized(sigma);
    r.setSigmaPerSpeed(kappa);
    Recorder rec;
    r.addObservation(ao, depth, g, nullptr, pose_i, pose_j, &lambda, rec.add());
    EXPECT_TRUE(is<DepthEdgeFactor>(rec.calls.front()));
    return Eigen::Vector3d(residualsOf(rec.calls.front()));
  };
  const Eigen::Vector3d plain = residual(false, gradient);
  ASSERT_GT(std::abs(plain.z()), 1e-3);
  const double along = kappa * gradient.dot(ao.velocity_j);
  const double slope_sigma = std::sqrt(sigma * sigma * gradient.squaredNorm() + along * along);
  const double model = EstimatorOptions().depth_noise.sigmaDepth(depth);
  const Eigen::Vector3d sloped = residual(true, gradient);
  const double ratio = model / std::hypot(model, slope_sigma);
  ASSERT_LT(ratio, 0.5);  // the slope's share dominates
  EXPECT_NEAR(sloped.z() / plain.z(), ratio, 1e-12);
  EXPECT_NEAR((sloped.head<2>() - plain.head<2>()).norm(), 0.0, 1e-12);
  EXPECT_EQ(residual(true, Eigen::Vector2d::Zero()), plain);
}

TEST(WindowResiduals, ALandmarkGetsItsDepthPriorThenOneFactorPerLaterObservation) {
  EstimatorOptions o;
  SlidingWindow w;
  sceneWindow(&w, o, 3);
  CalibrationBlocks cal;
  WindowResiduals r(o, cal);
  ceres::CauchyLoss loss(1.0);
  int checked_prior = 0, checked_plain = 0;
  for (auto& [id, lm] : w.landmarks().landmarks()) {
    if (lm.observations.size() < 3) continue;
    Recorder rec;
    r.addLandmark(w, lm, &loss, rec.add());
    const size_t later = lm.observations.size() - 1;
    if (lm.has_depth_prior) {
      ASSERT_EQ(rec.calls.size(), later + 1);
      EXPECT_TRUE(is<InverseDepthPrior>(rec.calls[0]));
      EXPECT_EQ(rec.calls[0].loss, nullptr);
      EXPECT_EQ(rec.calls[0].blocks, (std::vector<double*>{&lm.inverse_depth, cal.depth_scale}));
      ++checked_prior;
    } else {
      ASSERT_EQ(rec.calls.size(), later);
      ++checked_plain;
    }
    const size_t first = lm.has_depth_prior ? 1 : 0;
    for (size_t k = first; k < rec.calls.size(); ++k) {
      EXPECT_EQ(rec.calls[k].blocks[0], w.keyframeById(lm.anchorKeyframe())->pose);
      EXPECT_EQ(rec.calls[k].blocks[1], w.keyframeById(lm.observations[k - first + 1].keyframe_id)->pose);
      const bool with_depth = lm.observations[k - first + 1].depth_m > 0.0;
      EXPECT_EQ(is<RobustDepthEdgeFactor>(rec.calls[k]), with_depth);
      EXPECT_EQ(is<ReprojectionFactor>(rec.calls[k]), !with_depth);
    }
  }
  EXPECT_GT(checked_prior, 0);
  EXPECT_GT(checked_plain, 0);
}

// An assumed depth (EstimatorOptions::assumed_depth_m) holds λ by a prior about λ₀ of σ a
// fraction of λ₀ (assumed_inverse_depth_sigma), on λ alone and outside the robust loss, ahead
// of the observations' factors.
TEST(WindowResiduals, AnAssumedDepthIsHeldByAPriorOfAFractionOfItsInverseDepth) {
  EstimatorOptions o;
  SlidingWindow w;
  sceneWindow(&w, o, 3);
  CalibrationBlocks cal;
  WindowResiduals r(o, cal);
  ceres::CauchyLoss loss(1.0);
  Landmark* lm = nullptr;
  for (auto& [id, l] : w.landmarks().landmarks()) {
    if (l.observations.size() >= 3 && !l.has_depth_prior) lm = &l;
  }
  ASSERT_NE(lm, nullptr);
  const size_t later = lm->observations.size() - 1;
  lm->assumed_inverse_depth = 0.4;
  lm->inverse_depth = 0.6;
  Recorder rec;
  r.addLandmark(w, *lm, &loss, rec.add());
  ASSERT_EQ(rec.calls.size(), later + 1);
  EXPECT_TRUE(is<ScalarPrior>(rec.calls[0]));
  EXPECT_EQ(rec.calls[0].loss, nullptr);
  EXPECT_EQ(rec.calls[0].blocks, (std::vector<double*>{&lm->inverse_depth}));
  EXPECT_NEAR(residualsOf(rec.calls[0])[0], (0.6 - 0.4) / (o.assumed_inverse_depth_sigma * 0.4), 1e-12);
}

TEST(WindowResiduals, CalibrationBlocksAreConstantOrEstimatedWithTheirPriors) {
  EstimatorOptions o;
  o.td_sigma_s = 0.0;
  CalibrationBlocks cal;
  cal.setExtrinsic(test::sceneExtrinsic());
  WindowResiduals r(o, cal);
  PoseManifold manifold;
  {
    ceres::Problem p(borrowing());
    r.addCalibrationBlocks(p, &manifold, CalibrationEstimates{}, test::sceneExtrinsic());
    EXPECT_EQ(p.NumParameterBlocks(), 3);
    EXPECT_TRUE(p.IsParameterBlockConstant(cal.td));
    EXPECT_TRUE(p.IsParameterBlockConstant(cal.extrinsic));
    EXPECT_TRUE(p.IsParameterBlockConstant(cal.depth_scale));
    EXPECT_EQ(p.NumResidualBlocks(), 0);
    EXPECT_EQ(p.GetManifold(cal.extrinsic), &manifold);
  }
  {
    ceres::Problem p(borrowing());
    r.addCalibrationBlocks(p, &manifold, CalibrationEstimates{true, true, true}, test::sceneExtrinsic());
    EXPECT_FALSE(p.IsParameterBlockConstant(cal.td));
    EXPECT_FALSE(p.IsParameterBlockConstant(cal.extrinsic));
    EXPECT_FALSE(p.IsParameterBlockConstant(cal.depth_scale));
    std::vector<ceres::ResidualBlockId> ids;
    p.GetResidualBlocks(&ids);
    ASSERT_EQ(ids.size(), 2u);  // t_d has no prior
    EXPECT_NE(dynamic_cast<const PosePrior*>(p.GetCostFunctionForResidualBlock(ids[0])), nullptr);
    EXPECT_NE(dynamic_cast<const ScalarPrior*>(p.GetCostFunctionForResidualBlock(ids[1])), nullptr);
  }
  {
    // With td_sigma_s, t_d's prior about td_s comes first: one σ off it, a residual of 1.
    o.td_s = 0.004;
    o.td_sigma_s = 0.01;
    WindowResiduals with_td_prior(o, cal);
    ceres::Problem p(borrowing());
    with_td_prior.addCalibrationBlocks(p, &manifold, CalibrationEstimates{true, false, false}, test::sceneExtrinsic());
    std::vector<ceres::ResidualBlockId> ids;
    p.GetResidualBlocks(&ids);
    ASSERT_EQ(ids.size(), 1u);
    std::vector<double*> blocks;
    p.GetParameterBlocksForResidualBlock(ids[0], &blocks);
    ASSERT_EQ(blocks.size(), 1u);
    EXPECT_EQ(blocks[0], cal.td);
    cal.td[0] = 0.014;
    double residual = 0.0;
    ASSERT_TRUE(p.EvaluateResidualBlock(ids[0], false, nullptr, &residual, nullptr));
    EXPECT_NEAR(residual, 1.0, 1e-12);
    cal.td[0] = 0.0;
  }
  // What the window estimates under its options.
  EstimatorOptions e;
  e.estimate_td = true;
  e.estimate_extrinsic = true;
  e.estimate_depth_scale = true;
  const CalibrationEstimates all = CalibrationEstimates::ofWindow(e);
  EXPECT_TRUE(all.td && all.extrinsic && all.depth_scale);
  e.mode = EstimatorMode::fixed_depth;
  EXPECT_FALSE(CalibrationEstimates::ofWindow(e).depth_scale);
  EstimatorOptions held;
  held.estimate_td = false;
  held.estimate_extrinsic_rotation = false;
  const CalibrationEstimates none = CalibrationEstimates::ofWindow(held);
  EXPECT_FALSE(none.td || none.extrinsic || none.depth_scale || none.extrinsic_rotation);
  // The defaults: the time offset and the extrinsic's rotation.
  const CalibrationEstimates defaults = CalibrationEstimates::ofWindow(EstimatorOptions{});
  EXPECT_TRUE(defaults.td && defaults.extrinsic_rotation);
  EXPECT_FALSE(defaults.extrinsic || defaults.depth_scale);
}

TEST(WindowResiduals, TheExtrinsicsRotationAloneIsEstimatedOnARotationOnlyManifold) {
  EstimatorOptions o;
  o.estimate_extrinsic_rotation = true;
  o.td_sigma_s = 0.0;  // no prior on t_d: the extrinsic's is the one residual
  const CalibrationEstimates e = CalibrationEstimates::ofWindow(o);
  EXPECT_TRUE(e.extrinsic_rotation);
  EXPECT_FALSE(e.extrinsic);
  CalibrationBlocks cal;
  cal.setExtrinsic(test::sceneExtrinsic());
  WindowResiduals r(o, cal);
  PoseManifold manifold;
  ceres::Problem p(borrowing());
  r.addCalibrationBlocks(p, &manifold, e, test::sceneExtrinsic());
  EXPECT_FALSE(p.IsParameterBlockConstant(cal.extrinsic));
  EXPECT_NE(dynamic_cast<const RotationOnlyPoseManifold*>(p.GetManifold(cal.extrinsic)), nullptr);
  EXPECT_EQ(p.ParameterBlockTangentSize(cal.extrinsic), 3);
  std::vector<ceres::ResidualBlockId> ids;
  p.GetResidualBlocks(&ids);
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_NE(dynamic_cast<const PosePrior*>(p.GetCostFunctionForResidualBlock(ids[0])), nullptr);
  // With the full extrinsic asked for too, the full one wins.
  CalibrationEstimates both = e;
  both.extrinsic = true;
  ceres::Problem q(borrowing());
  r.addCalibrationBlocks(q, &manifold, both, test::sceneExtrinsic());
  EXPECT_EQ(q.GetManifold(cal.extrinsic), &manifold);
}

TEST(WindowResiduals, LandmarkFactorsSkipUnknownAndHoldFixedLambdasConstant) {
  EstimatorOptions o;
  SlidingWindow w;
  sceneWindow(&w, o, 3);
  Landmark* unknown = nullptr;
  for (auto& [id, lm] : w.landmarks().landmarks()) {
    if (lm.state == LambdaState::free && !lm.has_depth_prior && lm.observations.size() >= 2) {
      lm.state = LambdaState::unknown;
      unknown = &lm;
      break;
    }
  }
  ASSERT_NE(unknown, nullptr);
  CalibrationBlocks cal;
  WindowResiduals r(o, cal);
  PoseManifold manifold;
  ceres::CauchyLoss loss(1.0);
  ceres::Problem p(borrowing());
  addKeyframeBlocks(p, w, &manifold);
  r.addCalibrationBlocks(p, &manifold, CalibrationEstimates{}, Transform());
  addLandmarkFactors(p, w, r, &loss);
  int expected_residuals = 0, fixed = 0;
  for (auto& [id, lm] : w.landmarks().landmarks()) {
    if (lm.state == LambdaState::unknown || lm.observations.size() < 2) {
      EXPECT_FALSE(p.HasParameterBlock(&lm.inverse_depth)) << id;
      continue;
    }
    EXPECT_EQ(p.IsParameterBlockConstant(&lm.inverse_depth), lm.state == LambdaState::fixed) << id;
    fixed += lm.state == LambdaState::fixed ? 1 : 0;
    expected_residuals += static_cast<int>(lm.observations.size()) - 1 + (lm.has_depth_prior ? 1 : 0);
  }
  EXPECT_GT(fixed, 0);
  EXPECT_EQ(p.NumResidualBlocks(), expected_residuals);
}

TEST(WindowResiduals, ImuFactorsSkipLongIntervalsAndRelinearizeMovedBiases) {
  EstimatorOptions o;
  SlidingWindow w;
  sceneWindow(&w, o, 3);
  PoseManifold manifold;
  {
    ceres::Problem p(borrowing());
    addKeyframeBlocks(p, w, &manifold);
    addImuFactors(p, w, o);
    EXPECT_EQ(p.NumResidualBlocks(), 2);
    EXPECT_EQ(p.NumParameterBlocks(), 6);
    EXPECT_EQ(p.GetManifold(w[1].pose), &manifold);
  }
  // The first keyframe's gyro bias 0.005 rad/s off the second interval's: kept; 0.02: redone.
  NavState s1 = w[1].state();
  s1.gyro_bias += Eigen::Vector3d(0.005, 0, 0);
  w[1].setState(s1);
  const Eigen::Vector3d lin = w[2].preint->linearizationGyroBias();
  {
    ceres::Problem p(borrowing());
    addKeyframeBlocks(p, w, &manifold);
    addImuFactors(p, w, o);
  }
  EXPECT_EQ(w[2].preint->linearizationGyroBias(), lin);
  s1.gyro_bias += Eigen::Vector3d(0.015, 0, 0);
  w[1].setState(s1);
  {
    ceres::Problem p(borrowing());
    addKeyframeBlocks(p, w, &manifold);
    addImuFactors(p, w, o);
  }
  EXPECT_EQ(w[2].preint->linearizationGyroBias(), s1.gyro_bias);
  // An interval beyond kMaxImuFactorInterval_s gets no factor.
  PreintegrationOptions po;
  po.max_gap_s = 20.0;
  auto longest = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{}, po);
  ASSERT_EQ(longest->add({0, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)}), ImuSampleStatus::ok);
  ASSERT_EQ(longest->add({11 * kS, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)}), ImuSampleStatus::ok);
  w[2].preint = longest;
  ceres::Problem p(borrowing());
  addKeyframeBlocks(p, w, &manifold);
  addImuFactors(p, w, o);
  EXPECT_EQ(p.NumResidualBlocks(), 1);
}

// ---- WindowGauge ----------------------------------------------------------------------------

namespace {

// A window of four keyframes with turned, moving states (no landmarks).
void gaugeWindow(SlidingWindow* w) {
  for (int k = 0; k < 4; ++k) {
    NavState s = stateAt(Eigen::Vector3d(0.5 * k, 0.2 * k * k, 0.1 * k),
                         rotation(Eigen::Vector3d(0.1 * k, -0.05 * k, 0.3 * k + 0.2)), k * kS);
    s.v_w_b = Eigen::Vector3d(0.5, 0.4 * k, 0.1);
    s.accel_bias = Eigen::Vector3d(0.01, 0.02, 0.03) * k;
    s.gyro_bias = Eigen::Vector3d(0.001, -0.002, 0.003) * k;
    w->addKeyframe(makeFeatures(k * kS, {}), k * kS, s, nullptr, 0.3, 5.0);
  }
}

// The solver's drift: every keyframe turned by ψ about the vertical and shifted by t.
void moveWindow(SlidingWindow* w, double psi, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond R = yaw(psi);
  for (size_t k = 0; k < w->size(); ++k) {
    NavState s = (*w)[k].state();
    s.p_w_b = R * s.p_w_b + t;
    s.q_w_b = R * s.q_w_b;
    s.v_w_b = R * s.v_w_b;
    (*w)[k].setState(s);
  }
}

std::vector<NavState> states(const SlidingWindow& w) {
  std::vector<NavState> out;
  for (size_t k = 0; k < w.size(); ++k) out.push_back(w[k].state());
  return out;
}

double maxStateDifference(const std::vector<NavState>& a, const std::vector<NavState>& b) {
  double d = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    d = std::max({d, (a[k].p_w_b - b[k].p_w_b).norm(), rotationAngle(a[k].q_w_b, b[k].q_w_b),
                  (a[k].v_w_b - b[k].v_w_b).norm(), (a[k].accel_bias - b[k].accel_bias).norm(),
                  (a[k].gyro_bias - b[k].gyro_bias).norm()});
  }
  return d;
}

}  // namespace

TEST(WindowGauge, RestoreUndoesAShiftAndYawOfTheWholeWindow) {
  EstimatorOptions o;
  ASSERT_TRUE(o.hold_window_gauge);
  ASSERT_EQ(o.window_gauge_sigma_m, 0.0);
  SlidingWindow w;
  gaugeWindow(&w);
  const std::vector<NavState> before = states(w);
  WindowGauge gauge(o);
  ceres::Problem p(borrowing());
  gauge.addSoftPrior(p, w, true, false);
  EXPECT_EQ(p.NumResidualBlocks(), 0);  // the hard hold adds no factor
  moveWindow(&w, 0.3, Eigen::Vector3d(0.2, -0.1, 0.05));
  // ...and the solve also moved keyframe 2 relative to the others.
  NavState s2 = w[2].state();
  s2.p_w_b += Eigen::Vector3d(0.01, 0.0, 0.0);
  w[2].setState(s2);
  const Transform rel_before = w[0].T_w_b().inverse() * w[2].T_w_b();
  EstimatorStats stats;
  gauge.restoreAfterSolve(w, true, false, &stats);
  EXPECT_EQ(stats.gauge_holds, 1);
  EXPECT_NEAR(stats.gauge_hold_turn_rad, -0.3, 1e-12);
  EXPECT_NEAR(stats.gauge_hold_shift_m,
              (yaw(0.3) * before[0].p_w_b + Eigen::Vector3d(0.2, -0.1, 0.05) - before[0].p_w_b).norm(), 1e-12);
  const std::vector<NavState> after = states(w);
  EXPECT_LT((after[0].p_w_b - before[0].p_w_b).norm(), 1e-12);  // the oldest keyframe back
  EXPECT_LT(rotationAngle(after[0].q_w_b, before[0].q_w_b), 1e-12);
  for (size_t k : {1, 3}) {  // the rigid part of the move is undone exactly
    EXPECT_LT((after[k].p_w_b - before[k].p_w_b).norm(), 1e-12) << k;
    EXPECT_LT(rotationAngle(after[k].q_w_b, before[k].q_w_b), 1e-12) << k;
    EXPECT_LT((after[k].v_w_b - before[k].v_w_b).norm(), 1e-12) << k;
    EXPECT_EQ(after[k].accel_bias, before[k].accel_bias) << k;
  }
  const Transform rel_after = w[0].T_w_b().inverse() * w[2].T_w_b();  // relative poses unchanged
  EXPECT_LT((rel_after.translation() - rel_before.translation()).norm(), 1e-12);
  EXPECT_LT(rotationAngle(rel_after.rotation(), rel_before.rotation()), 1e-12);
  EXPECT_NEAR((after[2].p_w_b - before[2].p_w_b).norm(), 0.01, 1e-12);
}

TEST(WindowGauge, NoHoldWithoutAPriorWithAMapOrASoftGauge) {
  const auto moved_back = [&](const EstimatorOptions& o, bool has_prior, bool on_map, int* factors) {
    SlidingWindow copy;
    gaugeWindow(&copy);
    WindowGauge gauge(o);
    ceres::Problem p(borrowing());
    PoseManifold m;
    addKeyframeBlocks(p, copy, &m);
    gauge.fixWithoutPrior(p, copy, has_prior);
    EXPECT_EQ(p.IsParameterBlockConstant(copy.front().pose), !has_prior);
    gauge.addSoftPrior(p, copy, has_prior, on_map);
    *factors = p.NumResidualBlocks();
    if (*factors == 1) {
      std::vector<ceres::ResidualBlockId> ids;
      p.GetResidualBlocks(&ids);
      EXPECT_NE(dynamic_cast<const HeadingPositionPrior*>(p.GetCostFunctionForResidualBlock(ids[0])), nullptr);
    }
    const std::vector<NavState> before = states(copy);
    moveWindow(&copy, 0.2, Eigen::Vector3d(0.1, 0.1, 0.0));
    EstimatorStats stats;
    gauge.restoreAfterSolve(copy, has_prior, on_map, &stats);
    return stats.gauge_holds == 1 && maxStateDifference(states(copy), before) < 1e-12;
  };
  EstimatorOptions o;
  int factors = -1;
  EXPECT_TRUE(moved_back(o, true, false, &factors));
  EXPECT_EQ(factors, 0);
  EXPECT_FALSE(moved_back(o, false, false, &factors));  // no prior: the oldest pose was constant
  EXPECT_EQ(factors, 0);
  EXPECT_FALSE(moved_back(o, true, true, &factors));  // the map holds it, softly
  EXPECT_EQ(factors, 1);
  EstimatorOptions soft;
  soft.window_gauge_sigma_m = 0.005;
  EXPECT_FALSE(moved_back(soft, true, false, &factors));
  EXPECT_EQ(factors, 1);
  EXPECT_FALSE(moved_back(soft, false, false, &factors));
  EXPECT_EQ(factors, 0);
  EstimatorOptions free_gauge;
  free_gauge.hold_window_gauge = false;
  EXPECT_FALSE(moved_back(free_gauge, true, false, &factors));
  EXPECT_EQ(factors, 0);
}

TEST(WindowGauge, ProjectedPriorIsFlatAlongTheFourGaugeDirections) {
  SlidingWindow w;
  gaugeWindow(&w);
  double lambda = 0.4;
  CalibrationBlocks cal;
  // A prior over two keyframes, a λ and the extrinsic, with a dense random J.
  LinearizedPrior prior;
  prior.blocks = {w[1].pose, w[1].speed_bias, &lambda, w[2].pose, w[2].speed_bias, cal.extrinsic};
  prior.ambient_sizes = {7, 9, 1, 7, 9, 7};
  int offset = 0;
  for (double* b : prior.blocks) {
    const int ambient = b == &lambda ? 1 : (b == w[1].speed_bias || b == w[2].speed_bias ? 9 : 7);
    prior.tangent_offsets.push_back(offset);
    offset += ambient == 7 ? 6 : ambient;
    prior.x0.emplace_back(b, b + ambient);
  }
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  prior.J = Eigen::MatrixXd::NullaryExpr(offset, offset, [&]() { return g(rng); });
  prior.r0 = Eigen::VectorXd::Zero(offset);
  const Eigen::MatrixXd J_before = prior.J;
  WindowGauge::projectGaugeOutOfPrior(prior, w);

  // The gauge directions by moving the window itself: x ⊟ x₀ of each block (right
  // perturbation on the attitude) per unit of shift or turn, by central differences.
  const auto direction = [&](double psi, const Eigen::Vector3d& t) {
    const double eps = 1e-5;
    const auto tangent = [&](double step) {
      SlidingWindow moved;
      gaugeWindow(&moved);
      moveWindow(&moved, step * psi, step * t);
      Eigen::VectorXd d = Eigen::VectorXd::Zero(offset);
      for (size_t k = 1; k <= 2; ++k) {
        const int pose_col = prior.tangent_offsets[k == 1 ? 0 : 3];
        const int sb_col = prior.tangent_offsets[k == 1 ? 1 : 4];
        const NavState a = w[k].state(), b = moved[k].state();
        d.segment<3>(pose_col) = b.p_w_b - a.p_w_b;
        d.segment<3>(pose_col + 3) = logQuaternion(a.q_w_b.conjugate() * b.q_w_b);
        d.segment<3>(sb_col) = b.v_w_b - a.v_w_b;
      }
      return d;
    };
    return Eigen::VectorXd((tangent(eps) - tangent(-eps)) / (2.0 * eps));
  };
  const double scale = J_before.norm();
  for (const auto& [psi, t] : std::vector<std::pair<double, Eigen::Vector3d>>{{0.0, Eigen::Vector3d::UnitX()},
                                                                              {0.0, Eigen::Vector3d::UnitY()},
                                                                              {0.0, Eigen::Vector3d::UnitZ()},
                                                                              {1.0, Eigen::Vector3d::Zero()}}) {
    const Eigen::VectorXd d = direction(psi, t);
    ASSERT_GT(d.norm(), 0.5);
    EXPECT_GT((J_before * d).norm(), 0.1 * scale / std::sqrt(offset) * d.norm());  // not flat before
    EXPECT_LT((prior.J * d).norm(), 1e-6 * scale * d.norm()) << "psi " << psi << " t " << t.transpose();
  }
  // Directions orthogonal to the gauge (a bias, the λ, the extrinsic) keep what the prior said.
  for (const int col : {prior.tangent_offsets[1] + 4, prior.tangent_offsets[2], prior.tangent_offsets[5] + 2}) {
    EXPECT_LT((prior.J.col(col) - J_before.col(col)).norm(), 1e-12 * scale) << col;
  }
}

// ---- marginalization ------------------------------------------------------------------------

namespace {

bool contains(const std::vector<double*>& v, const double* b) {
  return std::find(v.begin(), v.end(), b) != v.end();
}

int tangentOf(int ambient) {
  return ambient == 7 ? 6 : ambient;
}

// The information the prior should carry: the same factors in a ceres::Problem, its Jacobian
// (tangent spaces) evaluated densely, H = JᵀJ, the marginalized blocks eliminated by a dense
// Schur complement. Kept blocks in `kept` order.
Eigen::MatrixXd denseSchur(const SlidingWindow& w, const WindowResiduals& residuals, CalibrationBlocks& cal,
                           const EstimatorOptions& o, const std::vector<double*>& kept, int* marg_dim_out) {
  ceres::Problem p(borrowing());
  PoseManifold m;
  ceres::CauchyLoss loss(o.robust_loss_scale);
  SlidingWindow& win = const_cast<SlidingWindow&>(w);
  for (size_t k = 0; k < win.size(); ++k) p.AddParameterBlock(win[k].pose, 7, &m);
  p.AddParameterBlock(cal.extrinsic, 7, &m);
  const Keyframe& k0 = w.front();
  p.AddResidualBlock(new ImuFactor(w[1].preint, gravityVector(o.g_norm)), nullptr, win[0].pose, win[0].speed_bias,
                     win[1].pose, win[1].speed_bias);
  std::vector<double*> marg = {win[0].pose, win[0].speed_bias};
  for (auto& [id, lm] : win.landmarks().landmarks()) {
    if (lm.state == LambdaState::unknown || lm.anchorKeyframe() != k0.id || lm.observations.size() < 2) continue;
    if (!o.marginalize_continuing_landmarks && lm.observations.size() >= 3) continue;
    residuals.addLandmark(w, lm, &loss, addTo(p));
    if (lm.state == LambdaState::fixed) {
      p.SetParameterBlockConstant(&lm.inverse_depth);
    } else {
      marg.push_back(&lm.inverse_depth);
    }
  }
  for (double* c : {cal.td, cal.extrinsic, cal.depth_scale}) {
    if (p.HasParameterBlock(c) && !contains(kept, c)) p.SetParameterBlockConstant(c);
  }
  std::vector<double*> order = marg;
  order.insert(order.end(), kept.begin(), kept.end());
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  ceres::CRSMatrix crs;
  p.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) J(r, crs.cols[i]) = crs.values[i];
  }
  int marg_dim = 0;
  for (double* b : marg) marg_dim += tangentOf(p.ParameterBlockSize(b));
  *marg_dim_out = marg_dim;
  const Eigen::MatrixXd H = J.transpose() * J;
  const int keep_dim = static_cast<int>(H.rows()) - marg_dim;
  const Eigen::MatrixXd Hmm = H.topLeftCorner(marg_dim, marg_dim);
  const Eigen::MatrixXd Hkm = H.bottomLeftCorner(keep_dim, marg_dim);
  return H.bottomRightCorner(keep_dim, keep_dim) - Hkm * Hmm.ldlt().solve(Hkm.transpose());
}

struct MargCase {
  EstimatorOptions o;
  SlidingWindow w;
  CalibrationBlocks cal;
  Scene scene;
  std::unique_ptr<WindowResiduals> residuals;
  explicit MargCase(const EstimatorOptions& options, int keyframes = 3) : o(options) {
    scene = sceneWindow(&w, o, keyframes);
    cal.setExtrinsic(scene.T_b_c);
    residuals = std::make_unique<WindowResiduals>(o, cal);
    residuals->setSigmaNormalized(1.0 / test::kSceneFocal);
  }
};

// The information a prior holds on `dim` tangent coordinates of `block` from `first` on:
// the trace of that diagonal block of JᵀJ.
double informationOn(const LinearizedPrior& p, const double* block, int first, int dim) {
  const auto it = std::find(p.blocks.begin(), p.blocks.end(), block);
  EXPECT_NE(it, p.blocks.end());
  const int col = p.tangent_offsets[static_cast<size_t>(it - p.blocks.begin())] + first;
  return (p.J.middleCols(col, dim).transpose() * p.J.middleCols(col, dim)).trace();
}

}  // namespace

TEST(MarginalizeOldestKeyframe, PriorIsOnTheKeptBlocksOnly) {
  EstimatorOptions held;  // the calibration constant
  held.estimate_td = false;
  held.estimate_extrinsic_rotation = false;
  MargCase c{held};
  bool on_map = false;
  const std::shared_ptr<LinearizedPrior> prior =
      marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, c.o, &on_map);
  ASSERT_NE(prior, nullptr);
  EXPECT_FALSE(on_map);
  EXPECT_FALSE(contains(prior->blocks, c.w[0].pose));
  EXPECT_FALSE(contains(prior->blocks, c.w[0].speed_bias));
  EXPECT_TRUE(contains(prior->blocks, c.w[1].pose));
  EXPECT_TRUE(contains(prior->blocks, c.w[1].speed_bias));
  EXPECT_TRUE(contains(prior->blocks, c.w[2].pose));         // landmarks of k0 seen from k2
  EXPECT_FALSE(contains(prior->blocks, c.w[2].speed_bias));  // no factor of k0 touches it
  EXPECT_FALSE(contains(prior->blocks, c.cal.td));           // constant calibration is not in the prior
  EXPECT_FALSE(contains(prior->blocks, c.cal.extrinsic));
  EXPECT_FALSE(contains(prior->blocks, c.cal.depth_scale));
  for (const auto& [id, lm] : c.w.landmarks().landmarks()) {
    if (lm.anchorKeyframe() == c.w[0].id) {
      EXPECT_FALSE(contains(prior->blocks, &lm.inverse_depth)) << id;
    }
  }
  // Estimated calibration stays in it.
  EstimatorOptions e;
  e.estimate_td = true;
  e.estimate_extrinsic = true;
  e.estimate_depth_scale = true;
  MargCase d(e);
  const auto p2 = marginalizeOldestKeyframe(d.w, nullptr, *d.residuals, d.cal, d.o, &on_map);
  ASSERT_NE(p2, nullptr);
  EXPECT_TRUE(contains(p2->blocks, d.cal.td));
  EXPECT_TRUE(contains(p2->blocks, d.cal.extrinsic));
  EXPECT_TRUE(contains(p2->blocks, d.cal.depth_scale));
}

TEST(MarginalizeOldestKeyframe, InformationIsTheSchurComplementOfItsFactors) {
  for (const bool estimate_td : {false, true}) {
    EstimatorOptions o;
    o.estimate_td = estimate_td;
    MargCase c(o);
    bool on_map = false;
    const auto prior = marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, c.o, &on_map);
    ASSERT_NE(prior, nullptr);
    int marg_dim = 0;
    const Eigen::MatrixXd S = denseSchur(c.w, *c.residuals, c.cal, c.o, prior->blocks, &marg_dim);
    const Eigen::MatrixXd info = prior->J.transpose() * prior->J;
    ASSERT_EQ(S.rows(), info.rows());
    EXPECT_GT(marg_dim, 15);  // the pose, the speed and biases, and inverse depths
    // Measured 8e-13 of the largest entry (2.5e7).
    const double scale = S.cwiseAbs().maxCoeff();
    EXPECT_LT((info - S).cwiseAbs().maxCoeff(), 1e-9 * scale) << "estimate_td " << estimate_td;
  }
}

TEST(MarginalizeOldestKeyframe, ContinuingLandmarksLeftOutOnRequest) {
  EstimatorOptions o;
  o.marginalize_continuing_landmarks = false;
  MargCase c(o);
  // A third of the landmarks leave after k1: seen by k0 and k1 only, they end with k0.
  int ending = 0, continuing = 0;
  for (auto& [id, lm] : c.w.landmarks().landmarks()) {
    if (lm.anchorKeyframe() != c.w[0].id || lm.observations.size() != 3) continue;
    if (id % 3 == 0) {
      lm.observations.pop_back();
      ++ending;
    } else {
      ++continuing;
    }
  }
  ASSERT_GT(ending, 10);
  ASSERT_GT(continuing, 10);
  bool on_map = false;
  const auto prior = marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, c.o, &on_map);
  ASSERT_NE(prior, nullptr);
  // Only landmarks seen by k0 and k1 alone go in: nothing of k2.
  EXPECT_FALSE(contains(prior->blocks, c.w[2].pose));
  int marg_dim = 0;
  const Eigen::MatrixXd S = denseSchur(c.w, *c.residuals, c.cal, c.o, prior->blocks, &marg_dim);
  const Eigen::MatrixXd info = prior->J.transpose() * prior->J;
  EXPECT_LT((info - S).cwiseAbs().maxCoeff(), 1e-9 * S.cwiseAbs().maxCoeff());
}

TEST(MarginalizeOldestKeyframe, MapObservationsAnchorThePriorToTheMap) {
  MargCase c{EstimatorOptions{}};
  const Transform T_w_c0 = c.w[0].T_w_c(c.scene.T_b_c);
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d p_w = c.scene.points_w[static_cast<size_t>(k)];
    c.w[0].map_observations.push_back({p_w, test::project(T_w_c0, p_w)});
  }
  bool on_map = false;
  const auto prior = marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, c.o, &on_map);
  ASSERT_NE(prior, nullptr);
  EXPECT_TRUE(on_map);
  // No map observations: the flag is left as it was.
  MargCase d{EstimatorOptions{}};
  bool still = false;
  marginalizeOldestKeyframe(d.w, nullptr, *d.residuals, d.cal, d.o, &still);
  EXPECT_FALSE(still);
}

TEST(MarginalizeOldestKeyframe, APreviousPriorIsCarriedOn) {
  // Marginalize k0, remove it, marginalize k1 (the new oldest) with that prior: the second
  // prior keeps nothing of k0 or k1, and its information includes the first prior's.
  MargCase c{EstimatorOptions{}, 4};
  SlidingWindow& w = c.w;
  bool on_map = false;
  const auto first = marginalizeOldestKeyframe(w, nullptr, *c.residuals, c.cal, c.o, &on_map);
  ASSERT_NE(first, nullptr);
  const double* k1_pose = w[1].pose;
  w.removeOldest(c.scene.T_b_c, DepthPolicy(c.o), 1.0);
  ASSERT_EQ(w.front().pose, k1_pose);
  const auto second = marginalizeOldestKeyframe(w, first, *c.residuals, c.cal, c.o, &on_map);
  ASSERT_NE(second, nullptr);
  EXPECT_FALSE(contains(second->blocks, k1_pose));
  EXPECT_TRUE(contains(second->blocks, w[1].pose));
  EXPECT_TRUE(contains(second->blocks, w[1].speed_bias));
  const auto without = marginalizeOldestKeyframe(w, nullptr, *c.residuals, c.cal, c.o, &on_map);
  ASSERT_NE(without, nullptr);
  // The first prior adds information on what both keep: the new oldest keyframe's pose.
  EXPECT_GT(informationOn(*second, w[1].pose, 0, 6), informationOn(*without, w[1].pose, 0, 6));
}

// With accel_bias_prior_sigma, the first marginalization (no prior yet) carries the prior on the
// oldest keyframe's accelerometer bias into what the next keyframe keeps, through the IMU
// factor's bias random walk; with a prior already there (which carries it) it adds nothing,
// nor without the option.
TEST(MarginalizeOldestKeyframe, TheFirstPriorCarriesTheAccelerometerBiasPrior) {
  MargCase c{EstimatorOptions{}, 4};
  EstimatorOptions& o = c.o;
  bool on_map = false;
  const Eigen::Vector3d b0 = Eigen::Vector3d::Zero();
  // The information on the accelerometer-bias rows (3-5) of keyframe 1's speed-and-biases block.
  const auto biasInfo = [&](const LinearizedPrior& p) { return informationOn(p, c.w[1].speed_bias, 3, 3); };
  const auto without = marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, o, &on_map);
  ASSERT_NE(without, nullptr);
  o.accel_bias_prior_sigma = 0.0;
  const auto unset = marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, o, &on_map, &b0);  // none
  EXPECT_NEAR(biasInfo(*unset), biasInfo(*without), 1e-9 * biasInfo(*without));
  o.accel_bias_prior_sigma = 0.05;
  const auto with = marginalizeOldestKeyframe(c.w, nullptr, *c.residuals, c.cal, o, &on_map, &b0);
  ASSERT_NE(with, nullptr);
  // The bias random walk over one keyframe interval is far tighter than 5 cm/s²: keyframe 1's
  // bias gets nearly all of the prior's information, 1/σ² per axis.
  EXPECT_NEAR(biasInfo(*with) - biasInfo(*without), 3.0 / (0.05 * 0.05), 0.02 * 3.0 / (0.05 * 0.05));
  const auto carried = marginalizeOldestKeyframe(c.w, without, *c.residuals, c.cal, o, &on_map, &b0);
  const auto carried_plain = marginalizeOldestKeyframe(c.w, without, *c.residuals, c.cal, o, &on_map);
  EXPECT_NEAR(biasInfo(*carried), biasInfo(*carried_plain), 1e-9 * biasInfo(*carried_plain));
}

// ---- frame refinement -----------------------------------------------------------------------

namespace {

struct RefineCase {
  EstimatorOptions o;
  SlidingWindow w;
  CalibrationBlocks cal;
  Scene scene;
  std::unique_ptr<WindowResiduals> residuals;
  PoseManifold manifold;
  int64_t t = 0;
  NavState truth;
  RefineCase() {
    scene = sceneWindow(&w, o, 3);
    cal.setExtrinsic(scene.T_b_c);
    residuals = std::make_unique<WindowResiduals>(o, cal);
    residuals->setSigmaNormalized(1.0 / test::kSceneFocal);
    t = w.back().t_ns + 40 * test::kSceneImuDtNs;  // 0.1 s after the newest keyframe
    truth = scene.trueState(t);
  }
  NavState refine(const FrameFeatures& f, const NavState& predicted, int* used,
                  const FrameRefinementLimits& limits = {}) {
    return refineFrame(w, f, predicted, scene.preintegrate(w.back().t_ns, t), *residuals, cal, &manifold, o, used,
                       limits);
  }
  NavState offBy(const Eigen::Vector3d& dp, const Eigen::Vector3d& dtheta) const {
    NavState p = truth;
    p.p_w_b += dp;
    p.q_w_b = (p.q_w_b * expQuaternion(dtheta)).normalized();
    return p;
  }
};

}  // namespace

TEST(RefineFrame, PullsAPerturbedPredictionToTheTruth) {
  RefineCase c;
  const NavState predicted = c.offBy({0.03, -0.02, 0.01}, {0.01, -0.01, 0.005});
  int used = 0;
  const FrameFeatures f = c.scene.features(c.t);
  const NavState r = c.refine(f, predicted, &used);
  EXPECT_GT(used, 50);
  EXPECT_EQ(used, c.w.countUsableLandmarks(f));
  EXPECT_LT((r.p_w_b - c.truth.p_w_b).norm(), 1e-6);  // measured 1.5e-8 m from 3.7 cm off
  EXPECT_LT(rotationAngle(r.q_w_b, c.truth.q_w_b), 1e-6);
  EXPECT_EQ(r.t_ns, predicted.t_ns);
}

TEST(RefineFrame, TooFewLandmarksReturnThePrediction) {
  RefineCase c;
  const NavState predicted = c.offBy({0.03, -0.02, 0.01}, {0.01, -0.01, 0.005});
  FrameFeatures f = c.scene.features(c.t);
  f.features.resize(static_cast<size_t>(c.o.min_tracked_landmarks - 1));
  int used = 0;
  const NavState r = c.refine(f, predicted, &used);
  EXPECT_EQ(used, c.o.min_tracked_landmarks - 1);
  EXPECT_EQ(r.p_w_b, predicted.p_w_b);
  EXPECT_EQ(r.q_w_b.coeffs(), predicted.q_w_b.coeffs());
  // One more and it refines.
  f = c.scene.features(c.t);
  f.features.resize(static_cast<size_t>(c.o.min_tracked_landmarks));
  const NavState s = c.refine(f, predicted, &used);
  EXPECT_LT((s.p_w_b - c.truth.p_w_b).norm(), 0.25 * (predicted.p_w_b - c.truth.p_w_b).norm());
}

TEST(RefineFrame, ACorrectionBeyondTheLimitReturnsThePrediction) {
  RefineCase c;
  const NavState predicted = c.offBy({0.2, 0.0, 0.0}, Eigen::Vector3d::Zero());
  const FrameFeatures f = c.scene.features(c.t);
  int used = 0;
  const NavState free_solve = c.refine(f, predicted, &used);
  ASSERT_LT((free_solve.p_w_b - c.truth.p_w_b).norm(), 0.01);  // the solve does move it 0.2 m
  FrameRefinementLimits tight;
  tight.max_correction_m = 0.1;
  const NavState r = c.refine(f, predicted, &used, tight);
  EXPECT_EQ(r.p_w_b, predicted.p_w_b);
}

// ---- HealthMonitor ----------------------------------------------------------------------------

TEST(HealthMonitor, AgreesWithTracksAtTheThresholds) {
  EstimatorOptions o;
  ASSERT_EQ(o.min_tracked_landmarks, 8);
  HealthMonitor h(o);
  KeptReprojections k;
  k.multi_view_inliers = 8;
  k.rejected = 8;
  EXPECT_TRUE(h.agreesWithTracks(k));
  k.rejected = 9;
  EXPECT_FALSE(h.agreesWithTracks(k));
  k.multi_view_inliers = 7;
  k.rejected = 0;
  EXPECT_FALSE(h.agreesWithTracks(k));
}

TEST(HealthMonitor, RejectedTracksTooLongCountsFromTheSessionStartOrTheLastAgreement) {
  EstimatorOptions o;
  ASSERT_EQ(o.max_imu_only_s, 2.0);
  HealthMonitor h(o);
  KeptReprojections bad;  // 0 inliers
  KeptReprojections good;
  good.multi_view_inliers = 20;
  h.startSession(10 * kS);
  EXPECT_EQ(h.sessionStart(), 10 * kS);
  EXPECT_FALSE(h.rejectedTracksTooLong(bad, 11 * kS));
  EXPECT_FALSE(h.rejectedTracksTooLong(bad, 12 * kS));  // exactly 2 s: not more
  EXPECT_TRUE(h.rejectedTracksTooLong(bad, 12 * kS + 1'000'000));
  EXPECT_FALSE(h.rejectedTracksTooLong(good, 13 * kS));  // agreement resets the clock
  EXPECT_FALSE(h.rejectedTracksTooLong(bad, 14 * kS + 900'000'000));
  EXPECT_TRUE(h.rejectedTracksTooLong(bad, 15 * kS + 100'000'000));
  // A new session: the clock starts with it, not at the older agreement.
  h.startSession(20 * kS);
  EXPECT_FALSE(h.rejectedTracksTooLong(bad, 21 * kS + 900'000'000));
  EXPECT_TRUE(h.rejectedTracksTooLong(bad, 22 * kS + 100'000'000));
}

namespace {

// Two keyframes: `prev`, then `last`.
SlidingWindow twoKeyframes(const NavState& prev, const NavState& last) {
  SlidingWindow w;
  w.addKeyframe(makeFeatures(0, {}), 0, prev, nullptr, 0.3, 5.0);
  w.addKeyframe(makeFeatures(kS, {}), kS, last, nullptr, 0.3, 5.0);
  return w;
}

std::string failureOf(const EstimatorOptions& o, const NavState& last, const Transform& T_b_c = Transform(),
                      double depth_scale = 1.0, const NavState& prev = NavState{}, double td_s = 0.0) {
  const HealthMonitor h(o);
  return h.detectFailure(twoKeyframes(prev, last), T_b_c, Transform(), depth_scale, td_s);
}

}  // namespace

TEST(WindowProblem, SolverOptionsFollowTheEstimatorOptions) {
  EstimatorOptions o;
  o.levenberg_marquardt = false;
  o.max_solver_time_s = 0.4;
  o.num_threads = 2;
  ceres::Solver::Options so = windowSolverOptions(o, 7);
  EXPECT_EQ(so.linear_solver_type, ceres::DENSE_SCHUR);
  EXPECT_EQ(so.trust_region_strategy_type, ceres::DOGLEG);
  EXPECT_EQ(so.max_num_iterations, 7);
  EXPECT_EQ(so.max_solver_time_in_seconds, 0.4);
  EXPECT_EQ(so.num_threads, 2);
  EXPECT_EQ(so.logging_type, ceres::SILENT);
  o.levenberg_marquardt = true;
  EXPECT_EQ(windowSolverOptions(o, 7).trust_region_strategy_type, ceres::LEVENBERG_MARQUARDT);
}

TEST(HealthMonitor, EachFailureTriggersAboveItsThresholdOnly) {
  const EstimatorOptions o;
  EXPECT_EQ(failureOf(o, NavState{}), "");
  // Each check with a state just below its default threshold (no failure) and just above it
  // (the failure named).
  struct Case {
    const char* what;
    std::function<void(NavState&, double)> set;
    double below, above;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"accelerometer bias, 2.5 m/s²", [](NavState& s, double x) { s.accel_bias = Eigen::Vector3d(0, 0, x); }, 2.49,
       2.51, "accelerometer bias 2.51"},
      {"gyroscope bias, 1 rad/s", [](NavState& s, double x) { s.gyro_bias = Eigen::Vector3d(x, 0, 0); }, 0.99, 1.01,
       "gyroscope bias"},
      {"speed, 10 m/s", [](NavState& s, double x) { s.v_w_b = Eigen::Vector3d(0, x, 0); }, 9.99, 10.01, "speed"},
      {"position jump, 3 m", [](NavState& s, double x) { s.p_w_b = Eigen::Vector3d(x, 0, 0); }, 2.99, 3.01,
       "position jump"},
      {"rotation jump, 60°",
       [](NavState& s, double deg) { s.q_w_b = rotation(Eigen::Vector3d(0, deg * M_PI / 180, 0)); }, 59.9, 60.1,
       "rotation jump"},
  };
  for (const Case& c : cases) {
    NavState s;
    c.set(s, c.below);
    EXPECT_EQ(failureOf(o, s), "") << c.what;
    c.set(s, c.above);
    EXPECT_NE(failureOf(o, s).find(c.message), std::string::npos) << c.what << ": " << failureOf(o, s);
  }
  NavState s;
  s.p_w_b.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(failureOf(o, s).find("non-finite state"), std::string::npos);
}

TEST(HealthMonitor, OnlineCalibrationRunsAwayBeyondFiveSigmas) {
  EstimatorOptions o;
  o.estimate_extrinsic_rotation = false;
  o.extrinsic_sigma_deg = 3.0;
  const NavState s;
  // The extrinsic: 5 × 0.02 m and 5 × 3°, checked only while it is estimated.
  const Transform moved_099(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.099, 0, 0));
  const Transform moved_101(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.101, 0, 0));
  const Transform turned_149(rotation(Eigen::Vector3d(0, 0, 14.9 * M_PI / 180)), Eigen::Vector3d::Zero());
  const Transform turned_151(rotation(Eigen::Vector3d(0, 0, 15.1 * M_PI / 180)), Eigen::Vector3d::Zero());
  EXPECT_EQ(failureOf(o, s, moved_101), "");
  o.estimate_extrinsic = true;
  EXPECT_EQ(failureOf(o, s, moved_099), "");
  EXPECT_NE(failureOf(o, s, moved_101).find("extrinsic estimate"), std::string::npos);
  EXPECT_EQ(failureOf(o, s, turned_149), "");
  EXPECT_NE(failureOf(o, s, turned_151).find("extrinsic estimate"), std::string::npos);
  // The depth scale: 5 × 0.03 about 1, checked where it is estimated.
  EstimatorOptions d;
  EXPECT_EQ(failureOf(d, s, Transform(), 1.3), "");
  d.estimate_depth_scale = true;
  EXPECT_EQ(failureOf(d, s, Transform(), 1.149), "");
  EXPECT_EQ(failureOf(d, s, Transform(), 0.851), "");
  EXPECT_NE(failureOf(d, s, Transform(), 1.151).find("depth scale estimate"), std::string::npos);
  EXPECT_NE(failureOf(d, s, Transform(), 0.849).find("depth scale estimate"), std::string::npos);
  d.mode = EstimatorMode::fixed_depth;
  EXPECT_EQ(failureOf(d, s, Transform(), 1.3), "");
  // The time offset: 5 × 0.01 s about td_s, checked where it is estimated with a prior.
  EstimatorOptions t;
  t.td_s = 0.02;
  t.td_sigma_s = 0.0;
  EXPECT_EQ(failureOf(t, s, Transform(), 1.0, NavState{}, 0.5), "");
  t.td_sigma_s = 0.01;
  EXPECT_EQ(failureOf(t, s, Transform(), 1.0, NavState{}, 0.069), "");
  EXPECT_EQ(failureOf(t, s, Transform(), 1.0, NavState{}, -0.029), "");
  EXPECT_NE(failureOf(t, s, Transform(), 1.0, NavState{}, 0.071).find("time offset estimate"), std::string::npos);
  EXPECT_NE(failureOf(t, s, Transform(), 1.0, NavState{}, -0.031).find("time offset estimate"), std::string::npos);
  t.estimate_td = false;
  EXPECT_EQ(failureOf(t, s, Transform(), 1.0, NavState{}, 0.5), "");
}

TEST(HealthMonitor, ImuChi2PerDofIsNearZeroOnExactStates) {
  EstimatorOptions o;
  SlidingWindow w;
  sceneWindow(&w, o, 4);
  const Eigen::Vector3d g = gravityVector(o.g_norm);
  const double exact = HealthMonitor::imuChi2PerDof(w, g);
  EXPECT_LT(exact, 1e-5);  // measured 9e-8: the mid-point rule's discretization at 400 Hz
  NavState s = w[2].state();
  s.v_w_b += Eigen::Vector3d(0.05, 0, 0);
  w[2].setState(s);
  EXPECT_GT(HealthMonitor::imuChi2PerDof(w, g), 1.0);
  SlidingWindow one;
  one.addKeyframe(makeFeatures(0, {}), 0, NavState{}, nullptr, 0.3, 5.0);
  EXPECT_EQ(HealthMonitor::imuChi2PerDof(one, g), 0.0);
}
