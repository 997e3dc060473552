// The factors used on their own: the fixed-calibration forms (factors/fixed_calibration.h)
// against numeric differentiation and against the general factors with constant blocks, the
// pose-block helpers (factors/pose_blocks.h), and the marginalizer's ownership of the costs
// handed over to it (factors/marginalization.h).
#include "factor_test_helpers.h"

#include <rgbdvio/error.h>
#include <rgbdvio/factors/fixed_calibration.h>
#include <rgbdvio/factors/marginalization.h>
#include <rgbdvio/factors/pose_blocks.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/scalar_prior.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/factors/vision_factors.h>
#include <rgbdvio/geometry/so3.h>

#include <ceres/crs_matrix.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/product_manifold.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::blockPointers;
using rgbdvio::test::Blocks;
using rgbdvio::test::expectJacobiansMatch;
using rgbdvio::test::movedExtrinsicBlock;
using rgbdvio::test::poseBlock;
using rgbdvio::test::structureCoreExtrinsic;

namespace {

// Ceres' own pose manifold: the quaternion perturbed in its own tangent coordinates, not the
// factors' δθ.
using QuaternionPoseManifold = ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

// The calibration away from the identity and from the usual values: a 12 ms offset, the
// extrinsic 3 cm and 3° off the Structure Core's, a depth reading 3 % long.
CameraConstants testConstants() {
  const std::vector<double> e = movedExtrinsicBlock();
  CameraConstants c;
  c.time_offset_s = 0.012;
  c.T_b_c = Transform(Eigen::Quaterniond(poseRotation(e.data())), Eigen::Vector3d(posePosition(e.data())));
  c.depth_scale = 1.03;
  return c;
}

std::vector<double> extrinsicOf(const CameraConstants& c) {
  return poseBlock(c.T_b_c.translation(), c.T_b_c.rotation());
}

// Two keyframes and landmarks anchored in the first, observed in the second with time-offset
// velocities, 1-3 px from the consistent geometry so that no residual is zero.
struct Scene {
  Transform T_w_bi{expQuaternion({0.1, -0.2, 0.3}), Eigen::Vector3d(0.3, -0.2, 1.0)};
  Transform T_w_bj{expQuaternion({0.15, -0.1, 0.35}), Eigen::Vector3d(0.5, -0.1, 1.1)};
  std::vector<AnchoredObservation> obs;
  std::vector<double> depth_j;        // depth reading in keyframe j
  std::vector<double> depth_i;        // depth reading in keyframe i (the anchor)
  std::vector<Eigen::Vector3d> p_w;   // the landmarks in W, for MapPointFactor
  std::vector<double> inverse_depth;  // the estimate, off the truth

  explicit Scene(int n) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-0.6, 0.6), z(1.2, 4.0), px(-2.0, 2.0);
    const Transform& T_b_c = structureCoreExtrinsic();
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d P_ci(u(rng), u(rng), z(rng));
      const Eigen::Vector3d P_w = (T_w_bi * T_b_c) * P_ci;
      const Eigen::Vector3d P_cj = (T_w_bj * T_b_c).inverse() * P_w;
      AnchoredObservation o;
      o.xy_i = P_ci.head<2>() / P_ci.z() + Eigen::Vector2d(px(rng), px(rng)) / 460.0;
      o.xy_j = P_cj.head<2>() / P_cj.z() + Eigen::Vector2d(px(rng), px(rng)) / 460.0;
      o.velocity_i = {0.3 * u(rng), 0.3 * u(rng)};
      o.velocity_j = {0.3 * u(rng), 0.3 * u(rng)};
      o.td_reference_i_s = 0.004;
      o.td_reference_j_s = 0.006;
      obs.push_back(o);
      depth_i.push_back(P_ci.z() * 1.02);
      depth_j.push_back(P_cj.z() * 0.98);
      p_w.push_back(P_w + Eigen::Vector3d(0.01, -0.02, 0.015));
      inverse_depth.push_back(1.0 / (P_ci.z() * 1.1));
    }
  }
};

double kSigma() {
  return 1.5 / 460.0;
}

// Problem::Evaluate over the given residual and parameter blocks: cost, residuals, gradient
// and the Jacobian as a dense matrix.
struct Evaluation {
  double cost = 0.0;
  std::vector<double> residuals;
  std::vector<double> gradient;
  std::vector<double> jacobian;
};

