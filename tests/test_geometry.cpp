// Property tests of the SO(3)/SE(3) helpers over random inputs, including near-zero and
// near-π angles, with every Jacobian checked against numeric differentiation.
#include "jacobian_check.h"

#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace rgbdvio;
using rgbdvio::test::jacobianMatches;
using rgbdvio::test::numericJacobian;

namespace {

// Random rotation vectors with angles spread over (0, π), plus the hard cases.
std::vector<Eigen::Vector3d> sampleRotationVectors(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, M_PI);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    out.push_back(angle(rng) * axis);
  }
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  for (double a : {0.0, 1e-12, 1e-8, 1e-6, 9e-6, 1.1e-5, 1e-3, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9}) {
    out.push_back(a * axis);
  }
  return out;
}

}  // namespace

TEST(SO3, ExpLogRoundTripOverRandomAndExtremeAngles) {
  for (const Eigen::Vector3d& phi : sampleRotationVectors(1, 500)) {
    const Eigen::Matrix3d R = expSO3(phi);
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    // log(exp(φ)) = φ for |φ| < π; matrix and quaternion forms agree.
    EXPECT_LT((logSO3(R) - phi).norm(), 1e-8 * std::max(1.0, 1.0 / (M_PI - phi.norm() + 1e-3))) << phi.transpose();
    EXPECT_LT((logQuaternion(expQuaternion(phi)) - phi).norm(), 1e-12) << phi.transpose();
    EXPECT_LT((expQuaternion(phi).toRotationMatrix() - R).norm(), 1e-12);
    // exp(log(R)) = R.
    EXPECT_LT((expSO3(logSO3(R)) - R).norm(), 1e-9);
  }
}

TEST(SO3, LogOfRotationByPiReturnsAngleOfPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
  const Eigen::Vector3d phi = logSO3(R);
  EXPECT_NEAR(phi.norm(), M_PI, 1e-9);
  EXPECT_NEAR(std::abs(phi.normalized().dot(axis)), 1.0, 1e-9);
  EXPECT_LT((expSO3(phi) - R).norm(), 1e-9);
}

TEST(SO3, SkewIsTheCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.0);
  const Eigen::Vector3d b(-0.7, 0.4, 0.1);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((unskew(skew(a)) - a).norm(), 1e-15);
  EXPECT_LT((skew(a) + skew(a).transpose()).norm(), 1e-15);
}

TEST(SO3, RightJacobianMatchesNumericDerivativeOfExp) {
  for (const Eigen::Vector3d& phi : sampleRotationVectors(2, 200)) {
    if (phi.norm() > M_PI - 1e-2) continue;  // Log is discontinuous at π
    const Eigen::Matrix3d R = expSO3(phi);
    // Log(Exp(φ)ᵀ Exp(φ + δ)) ≈ Jr(φ) δ
    const auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return logSO3(R.transpose() * expSO3(phi + d.head<3>()));
    };
    EXPECT_TRUE(jacobianMatches(rightJacobianSO3(phi), numericJacobian(f, 3), 1e-6, 1e-8)) << phi.transpose();
    // Log(Exp(φ) Exp(δ)) ≈ φ + Jr⁻¹(φ) δ
    const auto g = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return logSO3(R * expSO3(d.head<3>())); };
    EXPECT_TRUE(jacobianMatches(rightJacobianInverseSO3(phi), numericJacobian(g, 3), 1e-5, 1e-7)) << phi.transpose();
    EXPECT_LT((rightJacobianSO3(phi) * rightJacobianInverseSO3(phi) - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    // Left Jacobian: Exp(φ + δ) ≈ Exp(Jl δ) Exp(φ)
    const auto h = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return logSO3(expSO3(phi + d.head<3>()) * R.transpose());
    };
    EXPECT_TRUE(jacobianMatches(leftJacobianSO3(phi), numericJacobian(h, 3), 1e-6, 1e-8));
  }
}

TEST(SO3, SmallAngleQuaternionIsFirstOrderExp) {
  const Eigen::Vector3d dtheta(1e-4, -2e-4, 3e-4);
  const Eigen::Quaterniond a = smallAngleQuaternion(dtheta).normalized();
  const Eigen::Quaterniond b = expQuaternion(dtheta);
  // Error is third order in the angle.
  EXPECT_LT(rotationAngle(a, b), 1e-11);
  EXPECT_GT(canonicalQuaternion(Eigen::Quaterniond(-1, 0, 0, 0)).w(), 0.0);
}

