// Every factor's analytic Jacobians against numeric differentiation on the manifold, with the
// shared helper; residual values against their definitions.
#include "factor_test_helpers.h"
#include "jacobian_check.h"

#include <rgbdvio/error.h>
#include <rgbdvio/factors/bearing_noise.h>
#include <rgbdvio/factors/bias_prior.h>
#include <rgbdvio/factors/heading_position_prior.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/pose_prior.h>
#include <rgbdvio/factors/scalar_prior.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/factors/vision_factors.h>
#include <rgbdvio/geometry/so3.h>

#include <ceres/crs_matrix.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::jacobianMatches;
using rgbdvio::test::numericJacobian;
using rgbdvio::test::Blocks;
using rgbdvio::test::blockPointers;
using rgbdvio::test::evaluateMoved;
using rgbdvio::test::expectJacobiansMatch;
using rgbdvio::test::extrinsicBlock;
using rgbdvio::test::movedExtrinsicBlock;
using rgbdvio::test::poseBlock;
using rgbdvio::test::structureCoreExtrinsic;

namespace {

std::vector<ImuSample> wiggly(int n) {
  std::vector<ImuSample> out;
  for (int k = 0; k < n; ++k) {
    const double t = 0.005 * k;
    out.push_back({k * 5'000'000LL, Eigen::Vector3d(0.7 * std::sin(2 * t), -0.4 + 0.5 * std::cos(1.3 * t), 0.9),
                   Eigen::Vector3d(1.1 * std::cos(1.7 * t), 9.4, -1.5 * std::sin(t))});
  }
  return out;
}

}  // namespace

TEST(PoseManifold, PlusMinusRoundTripAndPlusJacobianConvention) {
  const PoseManifold m;
  const std::vector<double> x = poseBlock({1, 2, 3}, expQuaternion({0.3, -0.2, 0.5}));
  const Eigen::Matrix<double, 6, 1> d = (Eigen::Matrix<double, 6, 1>() << 0.1, -0.2, 0.3, 0.05, 0.02, -0.04).finished();
  std::vector<double> y(7);
  ASSERT_TRUE(m.Plus(x.data(), d.data(), y.data()));
  Eigen::Matrix<double, 6, 1> back;
  ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
  EXPECT_LT((back - d).norm(), 1e-12);
  EXPECT_NEAR(Eigen::Map<const Eigen::Quaterniond>(y.data() + 3).norm(), 1.0, 1e-12);
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> J;
  ASSERT_TRUE(m.PlusJacobian(x.data(), J.data()));
  EXPECT_TRUE(J.topRows<6>().isIdentity());
  EXPECT_TRUE(J.row(6).isZero());
}

TEST(RotationOnlyPoseManifold, TurnsTheRotationAndCopiesThePosition) {
  const RotationOnlyPoseManifold m;
  const std::vector<double> x = poseBlock({0.031, -0.0125, 0.0071}, expQuaternion({0.3, -0.2, 0.5}));
  const Eigen::Vector3d d(0.05, 0.02, -0.04);
  std::vector<double> y(7);
  ASSERT_TRUE(m.Plus(x.data(), d.data(), y.data()));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(y[k], x[k]);  // bit for bit
  // The rotation moves as PoseManifold's δθ moves it.
  const Eigen::Matrix<double, 6, 1> d6 = (Eigen::Matrix<double, 6, 1>() << 0, 0, 0, d).finished();
  std::vector<double> y6(7);
  ASSERT_TRUE(PoseManifold().Plus(x.data(), d6.data(), y6.data()));
  for (int k = 3; k < 7; ++k) EXPECT_NEAR(y[k], y6[k], 1e-15);
  Eigen::Vector3d back;
  ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
  EXPECT_LT((back - d).norm(), 1e-12);
  Eigen::Matrix<double, 7, 3, Eigen::RowMajor> J;
  ASSERT_TRUE(m.PlusJacobian(x.data(), J.data()));
  EXPECT_TRUE(J.middleRows<3>(3).isIdentity());
  EXPECT_TRUE(J.topRows<3>().isZero());
  EXPECT_TRUE(J.row(6).isZero());
  // Right-multiplying a factor's Jacobian (columns δp, δθ, 0) keeps its δθ columns.
  Eigen::Matrix<double, 2, 7, Eigen::RowMajor> A;
  A << 1, 2, 3, 4, 5, 6, 0, 7, 8, 9, 10, 11, 12, 0;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> AJ;
  ASSERT_TRUE(m.RightMultiplyByPlusJacobian(x.data(), 2, A.data(), AJ.data()));
  EXPECT_TRUE(AJ.isApprox(A * J));
}