Evaluation evaluate(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& residual_blocks,
                    const std::vector<double*>& parameter_blocks) {
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = residual_blocks;
  eo.parameter_blocks = parameter_blocks;
  Evaluation e;
  ceres::CRSMatrix crs;
  EXPECT_TRUE(problem.Evaluate(eo, &e.cost, &e.residuals, &e.gradient, &crs));
  e.jacobian.assign(static_cast<size_t>(crs.num_rows) * crs.num_cols, 0.0);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) {
      e.jacobian[static_cast<size_t>(row) * crs.num_cols + crs.cols[k]] = crs.values[k];
    }
  }
  return e;
}

}  // namespace

// Every fixed-calibration form's Jacobians, for the blocks it keeps, against central
// differences on the blocks' manifolds, with calibration constants that are not the identity.
TEST(FactorFixedCalibration, JacobiansMatchNumeric) {
  const Scene sc(1);
  const CameraConstants cam = testConstants();
  const DepthNoiseModel noise;
  const AnchoredObservation& o = sc.obs[0];
  const Blocks landmark = {poseBlock(sc.T_w_bi.translation(), sc.T_w_bi.rotation()),
                           poseBlock(sc.T_w_bj.translation(), sc.T_w_bj.rotation()),
                           {sc.inverse_depth[0]}};
  expectJacobiansMatch(ReprojectionFactorFixedCamera(cam, o, kSigma()), landmark);
  expectJacobiansMatch(DepthEdgeFactorFixedCamera(cam, o, sc.depth_j[0], kSigma(), noise), landmark);
  // Without its losses (under them its Jacobian is the one Ceres would form, √ρ' J, not the
  // derivative of the reweighted rows; test_factors.cpp checks that part).
  expectJacobiansMatch(RobustDepthEdgeFactorFixedCamera(cam, o, sc.depth_j[0], kSigma(), noise, 0.0, 0.0), landmark);
  expectJacobiansMatch(InverseDepthPriorFixedScale(cam, sc.depth_i[0], 0.01), Blocks{{sc.inverse_depth[0]}});
  expectJacobiansMatch(MapPointFactorFixedExtrinsic(cam, sc.p_w[0], o.xy_j, kSigma()),
                       Blocks{poseBlock(sc.T_w_bj.translation(), sc.T_w_bj.rotation())});
}

// The fixed forms read the constants they were given: the residual is the general factor's at
// those calibration values (and not at the identity, zero or one).
TEST(FactorFixedCalibration, ResidualIsTheGeneralFactorsAtTheConstants) {
  const Scene sc(1);
  const CameraConstants cam = testConstants();
  const DepthNoiseModel noise;
  const AnchoredObservation& o = sc.obs[0];
  Blocks general = {poseBlock(sc.T_w_bi.translation(), sc.T_w_bi.rotation()),
                    poseBlock(sc.T_w_bj.translation(), sc.T_w_bj.rotation()),
                    {sc.inverse_depth[0]},
                    {cam.time_offset_s},
                    extrinsicOf(cam),
                    {cam.depth_scale}};
  const std::vector<const double*> all = blockPointers(general);
  const RobustDepthEdgeFactor robust(o, sc.depth_j[0], kSigma(), noise, 1.0, 1.0);
  const RobustDepthEdgeFactorFixedCamera fixed(cam, o, sc.depth_j[0], kSigma(), noise, 1.0, 1.0);
  Eigen::Vector4d r_general, r_fixed;
  ASSERT_TRUE(robust.Evaluate(all.data(), r_general.data(), nullptr));
  ASSERT_TRUE(fixed.Evaluate(all.data(), r_fixed.data(), nullptr));  // reads the first three
  EXPECT_EQ(r_general, r_fixed);
  // Each constant matters: the general factor at other calibration values gives another residual.
  for (const int changed : {3, 4, 5}) {
    Blocks other = general;
    if (changed == 4) {
      other[4] = rgbdvio::test::extrinsicBlock();
    } else {
      other[changed][0] = changed == 3 ? 0.0 : 1.0;
    }
    Eigen::Vector4d r_other;
    ASSERT_TRUE(robust.Evaluate(blockPointers(other).data(), r_other.data(), nullptr));
    EXPECT_GT((r_other - r_fixed).norm(), 1e-3 * r_fixed.norm()) << "block " << changed;
  }
  EXPECT_THROW(ReprojectionFactorFixedCamera(CameraConstants{0.0, Transform(), 0.0}, o, kSigma()), InputError);
  EXPECT_THROW(ReprojectionFactorFixedCamera(CameraConstants{NAN, Transform(), 1.0}, o, kSigma()), InputError);
}

