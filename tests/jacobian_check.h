// Shared test helper: numeric Jacobians by central differences and an assertion that an
// analytic Jacobian matches one. Every analytic Jacobian of the project is checked with it.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <sstream>

namespace rgbdvio::test {

/// d f(δ) / d δ at δ = 0, by central differences. `f` maps an Eigen::VectorXd perturbation of
/// size `dim` (applied however the parameter's manifold applies it) to an Eigen::VectorXd.
template <typename F>
Eigen::MatrixXd numericJacobian(F&& f, int dim, double step = 1e-6) {
  Eigen::VectorXd d = Eigen::VectorXd::Zero(dim);
  const Eigen::VectorXd f0 = f(d);
  Eigen::MatrixXd J(f0.size(), dim);
  for (int i = 0; i < dim; ++i) {
    d.setZero();
    d(i) = step;
    const Eigen::VectorXd fp = f(d);
    d(i) = -step;
    const Eigen::VectorXd fm = f(d);
    J.col(i) = (fp - fm) / (2.0 * step);
  }
  return J;
}

/// Passes when every entry satisfies |A − N| ≤ abs_tol + rel_tol · max|N|; on failure the
/// message shows both matrices and the worst entry.
inline ::testing::AssertionResult jacobianMatches(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric,
                                                  double rel_tol = 1e-5, double abs_tol = 1e-7) {
  if (analytic.rows() != numeric.rows() || analytic.cols() != numeric.cols()) {
    return ::testing::AssertionFailure() << "size mismatch: analytic " << analytic.rows() << "x" << analytic.cols()
                                         << ", numeric " << numeric.rows() << "x" << numeric.cols();
  }
  if (!analytic.allFinite()) return ::testing::AssertionFailure() << "analytic Jacobian is not finite";
  const double scale = numeric.cwiseAbs().maxCoeff();
  const double tol = abs_tol + rel_tol * scale;
  Eigen::Index r = 0;
  Eigen::Index c = 0;
  const double worst = (analytic - numeric).cwiseAbs().maxCoeff(&r, &c);
  if (worst <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << "worst entry (" << r << "," << c << "): analytic " << analytic(r, c) << " vs numeric " << numeric(r, c)
     << " (|diff| " << worst << " > tol " << tol << ")\nanalytic:\n"
     << analytic << "\nnumeric:\n"
     << numeric;
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace rgbdvio::test