TEST(RotationOnlyPoseManifold, APosePriorMovesOnlyTheRotation) {
  // A prior toward a pose both turned and moved: on this manifold the solve reaches the
  // rotation and leaves the position exactly where it was.
  const Transform target(expQuaternion({0.02, -0.01, 0.015}), Eigen::Vector3d(0.05, -0.02, 0.01));
  std::vector<double> x = poseBlock({0.031, -0.0125, 0.0071}, Eigen::Quaterniond::Identity());
  const std::vector<double> start = x;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  RotationOnlyPoseManifold manifold;
  problem.AddParameterBlock(x.data(), 7, &manifold);
  problem.AddResidualBlock(new PosePrior(target, 0.01, 0.01), nullptr, x.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance = 1e-15;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(x[k], start[k]);
  // 0.029 rad to go at the start.
  EXPECT_LT(rotationAngle(Eigen::Quaterniond(poseRotation(x.data())), target.rotation()), 1e-7);
}

TEST(ImuFactor, ResidualIsWhitenedPreintegrationResidual) {
  auto pre = std::make_shared<Preintegration>(Eigen::Vector3d(0.02, -0.01, 0.03), Eigen::Vector3d(0.002, 0.001, -0.003),
                                              ImuNoise{});
  for (const ImuSample& s : wiggly(41)) ASSERT_EQ(pre->add(s), ImuSampleStatus::ok);
  NavState si;
  si.q_w_b = expQuaternion({0.2, 0.4, -0.1});
  si.p_w_b = {0.5, -1.0, 1.2};
  si.v_w_b = {0.3, 0.1, -0.2};
  si.accel_bias = {0.03, -0.02, 0.01};
  si.gyro_bias = {0.004, -0.002, 0.001};
  NavState sj = pre->predict(si, gravityVector());
  sj.p_w_b += Eigen::Vector3d(0.01, -0.02, 0.005);
  sj.q_w_b = sj.q_w_b * expQuaternion({0.01, 0.02, -0.01});
  const ImuFactor factor(pre, gravityVector());
  std::vector<double> pi(7), sbi(9), pj(7), sbj(9);
  packState(si, pi.data(), sbi.data());
  packState(sj, pj.data(), sbj.data());
  const double* params[] = {pi.data(), sbi.data(), pj.data(), sbj.data()};
  Vector15d r;
  ASSERT_TRUE(factor.Evaluate(params, r.data(), nullptr));
  const Vector15d expected = ImuFactor::sqrtInformation(*pre) * pre->residual(si, sj, gravityVector());
  EXPECT_LT((r - expected).norm(), 1e-9 * expected.norm());
}

TEST(ImuFactor, JacobiansMatchNumeric) {
  auto pre = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  for (const ImuSample& s : wiggly(41)) ASSERT_EQ(pre->add(s), ImuSampleStatus::ok);
  const ImuFactor factor(pre, gravityVector());
  // A state away from the optimum (non-zero residual, biases away from the linearization).
  const Blocks blocks = {poseBlock({0.1, 0.2, 0.3}, expQuaternion({0.3, -0.5, 0.2})),
                         {0.5, -0.3, 0.1, 0.05, -0.02, 0.03, 0.01, -0.02, 0.015},
                         poseBlock({0.2, 0.25, 0.2}, expQuaternion({0.35, -0.4, 0.4})),
                         {0.4, -0.2, 0.2, 0.06, -0.01, 0.02, 0.012, -0.018, 0.01}};
  // The whitened Jacobians reach 1e4–1e5 (information of a 0.2 s interval), so the
  // finite-difference noise floor is ~1e-5 absolute.
  expectJacobiansMatch(factor, blocks, 1e-5, 1e-3);
}

TEST(ReprojectionFactor, ResidualZeroForConsistentGeometryAndJacobiansMatch) {
  const Transform& T_b_c = structureCoreExtrinsic();
  const Transform T_w_bi(expQuaternion({0.1, -0.2, 0.3}), Eigen::Vector3d(0.3, -0.2, 1.0));
  const Transform T_w_bj(expQuaternion({0.15, -0.1, 0.35}), Eigen::Vector3d(0.5, -0.1, 1.1));
  const Eigen::Vector3d P_ci(0.4, -0.3, 2.5);
  const Eigen::Vector3d P_cj = (T_w_bj * T_b_c).inverse() * ((T_w_bi * T_b_c) * P_ci);
  AnchoredObservation obs;
  obs.xy_i = P_ci.head<2>() / P_ci.z();
  obs.xy_j = P_cj.head<2>() / P_cj.z();
  obs.velocity_i = {0.3, -0.1};
  obs.velocity_j = {-0.2, 0.4};
  // Both states placed with t_d = 4 ms: at t_d = 4 ms nothing moves.
  obs.td_reference_i_s = 0.004;
  obs.td_reference_j_s = 0.004;
  const ReprojectionFactor factor(obs, 1.5 / 460.0);
  Blocks blocks = {poseBlock(T_w_bi.translation(), T_w_bi.rotation()),
                   poseBlock(T_w_bj.translation(), T_w_bj.rotation()),
                   {1.0 / P_ci.z()},
                   {0.004},
                   extrinsicBlock()};
  std::vector<const double*> ptrs = blockPointers(blocks);
  Eigen::Vector2d r;
  ASSERT_TRUE(factor.Evaluate(ptrs.data(), r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-9);
  // The observing state placed by a later estimate of t_d: the residual at t_d = 4 ms is what
  // moving x_j by the difference gives.
  AnchoredObservation later = obs;
  later.td_reference_j_s = 0.010;
  const ReprojectionFactor shifted(later, 1.5 / 460.0);
  ASSERT_TRUE(shifted.Evaluate(ptrs.data(), r.data(), nullptr));
  EXPECT_NEAR(r.norm(), (0.006 * obs.velocity_j).norm() / (1.5 / 460.0), 1e-3 * r.norm());
  // Away from the optimum, with a time offset in play.
  blocks[2][0] = 0.33;
  blocks[3][0] = 0.012;
  expectJacobiansMatch(factor, blocks);
  expectJacobiansMatch(shifted, blocks);
  blocks[4] = movedExtrinsicBlock();
  expectJacobiansMatch(factor, blocks);
}

TEST(InverseDepthPrior, ResidualAndJacobian) {
  const InverseDepthPrior prior(2.0, 0.01);
  Blocks blocks = {{0.45}, {1.0}};
  double r = 0.0;
  ASSERT_TRUE(prior.Evaluate(blockPointers(blocks).data(), &r, nullptr));
  EXPECT_NEAR(r, (0.5 - 0.45) / 0.01, 1e-12);
  expectJacobiansMatch(prior, blocks);
  // A depth camera reading 3 % long: the reading 1/Z is compared with λ / s.
  blocks[1][0] = 1.03;
  ASSERT_TRUE(prior.Evaluate(blockPointers(blocks).data(), &r, nullptr));
  EXPECT_NEAR(r, (0.5 - 0.45 / 1.03) / 0.01, 1e-12);
  expectJacobiansMatch(prior, blocks);
}

TEST(ScalarPrior, ResidualAndJacobian) {
  const ScalarPrior prior(1.0, 0.03);
  Blocks blocks = {{1.012}};
  double r = 0.0;
  ASSERT_TRUE(prior.Evaluate(blockPointers(blocks).data(), &r, nullptr));
  EXPECT_NEAR(r, 0.012 / 0.03, 1e-12);
  expectJacobiansMatch(prior, blocks);
}

// Only the accelerometer-bias rows (3-5) of the speed-and-biases block are held.
TEST(AccelBiasPrior, ResidualAndJacobian) {
  const AccelBiasPrior prior(Eigen::Vector3d(0.02, -0.01, 0.05), 0.5);
  Blocks blocks = {{0.3, -0.2, 0.1, 0.12, -0.31, 0.05, 0.002, -0.001, 0.003}};
  Eigen::Vector3d r;
  ASSERT_TRUE(prior.Evaluate(blockPointers(blocks).data(), r.data(), nullptr));
  EXPECT_NEAR((r - Eigen::Vector3d(0.10, -0.30, 0.0) / 0.5).norm(), 0.0, 1e-12);
  expectJacobiansMatch(prior, blocks);
}

// Keyframes i and j of a hand-held motion and a landmark 1.8 m before i, seen in both: the
// scene of both depth-edge tests.
namespace {
struct DepthEdgeScene {
  Transform T_w_bi{expQuaternion({0.0, 0.1, 0.2}), Eigen::Vector3d(0.0, 0.0, 1.0)};
  Transform T_w_bj{expQuaternion({0.05, 0.15, 0.18}), Eigen::Vector3d(0.1, 0.05, 1.02)};
  Eigen::Vector3d P_ci{-0.2, 0.1, 1.8};
  Eigen::Vector3d P_cj = (T_w_bj * structureCoreExtrinsic()).inverse() * ((T_w_bi * structureCoreExtrinsic()) * P_ci);
  AnchoredObservation obs = [this] {
    AnchoredObservation o;
    o.xy_i = P_ci.head<2>() / P_ci.z();
    o.xy_j = P_cj.head<2>() / P_cj.z();
    o.velocity_i = {0.1, 0.2};
    o.velocity_j = {0.3, -0.2};
    return o;
  }();
  Blocks blocks(double lambda, double td) const {
    return {poseBlock(T_w_bi.translation(), T_w_bi.rotation()),
            poseBlock(T_w_bj.translation(), T_w_bj.rotation()),
            {lambda},
            {td},
            extrinsicBlock()};
  }
};
}  // namespace

TEST(DepthEdgeFactor, ResidualMatchesDefinitionAndJacobiansMatch) {
  const DepthEdgeScene sc;
  const DepthNoiseModel noise;
  const double sigma = 1.5 / 460.0;
  const double measured_z = sc.P_cj.z() + 0.01;  // a 1 cm depth error in keyframe j
  const DepthEdgeFactor factor(sc.obs, measured_z, sigma, noise);
  Blocks blocks = sc.blocks(1.0 / sc.P_ci.z(), 0.0);
  std::vector<const double*> ptrs = blockPointers(blocks);
  Eigen::Vector3d r;
  ASSERT_TRUE(factor.Evaluate(ptrs.data(), r.data(), nullptr));
  // dr_kj = Σ^(-1/2) [X_j − X̂_j, Y_j − Ŷ_j, 1/Z_j − 1/Ẑ_j] with X_j = Z_j x_j.
  const double sx = measured_z * sigma;
  const Eigen::Vector3d expected((measured_z * sc.obs.xy_j.x() - sc.P_cj.x()) / sx,
                                 (measured_z * sc.obs.xy_j.y() - sc.P_cj.y()) / sx,
                                 (1.0 / measured_z - 1.0 / sc.P_cj.z()) / noise.sigmaInverseDepth(measured_z));
  EXPECT_LT((r - expected).norm(), 1e-8);
  blocks[2][0] = 0.6;
  blocks[3][0] = -0.008;
  expectJacobiansMatch(factor, blocks);
  blocks[4] = movedExtrinsicBlock();
  expectJacobiansMatch(factor, blocks);
}

// The bearing noise grown along the sights' motion: each factor's bearing rows are Σ^(-1/2)
// times what they are at σ = 1, and the Jacobians still match.
TEST(BearingNoise, EveryVisualFactorWhitensItsBearingRowsWithTheFullSqrtInformation) {
  const DepthEdgeScene sc;
  const DepthNoiseModel noise;
  const double sigma = 1.2 / 460.0;
  const Eigen::Matrix2d W = bearingSqrtInformation(sigma, 0.008, sc.obs.velocity_i, sc.obs.velocity_j);
  ASSERT_GT(std::abs(W(0, 1)), 0.05 * W.norm());  // a noise that is not the same in every direction
  const double measured_z = sc.P_cj.z() + 0.01;
  Blocks blocks = sc.blocks(0.6, -0.008);
  std::vector<const double*> ptrs = blockPointers(blocks);
  Eigen::Vector2d r_unit, r_full;
  ASSERT_TRUE(ReprojectionFactor(sc.obs, 1.0).Evaluate(ptrs.data(), r_unit.data(), nullptr));
  const ReprojectionFactor reprojection(sc.obs, W);
  ASSERT_TRUE(reprojection.Evaluate(ptrs.data(), r_full.data(), nullptr));
  EXPECT_LT((r_full - W * r_unit).norm(), 1e-9 * r_full.norm());
  expectJacobiansMatch(reprojection, blocks);

  Eigen::Vector3d e_unit, e_full;
  ASSERT_TRUE(DepthEdgeFactor(sc.obs, measured_z, 1.0, noise).Evaluate(ptrs.data(), e_unit.data(), nullptr));
  const DepthEdgeFactor edge(sc.obs, measured_z, W, noise);
  ASSERT_TRUE(edge.Evaluate(ptrs.data(), e_full.data(), nullptr));
  EXPECT_LT((e_full.head<2>() - W * e_unit.head<2>()).norm(), 1e-9 * e_full.norm());
  EXPECT_DOUBLE_EQ(e_full.z(), e_unit.z());
  expectJacobiansMatch(edge, blocks);

  Blocks robust_blocks = blocks;
  robust_blocks.push_back({1.01});
  std::vector<const double*> robust_ptrs = blockPointers(robust_blocks);
  Eigen::Vector4d g_plain;
  const RobustDepthEdgeFactor robust_plain(sc.obs, measured_z, W, noise, 0.0, 0.0);
  ASSERT_TRUE(robust_plain.Evaluate(robust_ptrs.data(), g_plain.data(), nullptr));
  EXPECT_LT((g_plain.head<2>() - r_full).norm(), 1e-9 * r_full.norm());
  expectJacobiansMatch(robust_plain, robust_blocks);

  // The whitening is Σ^(-1/2): W Σ W = I, and without growth it is 1/σ.
  const Eigen::Matrix2d S = bearingCovariance(sigma, 0.008, sc.obs.velocity_i, sc.obs.velocity_j);
  EXPECT_LT((W * S * W - Eigen::Matrix2d::Identity()).norm(), 1e-9);
  EXPECT_LT((bearingSqrtInformation(sigma, 0.0, sc.obs.velocity_i, sc.obs.velocity_j) -
             Eigen::Matrix2d::Identity() / sigma).norm(),
            1e-9 / sigma);
}

// The third row of the paper's dr_kj as a factor of its own: the reference for the depth part
// of RobustDepthEdgeFactor.
class DepthRowOfEdge final : public ceres::SizedCostFunction<1, 7, 7, 1, 1, 7> {
 public:
  DepthRowOfEdge(const AnchoredObservation& obs, double depth_j_m, double sigma, const DepthNoiseModel& noise)
      : edge_(obs, depth_j_m, sigma, noise) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Vector3d r;
    std::array<std::array<double, 3 * 7>, 5> jac{};  // 3 × n row-major for a block of size n
    std::array<double*, 5> ptrs{};
    for (int k = 0; k < 5; ++k) ptrs[k] = jacobians != nullptr && jacobians[k] != nullptr ? jac[k].data() : nullptr;
    if (!edge_.Evaluate(parameters, r.data(), jacobians != nullptr ? ptrs.data() : nullptr)) return false;
    residuals[0] = r.z();
    for (int k = 0; jacobians != nullptr && k < 5; ++k) {
      const int n = parameter_block_sizes()[k];
      for (int c = 0; jacobians[k] != nullptr && c < n; ++c) jacobians[k][c] = jac[k][2 * n + c];
    }
    return true;
  }

 private:
  DepthEdgeFactor edge_;
};

// Each part of RobustDepthEdgeFactor under its own Cauchy: at a point where both parts are
// outliers (s > 4b, where Cauchy's weight is far from 1), the cost, the gradient and the
// Gauss-Newton matrix Ceres builds from it must be those of the pair it replaces, a
// ReprojectionFactor and the depth row of dr_kj, each added to Ceres with its own CauchyLoss.
// Without losses its rows are the parts' own, and so are its Jacobians, checked numerically.
TEST(RobustDepthEdgeFactor, CostGradientAndCurvatureAreThoseOfTheTwoPartsUnderTheirOwnLosses) {
  const DepthEdgeScene sc;
  const DepthNoiseModel noise;
  const double sigma = 1.0 / 460.0;
  const double measured_z = sc.P_cj.z() - 0.05;
  const double bearing_scale = 1.0;
  const double depth_scale = 0.7;
  RobustDepthEdgeFactor factor(sc.obs, measured_z, sigma, noise, bearing_scale, depth_scale);
  // λ = 0.7, not 1/1.8, and t_d = 6 ms: pixels and σ_λ away from the measurements. The depth
  // scale s (the sixth block) is 1 here, held constant, as the reference pair has no such block.
  Blocks blocks = sc.blocks(0.7, 0.006);
  blocks.push_back({1.0});

  struct Linearization {
    double cost = 0.0;
    std::vector<double> gradient;
    Eigen::MatrixXd gauss_newton;  // JᵀJ of the robustified residuals, tangent space
  };
  const auto linearize = [&](bool merged) {
    PoseManifold manifold;
    ReprojectionFactor reprojection(sc.obs, sigma);
    DepthRowOfEdge depth_row(sc.obs, measured_z, sigma, noise);
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<double*> ptrs;
    for (auto& b : blocks) ptrs.push_back(b.data());
    problem.AddParameterBlock(ptrs[0], 7, &manifold);
    problem.AddParameterBlock(ptrs[1], 7, &manifold);
    problem.AddParameterBlock(ptrs[4], 7, &manifold);
    problem.AddParameterBlock(ptrs[5], 1);
    problem.SetParameterBlockConstant(ptrs[5]);
    if (merged) {
      problem.AddResidualBlock(&factor, nullptr, ptrs);
    } else {
      const std::vector<double*> five(ptrs.begin(), ptrs.begin() + 5);
      problem.AddResidualBlock(&reprojection, new ceres::CauchyLoss(bearing_scale), five);
      problem.AddResidualBlock(&depth_row, new ceres::CauchyLoss(depth_scale), five);
    }
    Linearization lin;
    ceres::CRSMatrix jacobian;
    EXPECT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &lin.cost, nullptr, &lin.gradient, &jacobian));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(jacobian.num_rows, jacobian.num_cols);
    for (int row = 0; row < jacobian.num_rows; ++row) {
      for (int k = jacobian.rows[row]; k < jacobian.rows[row + 1]; ++k) J(row, jacobian.cols[k]) = jacobian.values[k];
    }
    lin.gauss_newton = J.transpose() * J;
    return lin;
  };
  {  // Both parts well into Cauchy's tail; without losses the factor's rows are the parts' own.
    const std::vector<const double*> ptrs = blockPointers(blocks);
    Eigen::Vector2d r_xy;
    double r_lambda = 0.0;
    Eigen::Vector4d r_plain;
    ASSERT_TRUE(ReprojectionFactor(sc.obs, sigma).Evaluate(ptrs.data(), r_xy.data(), nullptr));
    ASSERT_TRUE(DepthRowOfEdge(sc.obs, measured_z, sigma, noise).Evaluate(ptrs.data(), &r_lambda, nullptr));
    EXPECT_GT(r_xy.squaredNorm(), 4.0 * bearing_scale * bearing_scale);
    EXPECT_GT(r_lambda * r_lambda, 4.0 * depth_scale * depth_scale);
    const RobustDepthEdgeFactor plain(sc.obs, measured_z, sigma, noise, 0.0, 0.0);
    ASSERT_TRUE(plain.Evaluate(ptrs.data(), r_plain.data(), nullptr));
    EXPECT_LT((r_plain - Eigen::Vector4d(r_xy.x(), r_xy.y(), r_lambda, 0.0)).norm(), 1e-12 * r_plain.norm());
    expectJacobiansMatch(plain, blocks);
    Blocks moved = blocks;
    moved[4] = movedExtrinsicBlock();
    expectJacobiansMatch(plain, moved);
    // A depth camera reading 2 % long: the depth row compares 1/Z_j with 1/(s Ẑ_j).
    moved[5][0] = 1.02;
    Eigen::Vector4d r_scaled;
    ASSERT_TRUE(plain.Evaluate(blockPointers(moved).data(), r_scaled.data(), nullptr));
    const Transform T_b_c(Eigen::Quaterniond(poseRotation(moved[4].data())), Eigen::Vector3d(posePosition(moved[4].data())));
    const Eigen::Vector3d P_j = (sc.T_w_bj * T_b_c).inverse() * ((sc.T_w_bi * T_b_c) * (sc.obs.rayI(0.006) / 0.7));
    EXPECT_NEAR(r_scaled(2), (1.0 / measured_z - 1.0 / (1.02 * P_j.z())) / noise.sigmaInverseDepth(measured_z),
                1e-9 * std::abs(r_scaled(2)));
    expectJacobiansMatch(plain, moved);
    // Under the losses the scale's column is weighted as the depth row's others (√ρ'): the same
    // ratio to the plain factor's as λ's column.
    const auto depthRowJacobians = [&](const RobustDepthEdgeFactor& f) {
      double r[4], j_lambda[4], j_scale[4];
      double* jac[6] = {nullptr, nullptr, j_lambda, nullptr, nullptr, j_scale};
      EXPECT_TRUE(f.Evaluate(blockPointers(moved).data(), r, jac));
      EXPECT_EQ(j_scale[3], 0.0);
      return Eigen::Vector2d(j_lambda[2], j_scale[2]);
    };
    const Eigen::Vector2d robust = depthRowJacobians(factor), unweighted = depthRowJacobians(plain);
    EXPECT_LT(robust(0) / unweighted(0), 0.9);  // well into the depth part's tail
    EXPECT_NEAR(robust(1) / unweighted(1), robust(0) / unweighted(0), 1e-12);
  }
  const Linearization pair = linearize(false);
  const Linearization merged = linearize(true);
  EXPECT_NEAR(merged.cost, pair.cost, 1e-10 * pair.cost);
  ASSERT_EQ(merged.gradient.size(), pair.gradient.size());
  double gnorm = 0.0;
  for (double g : pair.gradient) gnorm = std::max(gnorm, std::abs(g));
  for (size_t k = 0; k < pair.gradient.size(); ++k) {
    EXPECT_NEAR(merged.gradient[k], pair.gradient[k], 1e-8 * gnorm) << "entry " << k;
  }
  ASSERT_EQ(merged.gauss_newton.rows(), pair.gauss_newton.rows());
  EXPECT_LT((merged.gauss_newton - pair.gauss_newton).norm(), 1e-8 * pair.gauss_newton.norm());
}