// A window of two keyframes and ten landmarks, built twice: with the general factors and the
// calibration blocks held constant, and with the fixed forms and no calibration blocks. Cost,
// residuals, gradient and Jacobian are equal bit for bit, and so is the solution of both.
TEST(FactorFixedCalibration, EqualsTheGeneralFormWithConstantBlocks) {
  const Scene sc(10);
  const CameraConstants cam = testConstants();
  const DepthNoiseModel noise;
  struct Window {
    std::vector<double> pose_i, pose_j;
    std::vector<double> lambda;
    double td = 0.0, scale = 1.0;
    std::vector<double> extrinsic;
    PoseManifold manifold;
    std::unique_ptr<ceres::Problem> problem;
    std::vector<ceres::ResidualBlockId> residuals;
  };
  const auto build = [&](Window& w, bool fixed) {
    w.pose_i = poseBlock(sc.T_w_bi.translation(), sc.T_w_bi.rotation());
    w.pose_j = poseBlock(sc.T_w_bj.translation() + Eigen::Vector3d(0.02, -0.01, 0.03),
                         sc.T_w_bj.rotation() * expQuaternion({0.01, 0.02, -0.01}));
    w.lambda = sc.inverse_depth;
    w.td = cam.time_offset_s;
    w.scale = cam.depth_scale;
    w.extrinsic = extrinsicOf(cam);
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    w.problem = std::make_unique<ceres::Problem>(po);
    ceres::Problem& p = *w.problem;
    addPoseBlock(&p, w.pose_i.data(), &w.manifold);
    addPoseBlock(&p, w.pose_j.data(), &w.manifold);
    p.SetParameterBlockConstant(w.pose_i.data());  // the gauge
    if (!fixed) {
      p.AddParameterBlock(&w.td, 1);
      addPoseBlock(&p, w.extrinsic.data(), &w.manifold);
      p.AddParameterBlock(&w.scale, 1);
      p.SetParameterBlockConstant(&w.td);
      p.SetParameterBlockConstant(w.extrinsic.data());
      p.SetParameterBlockConstant(&w.scale);
    }
    for (size_t k = 0; k < sc.obs.size(); ++k) {
      double* l = &w.lambda[k];
      const AnchoredObservation& o = sc.obs[k];
      if (fixed) {
        w.residuals.push_back(p.AddResidualBlock(new ReprojectionFactorFixedCamera(cam, o, kSigma()), nullptr,
                                                 w.pose_i.data(), w.pose_j.data(), l));
        w.residuals.push_back(p.AddResidualBlock(new DepthEdgeFactorFixedCamera(cam, o, sc.depth_j[k], kSigma(), noise),
                                                 nullptr, w.pose_i.data(), w.pose_j.data(), l));
        w.residuals.push_back(
            p.AddResidualBlock(new RobustDepthEdgeFactorFixedCamera(cam, o, sc.depth_j[k], kSigma(), noise, 1.0, 0.5),
                               nullptr, w.pose_i.data(), w.pose_j.data(), l));
        w.residuals.push_back(
            p.AddResidualBlock(new InverseDepthPriorFixedScale(cam, sc.depth_i[k], 0.01), nullptr, l));
        w.residuals.push_back(p.AddResidualBlock(new MapPointFactorFixedExtrinsic(cam, sc.p_w[k], o.xy_j, kSigma()),
                                                 nullptr, w.pose_j.data()));
      } else {
        w.residuals.push_back(p.AddResidualBlock(new ReprojectionFactor(o, kSigma()), nullptr, w.pose_i.data(),
                                                 w.pose_j.data(), l, &w.td, w.extrinsic.data()));
        w.residuals.push_back(p.AddResidualBlock(new DepthEdgeFactor(o, sc.depth_j[k], kSigma(), noise), nullptr,
                                                 w.pose_i.data(), w.pose_j.data(), l, &w.td, w.extrinsic.data()));
        w.residuals.push_back(
            p.AddResidualBlock(new RobustDepthEdgeFactor(o, sc.depth_j[k], kSigma(), noise, 1.0, 0.5), nullptr,
                               {w.pose_i.data(), w.pose_j.data(), l, &w.td, w.extrinsic.data(), &w.scale}));
        w.residuals.push_back(p.AddResidualBlock(new InverseDepthPrior(sc.depth_i[k], 0.01), nullptr, l, &w.scale));
        w.residuals.push_back(p.AddResidualBlock(new MapPointFactor(sc.p_w[k], o.xy_j, kSigma()), nullptr,
                                                 w.pose_j.data(), w.extrinsic.data()));
      }
    }
  };
  Window general, fixed;
  build(general, false);
  build(fixed, true);
  const auto free = [](Window& w) {
    std::vector<double*> blocks = {w.pose_i.data(), w.pose_j.data()};
    for (double& l : w.lambda) blocks.push_back(&l);
    return blocks;
  };
  const Evaluation eg = evaluate(*general.problem, general.residuals, free(general));
  const Evaluation ef = evaluate(*fixed.problem, fixed.residuals, free(fixed));
  EXPECT_GT(eg.cost, 1.0);
  EXPECT_EQ(eg.cost, ef.cost);
  EXPECT_EQ(eg.residuals, ef.residuals);
  EXPECT_EQ(eg.gradient, ef.gradient);
  EXPECT_EQ(eg.jacobian, ef.jacobian);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 20;
  so.num_threads = 1;
  ceres::Solver::Summary sg, sf;
  ceres::Solve(so, general.problem.get(), &sg);
  ceres::Solve(so, fixed.problem.get(), &sf);
  ASSERT_TRUE(sg.IsSolutionUsable()) << sg.BriefReport();
  EXPECT_LT(sg.final_cost, 0.5 * sg.initial_cost);
  EXPECT_EQ(sg.final_cost, sf.final_cost);
  EXPECT_EQ(general.pose_j, fixed.pose_j);
  EXPECT_EQ(general.lambda, fixed.lambda);
  // The constants stayed constant.
  EXPECT_EQ(general.td, cam.time_offset_s);
  EXPECT_EQ(general.extrinsic, extrinsicOf(cam));
}

