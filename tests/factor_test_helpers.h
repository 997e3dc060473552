// Shared helpers of the factor tests: parameter blocks of the pose layout, the calibration used
// as the extrinsic, and the assertion that a factor's analytic Jacobians match central
// differences on the blocks' manifolds (jacobian_check.h).
#pragma once

#include "jacobian_check.h"

#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/transform.h>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <vector>

namespace rgbdvio::test {

using Blocks = std::vector<std::vector<double>>;

// Residual of `cost` at `blocks`, with block k moved by δ on its manifold.
inline Eigen::VectorXd evaluateMoved(const ceres::CostFunction& cost, Blocks blocks, size_t k,
                                     const Eigen::VectorXd& d) {
  if (blocks[k].size() == 7) {
    std::vector<double> moved(7);
    PoseManifold().Plus(blocks[k].data(), d.data(), moved.data());
    blocks[k] = moved;
  } else {
    for (size_t i = 0; i < blocks[k].size(); ++i) blocks[k][i] += d(static_cast<Eigen::Index>(i));
  }
  std::vector<const double*> ptrs;
  for (const auto& b : blocks) ptrs.push_back(b.data());
  Eigen::VectorXd r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), nullptr));
  return r;
}

// Asserts every block's analytic Jacobian (tangent columns) against central differences, and
// that the unused 7th column of pose blocks is zero.
inline void expectJacobiansMatch(const ceres::CostFunction& cost, const Blocks& blocks, double rel_tol = 1e-5,
                                 double abs_tol = 1e-6) {
  const int m = cost.num_residuals();
  std::vector<const double*> ptrs;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(blocks.size());
  std::vector<double*> jac_ptrs;
  for (size_t k = 0; k < blocks.size(); ++k) {
    ptrs.push_back(blocks[k].data());
    jac[k].resize(m, static_cast<Eigen::Index>(blocks[k].size()));
    jac_ptrs.push_back(jac[k].data());
  }
  Eigen::VectorXd r(m);
  ASSERT_TRUE(cost.Evaluate(ptrs.data(), r.data(), jac_ptrs.data()));
  for (size_t k = 0; k < blocks.size(); ++k) {
    const int tangent = blocks[k].size() == 7 ? 6 : static_cast<int>(blocks[k].size());
    const auto f = [&](const Eigen::VectorXd& d) { return evaluateMoved(cost, blocks, k, d); };
    const Eigen::MatrixXd numeric = numericJacobian(f, tangent, 1e-6);
    EXPECT_TRUE(jacobianMatches(jac[k].leftCols(tangent), numeric, rel_tol, abs_tol)) << "parameter block " << k;
    if (blocks[k].size() == 7) {
      EXPECT_EQ(jac[k].col(6).norm(), 0.0) << "parameter block " << k;
    }
  }
}

inline std::vector<double> poseBlock(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  std::vector<double> b(7);
  packPose(p, q, b.data());
  return b;
}

inline const Transform& structureCoreExtrinsic() {
  // R_b_c and p_b_c of the VCU-RVI Structure Core calibration (rounded).
  static const Transform T_b_c((Eigen::Matrix3d() << 0.00193013, -0.999997, 0.00115338, -0.999996, -0.0019327,
                                -0.00223606, 0.00223829, -0.00114906, -0.999997)
                                   .finished(),
                               Eigen::Vector3d(-0.00817048, 0.015075, -0.0110795));
  return T_b_c;
}

inline std::vector<double> extrinsicBlock() {
  return poseBlock(structureCoreExtrinsic().translation(), structureCoreExtrinsic().rotation());
}

// The extrinsic 3 cm and 3° away from the calibration: where online calibration evaluates it.
inline std::vector<double> movedExtrinsicBlock() {
  std::vector<double> moved(7);
  const Eigen::Matrix<double, 6, 1> d =
      (Eigen::Matrix<double, 6, 1>() << 0.02, -0.01, 0.02, 0.03, 0.02, -0.04).finished();
  PoseManifold().Plus(extrinsicBlock().data(), d.data(), moved.data());
  return moved;
}

inline std::vector<const double*> blockPointers(const Blocks& blocks) {
  std::vector<const double*> ptrs;
  for (const auto& b : blocks) ptrs.push_back(b.data());
  return ptrs;
}

}  // namespace rgbdvio::test