TEST(MapPointFactor, IsTheReprojectionOfAFixedWorldPointAndJacobiansMatch) {
  const DepthEdgeScene sc;
  const Transform& T_b_c = structureCoreExtrinsic();
  const double sigma = 1.5 / 460.0;
  const Eigen::Vector3d P_w = (sc.T_w_bi * T_b_c) * sc.P_ci;
  const MapPointFactor factor(P_w, sc.obs.xy_j, sigma);
  const ReprojectionFactor reprojection(sc.obs, sigma);
  // At the true pose the point reprojects onto its observation.
  Blocks blocks = sc.blocks(1.0 / sc.P_ci.z(), 0.0);
  const double* pose_j[] = {blocks[1].data(), blocks[4].data()};
  Eigen::Vector2d r;
  ASSERT_TRUE(factor.Evaluate(pose_j, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-9);
  // Moved off it: the value of the reprojection factor of the same point with λ held at the truth.
  std::vector<double> moved(7);
  const Eigen::Matrix<double, 6, 1> delta =
      (Eigen::Matrix<double, 6, 1>() << 0.03, -0.02, 0.01, 0.01, -0.02, 0.015).finished();
  PoseManifold().Plus(blocks[1].data(), delta.data(), moved.data());
  blocks[1] = moved;
  const double* pose_moved[] = {blocks[1].data(), blocks[4].data()};
  const std::vector<const double*> all = blockPointers(blocks);
  Eigen::Vector2d r_map;
  Eigen::Vector2d r_reprojection;
  ASSERT_TRUE(factor.Evaluate(pose_moved, r_map.data(), nullptr));
  ASSERT_TRUE(reprojection.Evaluate(all.data(), r_reprojection.data(), nullptr));
  EXPECT_GT(r_map.norm(), 1.0);
  EXPECT_LT((r_map - r_reprojection).norm(), 1e-9 * r_map.norm());
  expectJacobiansMatch(factor, {blocks[1], blocks[4]});
  // Away from the calibration, where the extrinsic's Jacobian is not that of the identity.
  expectJacobiansMatch(factor, {blocks[1], movedExtrinsicBlock()});
}

TEST(HeadingPositionPrior, PenalisesPositionAndHeadingButNotTiltAndJacobiansMatch) {
  // An upright Structure Core attitude (body x up), where the heading of one body axis is
  // undefined: the prior's closest-yaw heading is not.
  const Eigen::Quaterniond q0 = expQuaternion({0.0, -M_PI / 2.0, 0.0}) * expQuaternion({0.05, 0.1, -0.02});
  const Transform T0(q0, Eigen::Vector3d(1.0, -2.0, 1.4));
  const HeadingPositionPrior prior(T0, 0.01, 0.002);
  const auto residual = [&](const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
    const std::vector<double> block = poseBlock(p, q);
    const double* b[] = {block.data()};
    Eigen::Vector4d r;
    EXPECT_TRUE(prior.Evaluate(b, r.data(), nullptr));
    return r;
  };
  EXPECT_LT(residual(q0, T0.translation()).norm(), 1e-12);
  const Eigen::Vector4d moved = residual(q0, T0.translation() + Eigen::Vector3d(0.02, 0.0, -0.01));
  EXPECT_NEAR(moved(0), 2.0, 1e-9);
  EXPECT_NEAR(moved(2), -1.0, 1e-9);
  // A turn of 0.004 rad about the vertical is two sigmas of heading; a tilt is no heading at all.
  const Eigen::Quaterniond turned = expQuaternion({0.0, 0.0, 0.004}) * q0;
  EXPECT_NEAR(residual(turned, T0.translation())(3), 2.0, 1e-6);
  const Eigen::Quaterniond tilted = expQuaternion({0.03, 0.0, 0.0}) * q0;
  EXPECT_NEAR(residual(tilted, T0.translation())(3), 0.0, 1e-9);
  // Jacobians away from the prior's value, where they are not the identity's.
  const Eigen::Quaterniond q = expQuaternion({0.1, -0.05, 0.3}) * q0;
  expectJacobiansMatch(prior, {poseBlock(T0.translation() + Eigen::Vector3d(0.1, 0.2, 0.0), q)});
}

TEST(PosePrior, IsTheWhitenedPoseErrorAndJacobiansMatch) {
  const Transform& T0 = structureCoreExtrinsic();
  const PosePrior prior(T0, 0.02, 0.05);
  const std::vector<double> at = extrinsicBlock();
  const double* b0[] = {at.data()};
  Eigen::Matrix<double, 6, 1> r;
  ASSERT_TRUE(prior.Evaluate(b0, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
  // Moved by δ on the manifold: the residual is δ over its sigmas, to first order.
  const Eigen::Matrix<double, 6, 1> d =
      (Eigen::Matrix<double, 6, 1>() << 0.002, -0.001, 0.0, 0.001, 0.0, -0.002).finished();
  std::vector<double> moved(7);
  PoseManifold().Plus(at.data(), d.data(), moved.data());
  const double* b1[] = {moved.data()};
  ASSERT_TRUE(prior.Evaluate(b1, r.data(), nullptr));
  Eigen::Matrix<double, 6, 1> expected;
  expected << d.head<3>() / 0.02, d.tail<3>() / 0.05;
  EXPECT_LT((r - expected).norm(), 1e-3 * expected.norm());
  expectJacobiansMatch(prior, {movedExtrinsicBlock()});
}

TEST(DepthNoiseModel, StructureCoreFitAndDisparityModel) {
  DepthNoiseModel m;
  EXPECT_DOUBLE_EQ(m.sigmaDepth(0.5), 0.0007);
  EXPECT_NEAR(m.sigmaDepth(2.0), 0.00155816 * 4 - 0.00362021 * 2 + 0.00452812, 1e-15);
  EXPECT_NEAR(m.sigmaInverseDepth(2.0), m.sigmaDepth(2.0) / 4.0, 1e-15);
  m.kind = DepthNoiseModel::Kind::disparity;
  // σ_λ is constant in the disparity model: σ_γ/(f·l).
  EXPECT_NEAR(m.sigmaInverseDepth(1.0), m.sigmaInverseDepth(4.0), 1e-15);
  EXPECT_NEAR(m.sigmaInverseDepth(3.0), m.disparity_std_px / (m.focal_px * m.baseline_m), 1e-15);
  m.baseline_m = -1.0;
  EXPECT_THROW(m.validate(), ConfigError);
  EXPECT_THROW(parseDepthNoiseKind("kinect"), ConfigError);
}

// ---- marginalization -------------------------------------------------------------------

#include <rgbdvio/factors/marginalization.h>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/QR>

namespace {

// r = Σ_k A_k x_k − b over Euclidean blocks: a linear-Gaussian factor.
class LinearCost final : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd b) : A_(std::move(A)), b_(std::move(b)) {
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(a.cols()));
    set_num_residuals(static_cast<int>(b_.size()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, b_.size());
    r = -b_;
    for (size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(x[k], A_[k].cols());
      if (jacobians != nullptr && jacobians[k] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[k], A_[k].rows(),
                                                                                           A_[k].cols()) = A_[k];
      }
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd b_;
};

Eigen::MatrixXd randomMatrix(std::mt19937& rng, std::normal_distribution<double>& n, int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = n(rng);
  }
  return m;
}

void solve(ceres::Problem* problem) {
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
}

// A linear-Gaussian problem: costs[c] over the blocks x[links[c]].
struct LinearProblem {
  std::vector<std::vector<double>> x;
  std::vector<std::vector<int>> links;
  std::vector<std::unique_ptr<LinearCost>> costs;

  /// One random 2- or 3-row cost per link, with blocks of the sizes x has.
  void randomCosts(std::mt19937& rng, int rows) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (const auto& link : links) {
      std::vector<Eigen::MatrixXd> A;
      for (int b : link) A.push_back(randomMatrix(rng, n, rows, static_cast<int>(x[b].size())));
      costs.push_back(std::make_unique<LinearCost>(A, Eigen::VectorXd(randomMatrix(rng, n, rows, 1))));
    }
  }
  std::vector<double*> blocksOf(size_t c, std::vector<std::vector<double>>& values) const {
    std::vector<double*> blocks;
    for (int b : links[c]) blocks.push_back(values[b].data());
    return blocks;
  }
  /// The optimum of every block, all costs together.
  std::vector<std::vector<double>> fullOptimum() const {
    std::vector<std::vector<double>> values = x;
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (size_t c = 0; c < links.size(); ++c) problem.AddResidualBlock(costs[c].get(), nullptr, blocksOf(c, values));
    solve(&problem);
    return values;
  }
  /// Marginalizes the blocks `marginalized` (indices into x) at x, then solves the rest with the
  /// prior and the costs that touch none of them.
  std::vector<std::vector<double>> reducedOptimum(const std::set<int>& marginalized, int expected_tangent) const {
    std::vector<std::vector<double>> values = x;
    Marginalizer marginalizer;
    for (size_t c = 0; c < links.size(); ++c)
      marginalizer.addResidualBlock(costs[c].get(), nullptr, blocksOf(c, values));
    std::set<const double*> marg;
    for (int b : marginalized) marg.insert(values[b].data());
    const auto prior = marginalizer.marginalize(marg);
    EXPECT_NE(prior, nullptr);
    if (prior == nullptr) return values;
    EXPECT_EQ(prior->tangentSize(), expected_tangent);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    MarginalizationFactor prior_factor(prior);
    problem.AddResidualBlock(&prior_factor, nullptr, prior->blocks);
    for (size_t c = 0; c < links.size(); ++c) {
      const bool touches =
          std::any_of(links[c].begin(), links[c].end(), [&](int b) { return marginalized.count(b) > 0; });
      if (!touches) problem.AddResidualBlock(costs[c].get(), nullptr, blocksOf(c, values));
    }
    solve(&problem);
    return values;
  }
};

}  // namespace