// addPoseBlock gives a pose its PoseManifold (owned by the problem, or the caller's), accepts a
// pose added by it before, and refuses a block of another size or under another manifold.
TEST(FactorPoseBlocks, AddPoseBlockSetsThePoseManifoldAndRefusesAnother) {
  std::vector<double> a = poseBlock({0.1, 0.2, 0.3}, expQuaternion({0.1, 0.0, 0.2}));
  std::vector<double> b = a, c = a, d = a;
  ceres::Problem problem;  // owns its manifolds
  addPoseBlock(&problem, a.data());
  EXPECT_NE(dynamic_cast<const PoseManifold*>(problem.GetManifold(a.data())), nullptr);
  EXPECT_NO_THROW(addPoseBlock(&problem, a.data()));
  EXPECT_EQ(problem.NumParameterBlocks(), 1);

  problem.AddParameterBlock(b.data(), 7, new QuaternionPoseManifold);
  EXPECT_THROW(addPoseBlock(&problem, b.data()), InputError);
  problem.AddParameterBlock(c.data(), 7);  // no manifold
  EXPECT_THROW(addPoseBlock(&problem, c.data()), InputError);
  problem.AddParameterBlock(d.data(), 3);
  EXPECT_THROW(addPoseBlock(&problem, d.data()), InputError);

  PoseManifold shared;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem borrowing(po);
  addPoseBlock(&borrowing, a.data(), &shared);
  addPoseBlock(&borrowing, b.data(), &shared);
  EXPECT_EQ(borrowing.GetManifold(a.data()), &shared);
  EXPECT_EQ(borrowing.GetManifold(b.data()), &shared);
}