TEST(SO3, QuaternionProductMatrices) {
  const Eigen::Quaterniond p = expQuaternion(Eigen::Vector3d(0.2, -0.4, 1.0));
  const Eigen::Quaterniond q = expQuaternion(Eigen::Vector3d(-1.3, 0.1, 0.5));
  const Eigen::Quaterniond pq = p * q;
  const Eigen::Vector4d pq_wxyz(pq.w(), pq.x(), pq.y(), pq.z());
  EXPECT_LT((quaternionLeft(p) * Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()) - pq_wxyz).norm(), 1e-14);
  EXPECT_LT((quaternionRight(q) * Eigen::Vector4d(p.w(), p.x(), p.y(), p.z()) - pq_wxyz).norm(), 1e-14);
}

TEST(SO3, ClosestYawAngleIsTheHeadingOfARotationForEveryAttitude) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  for (const double psi : {0.0, 0.3, -1.2, 3.0}) {
    const Eigen::Matrix3d Rz = Eigen::AngleAxisd(psi, z).toRotationMatrix();
    EXPECT_NEAR(closestYawAngle(Rz), psi, 1e-12);
    // A small tilt on top changes the heading only to second order.
    const Eigen::Matrix3d tilted = Rz * expSO3(Eigen::Vector3d(0.01, -0.02, 0.0));
    EXPECT_NEAR(closestYawAngle(tilted), psi, 1e-3);
  }
  // The failure it replaces: a device whose body x axis is nearly vertical (as held in the
  // VCU-RVI recordings and the built-in walks). A pure 0.1° tilt of its attitude has no heading
  // change, but the heading of its x axis moves by degrees.
  const Eigen::Matrix3d R_w_b = expSO3(Eigen::Vector3d(0.0, -M_PI / 2 + 0.05, 0.0));  // x axis 2.9° off vertical
  const Eigen::Matrix3d tilt = expSO3(Eigen::Vector3d(0.0017, 0.0, 0.0));
  const Eigen::Matrix3d D = (tilt * R_w_b) * R_w_b.transpose();
  EXPECT_NEAR(closestYawAngle(D), 0.0, 1e-9);
  const auto axis_heading = [](const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); };
  EXPECT_GT(std::abs(axis_heading(tilt * R_w_b) - axis_heading(R_w_b)), 10.0 * 0.0017);
}

TEST(SE3, CompositionInverseAndPointMapping) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Transform T_a_b(expQuaternion({n(rng), n(rng), n(rng)}), Eigen::Vector3d(n(rng), n(rng), n(rng)));
    const Transform T_b_c(expQuaternion({n(rng), n(rng), n(rng)}), Eigen::Vector3d(n(rng), n(rng), n(rng)));
    const Eigen::Vector3d x_c(n(rng), n(rng), n(rng));
    EXPECT_LT(((T_a_b * T_b_c) * x_c - T_a_b * (T_b_c * x_c)).norm(), 1e-12);
    EXPECT_TRUE((T_a_b * T_a_b.inverse()).isApprox(Transform::identity(), 1e-12));
    EXPECT_LT(((T_a_b * T_b_c).matrix() - T_a_b.matrix() * T_b_c.matrix()).norm(), 1e-12);
    EXPECT_TRUE(Transform(T_a_b.matrix()).isApprox(T_a_b, 1e-12));
    const Eigen::Matrix<double, 6, 1> xi = logSE3(T_a_b);
    if (xi.tail<3>().norm() < M_PI - 1e-3) {
      EXPECT_TRUE(expSE3(xi).isApprox(T_a_b, 1e-9));
    }
  }
}

TEST(SE3, InterpolationHitsEndpointsAndMidpoint) {
  const Transform a(expQuaternion({0.1, 0.2, -0.3}), Eigen::Vector3d(1.0, 2.0, 3.0));
  const Transform b(expQuaternion({-0.5, 0.7, 0.2}), Eigen::Vector3d(-1.0, 0.0, 5.0));
  EXPECT_TRUE(interpolate(a, b, 0.0).isApprox(a, 1e-12));
  EXPECT_TRUE(interpolate(a, b, 1.0).isApprox(b, 1e-12));
  const Transform m = interpolate(a, b, 0.5);
  EXPECT_NEAR(rotationAngle(a.rotation(), m.rotation()), rotationAngle(m.rotation(), b.rotation()), 1e-12);
  EXPECT_LT((m.translation() - Eigen::Vector3d(0.0, 1.0, 4.0)).norm(), 1e-12);
}