TEST(Marginalization, PriorReproducesTheMarginalizedOptimumOnALinearGaussianProblem) {
  std::mt19937 rng(5);
  // Blocks x0 (2), x1 (3), x2 (2), x3 (1); x0 and x1 will be marginalized, at the (arbitrary)
  // linearization point x = 0.
  LinearProblem lp;
  lp.x = {{0, 0}, {0, 0, 0}, {0, 0}, {0}};
  lp.links = {{0, 1}, {0, 2}, {1, 2, 3}, {1, 3}, {2, 3}, {2}, {0}, {3}};
  lp.randomCosts(rng, 3);
  const auto full = lp.fullOptimum();
  const auto reduced = lp.reducedOptimum({0, 1}, 3);
  for (int b : {2, 3}) {
    for (size_t i = 0; i < lp.x[b].size(); ++i) EXPECT_NEAR(reduced[b][i], full[b][i], 1e-8) << "block " << b;
  }
}

// The estimator's case: a keyframe (x0, 3-d here) marginalized with the inverse depths anchored
// in it (1-d blocks, never two in one residual), kept blocks x1 (2) and x2 (2). The Marginalizer
// then eliminates the scalars one by one before x0; with two scalars in one residual it must
// fall back to the dense pseudo-inverse. Either way the prior reproduces the full optimum.
TEST(Marginalization, InverseDepthBlocksAreEliminatedOneByOneOrDenselyWhenCoupled) {
  for (const bool coupled : {false, true}) {
    std::mt19937 rng(11);
    const int num_scalars = 6;
    LinearProblem lp;
    lp.x = {{0, 0, 0}, {0, 0}, {0, 0}};
    lp.links = {{0, 1}, {1, 2}, {0}, {2}};
    std::set<int> marginalized = {0};
    for (int k = 0; k < num_scalars; ++k) {
      const int lam = 3 + k;
      lp.x.push_back({0});
      marginalized.insert(lam);
      lp.links.push_back({0, lam});               // the anchor's own depth prior / edge
      lp.links.push_back({lam, 0, 1 + (k % 2)});  // observed from a kept keyframe
    }
    if (coupled) lp.links.push_back({3, 4, 1});  // two inverse depths in one residual
    lp.randomCosts(rng, 2);
    const auto full = lp.fullOptimum();
    const auto reduced = lp.reducedOptimum(marginalized, 4);
    for (int b : {1, 2}) {
      for (size_t i = 0; i < lp.x[b].size(); ++i) {
        EXPECT_NEAR(reduced[b][i], full[b][i], 1e-8) << "block " << b << (coupled ? ", coupled" : "");
      }
    }
  }
}

