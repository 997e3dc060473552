// fitCameraMotion: rest, a turning hand and a steady push told apart by tracks with depth.
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/init/image_stillness.h>

#include <gtest/gtest.h>

#include <random>
#include <vector>

using namespace rgbdvio;

namespace {

constexpr double kStillnessFocal = 460.0;

// Tracks of points 1–4 m away seen before and after P_c1 = R P_c0 + t, with 0.2 px noise
// and, for the first `outliers`, a 20 px slip.
std::vector<StillnessTrack> tracks(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, int n, int outliers = 0) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.6, 0.6), depth(1.0, 4.0);
  std::normal_distribution<double> noise(0.0, 0.2 / kStillnessFocal);
  std::vector<StillnessTrack> out;
  for (int k = 0; k < n; ++k) {
    StillnessTrack tr;
    tr.xy0 = {xy(rng), xy(rng)};
    tr.depth0_m = depth(rng);
    const Eigen::Vector3d P1 = R * (tr.depth0_m * Eigen::Vector3d(tr.xy0.x(), tr.xy0.y(), 1.0)) + t;
    tr.xy1 = P1.head<2>() / P1.z() + Eigen::Vector2d(noise(rng), noise(rng));
    if (k < outliers) tr.xy1 += Eigen::Vector2d(20.0, -5.0) / kStillnessFocal;
    out.push_back(tr);
  }
  return out;
}

double degrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return logSO3(a * b.transpose()).norm() * 180.0 / M_PI; }

}  // namespace

TEST(FitCameraMotion, AHandTurningAtRestIsNotTranslationAndItsRotationIsTheImages) {
  // 2° of turn in a second, the gyro (biased) reading 0.6° more about another axis.
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.02, -0.025, 0.01));
  const Eigen::Matrix3d R_gyro = expSO3(Eigen::Vector3d(0.0, 0.0, 0.0105)) * R;
  const CameraMotionFit fit = fitCameraMotion(tracks(R, Eigen::Vector3d::Zero(), 120, 12), R_gyro, 0.01, kStillnessFocal);
  ASSERT_TRUE(fit.ok);
  EXPECT_LT(fit.t_c1_c0.norm(), 0.002);
  EXPECT_LT(degrees(fit.R_c1_c0, R), 0.03);
  EXPECT_EQ(fit.tracks_used, 108);  // the 12 slipped tracks left out
  EXPECT_LT(fit.rms_px, 0.4);
}

TEST(FitCameraMotion, ASteadyPushIsTranslationNotRotation) {
  // 0.38 m sideways in a second, no turn, the gyro right: what a still IMU cannot see.
  const Eigen::Vector3d t(0.38, 0.0, 0.02);
  const CameraMotionFit fit =
      fitCameraMotion(tracks(Eigen::Matrix3d::Identity(), t, 80), Eigen::Matrix3d::Identity(), 0.01, kStillnessFocal);
  ASSERT_TRUE(fit.ok);
  EXPECT_LT((fit.t_c1_c0 - t).norm(), 0.01);
  EXPECT_LT(degrees(fit.R_c1_c0, Eigen::Matrix3d::Identity()), 0.2);
  // The same push, slow: 1.5 cm in a second is still told from rest.
  const Eigen::Vector3d slow(0.015, 0.0, 0.0);
  const CameraMotionFit slow_fit =
      fitCameraMotion(tracks(Eigen::Matrix3d::Identity(), slow, 80), Eigen::Matrix3d::Identity(), 0.01, kStillnessFocal);
  ASSERT_TRUE(slow_fit.ok);
  EXPECT_NEAR(slow_fit.t_c1_c0.norm(), 0.015, 0.004);
}

TEST(FitCameraMotion, NeedsTenTracksWithDepth) {
  std::vector<StillnessTrack> few = tracks(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 30);
  for (size_t k = 9; k < few.size(); ++k) few[k].depth0_m = 0.0;  // no depth reading
  EXPECT_FALSE(fitCameraMotion(few, Eigen::Matrix3d::Identity(), 0.01, kStillnessFocal).ok);
  few[9].depth0_m = 2.0;
  EXPECT_TRUE(fitCameraMotion(few, Eigen::Matrix3d::Identity(), 0.01, kStillnessFocal).ok);
}
