// PinholeCamera: projection and back-projection round trips, iterative undistortion
// converging on strong (EuRoC) distortion, and projection Jacobians vs numeric ones.
#include "jacobian_check.h"

#include <rgbdvio/geometry/pinhole_camera.h>

#include <gtest/gtest.h>

#include <random>

using namespace rgbdvio;
using rgbdvio::test::jacobianMatches;
using rgbdvio::test::numericJacobian;

namespace {

PinholeCamera eurocCam0() {
  return PinholeCamera(752, 480, 458.654, 457.296, 367.215, 248.375,
                       RadTanDistortion{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}
PinholeCamera structureCore() {
  return PinholeCamera(640, 480, 459.357, 459.764, 332.695, 258.998);
}

}  // namespace

TEST(PinholeCamera, ProjectUnprojectRoundTripOverTheWholeImage) {
  for (const PinholeCamera& cam : {eurocCam0(), structureCore()}) {
    double worst = 0.0;
    for (int v = 0; v < cam.height(); v += 8) {
      for (int u = 0; u < cam.width(); u += 8) {
        const Eigen::Vector2d uv(u, v);
        bool converged = false;
        const Eigen::Vector2d xy = cam.pixelToNormalized(uv, &converged);
        EXPECT_TRUE(converged) << uv.transpose();
        const Eigen::Vector3d p = 2.5 * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
        worst = std::max(worst, (cam.project(p) - uv).norm());
      }
    }
    EXPECT_LT(worst, 1e-9);
  }
}

TEST(PinholeCamera, UndistortedPointsAreStraight) {
  // Without distortion the projection of a 3D line is a line; with it, only after undistortion.
  const PinholeCamera cam = eurocCam0();
  std::vector<Eigen::Vector2d> xy;
  for (int i = 0; i <= 10; ++i) {
    const Eigen::Vector3d p(-1.0 + 0.2 * i, 0.6, 1.5);
    xy.push_back(cam.pixelToNormalized(cam.project(p)));
  }
  for (const auto& q : xy) EXPECT_NEAR(q.y(), 0.4, 1e-10);
}

TEST(PinholeCamera, ProjectionJacobianMatchesNumeric) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-0.6, 0.6);
  std::uniform_real_distribution<double> z(0.4, 6.0);
  for (const PinholeCamera& cam : {eurocCam0(), structureCore()}) {
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
      Eigen::Matrix<double, 2, 3> J;
      cam.project(p, &J);
      const auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return cam.project(p + d.head<3>()); };
      EXPECT_TRUE(jacobianMatches(J, numericJacobian(f, 3), 1e-6, 1e-6));
      Eigen::Matrix2d Jd;
      const Eigen::Vector2d n = p.head<2>() / p.z();
      cam.distort(n, &Jd);
      const auto g = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return cam.distort(n + d.head<2>()); };
      EXPECT_TRUE(jacobianMatches(Jd, numericJacobian(g, 2), 1e-7, 1e-9));
    }
  }
}

TEST(PinholeCamera, RejectsInvalidParameters) {
  EXPECT_THROW(PinholeCamera(0, 480, 400, 400, 320, 240), ConfigError);
  EXPECT_THROW(PinholeCamera(640, 480, -1, 400, 320, 240), ConfigError);
  EXPECT_THROW(PinholeCamera(640, 480, 400, 400, std::nan(""), 240), ConfigError);
}

TEST(PinholeCamera, ImageBounds) {
  const PinholeCamera cam = structureCore();
  EXPECT_TRUE(cam.isInImage({0.0, 0.0}));
  EXPECT_FALSE(cam.isInImage({639.5, 10.0}));
  EXPECT_FALSE(cam.isInImage({5.0, 5.0}, 10.0));
  EXPECT_NEAR(cam.focalLength(), 0.5 * (459.357 + 459.764), 1e-12);
}