TEST(Marginalization, RobustResidualsEnterThePriorAsCeresLinearizesThem) {
  for (const double offset : {0.3, 2.0, 6.0}) {
    std::vector<double> x = {0.1, -0.2};  // kept
    std::vector<double> y = {0.05};       // marginalized
    Eigen::MatrixXd Ax(2, 2), Ay(2, 1);
    Ax << 1.0, 0.5, -0.3, 2.0;
    Ay << 0.7, -1.1;
    LinearCost robust({Ax, Ay}, Eigen::Vector2d(offset, -0.5 * offset));
    Eigen::MatrixXd By(1, 1);
    By << 1.5;
    LinearCost on_y({By}, Eigen::VectorXd::Constant(1, 0.2));
    ceres::CauchyLoss loss(1.0);

    Marginalizer marginalizer;
    marginalizer.addResidualBlock(&robust, &loss, {x.data(), y.data()});
    marginalizer.addResidualBlock(&on_y, nullptr, {y.data()});
    const auto prior = marginalizer.marginalize({y.data()});
    ASSERT_NE(prior, nullptr);
    const Eigen::MatrixXd H_prior = prior->J.transpose() * prior->J;
    const Eigen::VectorXd g_prior = prior->J.transpose() * prior->r0;

    // Ceres' linearization of the same blocks (loss applied), then the Schur complement on y.
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddResidualBlock(&robust, &loss, x.data(), y.data());
    problem.AddResidualBlock(&on_y, nullptr, y.data());
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = {x.data(), y.data()};
    std::vector<double> r;
    ceres::CRSMatrix crs;
    ASSERT_TRUE(problem.Evaluate(eo, nullptr, &r, nullptr, &crs));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int i = 0; i < crs.num_rows; ++i) {
      for (int k = crs.rows[i]; k < crs.rows[i + 1]; ++k) J(i, crs.cols[k]) = crs.values[k];
    }
    const Eigen::VectorXd rv = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<int>(r.size()));
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * rv;
    const Eigen::MatrixXd H_expected =
        H.topLeftCorner(2, 2) - H.topRightCorner(2, 1) * H.bottomRightCorner(1, 1).inverse() * H.bottomLeftCorner(1, 2);
    const Eigen::VectorXd g_expected =
        g.head(2) - H.topRightCorner(2, 1) * H.bottomRightCorner(1, 1).inverse() * g.tail(1);
    const double s = std::pow(
        (Ax * Eigen::Map<Eigen::Vector2d>(x.data()) + Ay * y[0] - Eigen::Vector2d(offset, -0.5 * offset)).norm(), 2);
    EXPECT_NEAR((H_prior - H_expected).norm(), 0.0, 1e-9 * H_expected.norm()) << "s = " << s;
    EXPECT_NEAR((g_prior - g_expected).norm(), 0.0, 1e-9 * (1.0 + g_expected.norm())) << "s = " << s;
  }
}