// A pose that AddResidualBlock added on its own (no manifold), or one under Ceres' quaternion
// manifold, is found by checkPoseManifolds; constant poses and other sizes are not poses to fix.
TEST(FactorPoseBlocks, CheckFindsPoseBlocksWithoutThePoseManifold) {
  const Scene sc(1);
  std::vector<double> pose_i = poseBlock(sc.T_w_bi.translation(), sc.T_w_bi.rotation());
  std::vector<double> pose_j = poseBlock(sc.T_w_bj.translation(), sc.T_w_bj.rotation());
  double lambda = sc.inverse_depth[0];
  const CameraConstants cam = testConstants();
  {
    ceres::Problem problem;
    problem.AddResidualBlock(new ReprojectionFactorFixedCamera(cam, sc.obs[0], kSigma()), nullptr, pose_i.data(),
                             pose_j.data(), &lambda);
    try {
      checkPoseManifolds(problem);
      ADD_FAILURE() << "two poses without a manifold were not found";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("2 pose block(s)"), std::string::npos) << e.what();
    }
    problem.SetParameterBlockConstant(pose_i.data());
    EXPECT_THROW(checkPoseManifolds(problem), InputError);  // pose_j still
    problem.SetParameterBlockConstant(pose_j.data());
    EXPECT_NO_THROW(checkPoseManifolds(problem));  // nothing moves
  }
  {
    ceres::Problem problem;
    addPoseBlock(&problem, pose_i.data());
    problem.AddParameterBlock(pose_j.data(), 7, new QuaternionPoseManifold);
    problem.AddResidualBlock(new ReprojectionFactorFixedCamera(cam, sc.obs[0], kSigma()), nullptr, pose_i.data(),
                             pose_j.data(), &lambda);
    EXPECT_THROW(checkPoseManifolds(problem), InputError);
  }
  {
    ceres::Problem problem;
    addPoseBlock(&problem, pose_i.data());
    addPoseBlock(&problem, pose_j.data());
    problem.AddResidualBlock(new ReprojectionFactorFixedCamera(cam, sc.obs[0], kSigma()), nullptr, pose_i.data(),
                             pose_j.data(), &lambda);
    EXPECT_NO_THROW(checkPoseManifolds(problem));
  }
  {
    // A pose whose position is held (RotationOnlyPoseManifold) is a pose on a manifold too.
    ceres::Problem problem;
    addPoseBlock(&problem, pose_i.data());
    problem.AddParameterBlock(pose_j.data(), 7, new RotationOnlyPoseManifold);
    problem.AddResidualBlock(new ReprojectionFactorFixedCamera(cam, sc.obs[0], kSigma()), nullptr, pose_i.data(),
                             pose_j.data(), &lambda);
    EXPECT_NO_THROW(checkPoseManifolds(problem));
  }
}

namespace {

// ScalarPrior that counts its destructions.
class CountedPrior final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  CountedPrior(double a, int* destroyed) : a_(a), destroyed_(destroyed) {}
  ~CountedPrior() override { ++*destroyed_; }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = parameters[0][0] - a_ * parameters[1][0] - 0.3;
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = 1.0;
    if (jacobians != nullptr && jacobians[1] != nullptr) jacobians[1][0] = -a_;
    return true;
  }

 private:
  double a_;
  int* destroyed_;
};

}  // namespace

// Costs handed over to the marginalizer live as long as it (and its copies) do, and give the
// prior that the same costs added by pointer give; bad hand-overs are refused.
TEST(MarginalizerOwnership, KeepsHandedOverCostsAliveAndGivesTheSamePrior) {
  double x = 0.2, y = -0.1;  // y is marginalized, the prior is on x
  int destroyed = 0;
  std::shared_ptr<LinearizedPrior> owned_prior;
  {
    Marginalizer copy;
    {
      Marginalizer owner;
      owner.addResidualBlock(std::make_unique<CountedPrior>(0.7, &destroyed), nullptr, {&x, &y});
      owner.addResidualBlock(std::make_unique<CountedPrior>(-1.3, &destroyed), std::make_unique<ceres::CauchyLoss>(1.0),
                             {&x, &y});
      owner.addResidualBlock(std::make_unique<ScalarPrior>(0.05, 0.5), nullptr, {&y});
      copy = owner;
    }
    EXPECT_EQ(destroyed, 0);  // the copy holds them
    owned_prior = copy.marginalize({&y});
  }
  EXPECT_EQ(destroyed, 2);

  int unused = 0;
  const CountedPrior c1(0.7, &unused), c2(-1.3, &unused);
  const ScalarPrior c3(0.05, 0.5);
  const ceres::CauchyLoss loss(1.0);
  Marginalizer borrowing;
  borrowing.addResidualBlock(&c1, nullptr, {&x, &y});
  borrowing.addResidualBlock(&c2, &loss, {&x, &y});
  borrowing.addResidualBlock(&c3, nullptr, {&y});
  const std::shared_ptr<LinearizedPrior> borrowed_prior = borrowing.marginalize({&y});
  ASSERT_NE(owned_prior, nullptr);
  ASSERT_NE(borrowed_prior, nullptr);
  ASSERT_EQ(owned_prior->J.size(), 1);
  EXPECT_GT(std::abs(owned_prior->J(0, 0)), 0.0);
  EXPECT_EQ(owned_prior->J, borrowed_prior->J);
  EXPECT_EQ(owned_prior->r0, borrowed_prior->r0);

  Marginalizer m;
  EXPECT_THROW(m.addResidualBlock(std::unique_ptr<const ceres::CostFunction>(), nullptr, {&x}), InputError);
  EXPECT_THROW(m.addResidualBlock(std::make_unique<ScalarPrior>(0.0, 1.0), nullptr, {&x, &y}), InputError);
}
