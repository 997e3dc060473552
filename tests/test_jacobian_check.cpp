// The shared Jacobian helper must itself be able to fail: a wrong Jacobian is rejected.
#include "jacobian_check.h"

#include <Eigen/Core>

namespace {

Eigen::VectorXd cubic(const Eigen::VectorXd& x) {
  Eigen::VectorXd y(2);
  y << x(0) * x(0) * x(1), std::sin(x(1));
  return y;
}

}  // namespace

TEST(JacobianCheck, AcceptsCorrectAndRejectsWrongJacobian) {
  const Eigen::Vector2d x0(0.7, -0.3);
  const auto f = [&](const Eigen::VectorXd& d) { return cubic(x0 + d); };
  Eigen::MatrixXd J(2, 2);
  J << 2 * x0(0) * x0(1), x0(0) * x0(0), 0.0, std::cos(x0(1));
  EXPECT_TRUE(rgbdvio::test::jacobianMatches(J, rgbdvio::test::numericJacobian(f, 2)));
  Eigen::MatrixXd wrong = J;
  wrong(1, 1) *= 1.01;
  EXPECT_FALSE(rgbdvio::test::jacobianMatches(wrong, rgbdvio::test::numericJacobian(f, 2)));
  EXPECT_FALSE(rgbdvio::test::jacobianMatches(Eigen::MatrixXd::Zero(2, 3), J));
}