// projectOutOfPrior leaves the prior flat along the given directions (J N = 0, so no cost and
// no gradient there) and as it was on their orthogonal complement; directions of the wrong
// size are refused.
TEST(Marginalization, ProjectingDirectionsOutOfThePriorFlattensOnlyThem) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto randm = [&](int r, int c) { return randomMatrix(rng, n, r, c); };
  // x0 (2) is marginalized; the prior is on x1 (3) and x2 (2).
  std::vector<std::vector<double>> x = {{0, 0}, {0.1, -0.2, 0.3}, {0.5, 0.4}};
  std::vector<std::unique_ptr<LinearCost>> costs;
  Marginalizer marginalizer;
  const std::vector<std::vector<int>> links = {{0, 1}, {0, 2}, {0, 1, 2}, {0}};
  for (const auto& link : links) {
    std::vector<Eigen::MatrixXd> A;
    std::vector<double*> blocks;
    for (int b : link) {
      A.push_back(randm(4, static_cast<int>(x[b].size())));
      blocks.push_back(x[b].data());
    }
    costs.push_back(std::make_unique<LinearCost>(A, Eigen::VectorXd(randm(4, 1))));
    marginalizer.addResidualBlock(costs.back().get(), nullptr, blocks);
  }
  const auto prior = marginalizer.marginalize({x[0].data()});
  ASSERT_NE(prior, nullptr);
  ASSERT_EQ(prior->tangentSize(), 5);
  const Eigen::MatrixXd J_before = prior->J;
  Eigen::MatrixXd N = randm(5, 2);
  N.col(1) = 2.0 * N.col(0) + randm(5, 1) * 0.5;  // independent, not orthogonal
  ASSERT_GT((J_before * N).norm(), 1e-3);         // the prior did say something along N

  projectOutOfPrior(prior.get(), N);
  EXPECT_LT((prior->J * N).norm(), 1e-10 * J_before.norm());
  EXPECT_LT(std::abs((prior->J.transpose() * prior->r0).dot(N.col(0))), 1e-9 * J_before.norm());
  // A direction orthogonal to both columns of N sees the prior unchanged.
  const Eigen::MatrixXd Q = N.householderQr().householderQ();
  const Eigen::VectorXd orthogonal = Q.col(2) + 0.5 * Q.col(4);
  EXPECT_LT((prior->J * orthogonal - J_before * orthogonal).norm(), 1e-10 * J_before.norm());

  EXPECT_THROW(projectOutOfPrior(prior.get(), Eigen::MatrixXd::Ones(4, 1)), InputError);
}

