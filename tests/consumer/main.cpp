// Links the installed rgbdvio package and checks a few results, as a user program would.
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/version.h>

#include <cmath>
#include <iostream>

int main() {
  using namespace rgbdvio;
  const Eigen::Vector3d phi(0.1, -0.2, 0.3);
  const double so3_err = (logSO3(expSO3(phi)) - phi).norm();

  const PinholeCamera camera(640, 480, 460.0, 460.0, 320.0, 240.0);
  const Eigen::Vector2d uv = camera.project(Eigen::Vector3d(0.1, -0.05, 2.0));
  const double cam_err = (camera.unproject(uv) - Eigen::Vector3d(0.05, -0.025, 1.0)).norm();

  // One second at rest: the preintegrated velocity is the specific force times the time.
  Preintegration preint(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  const Eigen::Vector3d f(0.0, 0.0, 9.81);
  for (int k = 0; k <= 200; ++k) {
    (void)preint.add(ImuSample{static_cast<int64_t>(k) * 5'000'000, Eigen::Vector3d::Zero(), f});
  }
  const double imu_err = (preint.deltaV() - f).norm();

  std::cout << "rgbdvio " << RGBDVIO_VERSION_STRING << ": so3 " << so3_err << ", camera " << cam_err << ", imu "
            << imu_err << "\n";
  return (so3_err < 1e-12 && cam_err < 1e-12 && imu_err < 1e-9) ? 0 : 1;
}