TEST(Marginalization, PriorOnPoseBlocksHasCorrectJacobians) {
  // A prior built on a pose and a Euclidean block, evaluated away from its linearization point.
  const Transform& T_b_c = structureCoreExtrinsic();
  const Transform T_w_bi(expQuaternion({0.1, -0.2, 0.3}), Eigen::Vector3d(0.3, -0.2, 1.0));
  const Transform T_w_bj(expQuaternion({0.15, -0.1, 0.35}), Eigen::Vector3d(0.5, -0.1, 1.1));
  AnchoredObservation obs;
  obs.xy_i = {0.1, -0.1};
  obs.xy_j = {0.12, -0.05};
  ReprojectionFactor f1(obs, 1.5 / 460.0);
  obs.xy_j = {0.08, -0.12};
  ReprojectionFactor f2(obs, 1.5 / 460.0);
  std::vector<double> pi = poseBlock(T_w_bi.translation(), T_w_bi.rotation());
  std::vector<double> pj = poseBlock(T_w_bj.translation(), T_w_bj.rotation());
  std::vector<double> lambda = {0.4};
  std::vector<double> lambda2 = {0.5};
  std::vector<double> td = {0.0};
  std::vector<double> depth_scale = {1.0};
  InverseDepthPrior p1(2.4, 0.01);
  Marginalizer m;
  std::vector<double> extrinsic = poseBlock(T_b_c.translation(), T_b_c.rotation());
  m.addResidualBlock(&f1, nullptr, {pi.data(), pj.data(), lambda.data(), td.data(), extrinsic.data()});
  m.addResidualBlock(&f2, nullptr, {pi.data(), pj.data(), lambda2.data(), td.data(), extrinsic.data()});
  m.addResidualBlock(&p1, nullptr, {lambda.data(), depth_scale.data()});
  const auto prior = m.marginalize({lambda.data()}, {td.data(), extrinsic.data(), depth_scale.data()});
  ASSERT_NE(prior, nullptr);
  // f2 does not touch λ and stays out: the prior covers pose_i and pose_j only (t_d, T_b_c and
  // the depth scale constant).
  EXPECT_EQ(prior->tangentSize(), 6 + 6);
  EXPECT_EQ(prior->J.rows(), 2);  // one 2-d reprojection linearized: rank 2
  MarginalizationFactor factor(prior);
  // Blocks in the prior's order, moved away from x₀.
  Blocks blocks;
  for (size_t k = 0; k < prior->blocks.size(); ++k) {
    std::vector<double> b = prior->x0[k];
    if (b.size() == 7) {
      std::vector<double> moved(7);
      const Eigen::Matrix<double, 6, 1> d =
          (Eigen::Matrix<double, 6, 1>() << 0.1, -0.05, 0.02, 0.3, -0.2, 0.25).finished();
      PoseManifold().Plus(b.data(), d.data(), moved.data());
      b = moved;
    } else {
      for (double& v : b) v += 0.05;
    }
    blocks.push_back(b);
  }
  expectJacobiansMatch(factor, blocks);
}
