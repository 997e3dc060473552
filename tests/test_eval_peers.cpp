// The evaluator against real peer results on VCU-RVI: reproduces the reference ATE figures of
// ../shared/data/README.md (measured with evo) and recovers a consistent gravity direction.
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/io/trajectory_io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "shared_data.h"

namespace rgbdvio {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

EvaluationResult evaluatePeer(const std::string& peer, const std::string& sequence) {
  const Trajectory gt = readTrajectory(test::sharedPath("data/vcu-rvi/groundtruth/" + sequence + ".tum"));
  const Trajectory est = readTrajectory(test::sharedPath("data/vcu-rvi/peers/" + peer + "/" + sequence + ".csv"));
  return evaluateTrajectory(gt, est);  // defaults: SE(3), 20 ms, as the reference figures
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

TEST(EvalPeers, ReproducesTheReferenceAteOfFourPeersToTheMillimetre) {
  RGBDVIO_REQUIRE_SHARED("data/vcu-rvi/peers");
  struct Reference {
    const char* sequence;
    const char* peer;
    double ate_rmse_m;
  };
  // ../shared/data/README.md, "Reference figures measured here" (evo, SE(3), 20 ms).
  const Reference refs[] = {
      {"lab_simple1", "vins-mono", 0.091}, {"lab_simple1", "vins-rgbd", 0.098}, {"lab_simple1", "dui-vio", 0.086},
      {"lab_simple1", "rgbd-vio", 0.092},  {"lab_motion2", "vins-mono", 0.429}, {"lab_motion2", "vins-rgbd", 0.412},
      {"lab_motion2", "dui-vio", 0.378},   {"lab_motion2", "rgbd-vio", 0.226},
  };
  for (const Reference& ref : refs) {
    const EvaluationResult r = evaluatePeer(ref.peer, ref.sequence);
    // The reference has 3 decimals: agreement to the millimetre means |ours − ref| ≤ 0.5 mm.
    EXPECT_NEAR(r.ate.position_m.rmse, ref.ate_rmse_m, 0.0005 + 1e-12) << ref.sequence << " " << ref.peer;
    EXPECT_GT(r.ate.matched, 300u) << ref.sequence << " " << ref.peer;
    std::printf("%-12s %-10s ATE RMSE %.4f m (reference %.3f m), %zu matched\n", ref.sequence, ref.peer,
                r.ate.position_m.rmse, ref.ate_rmse_m, r.ate.matched);
  }
}

TEST(EvalPeers, GravityFromThreePeersAgreesOnLabSimple1) {
  RGBDVIO_REQUIRE_SHARED("data/vcu-rvi/peers");
  // The peers' world frames have z up; R_gt_est · (0,0,−1) is gravity in the (not
  // gravity-aligned) motion-capture frame. Expected ≈ (−0.98, −0.05, −0.19).
  const Eigen::Vector3d expected = Eigen::Vector3d(-0.98, -0.05, -0.19).normalized();
  const char* peers[] = {"vins-mono", "vins-rgbd", "dui-vio"};
  Eigen::Vector3d g[3];
  for (int k = 0; k < 3; ++k) {
    g[k] = gravityInGroundTruthFrame(evaluatePeer(peers[k], "lab_simple1").ate.alignment);
    EXPECT_NEAR(g[k].norm(), 1.0, 1e-12);
    // 1°: the peers' own tilt errors (each estimates gravity from its IMU) plus the 2-decimal
    // rounding of the expected vector (≤ 0.4°).
    EXPECT_LT(angleDeg(g[k], expected), 1.0) << peers[k] << " g = " << g[k].transpose();
    std::printf("%-10s g_gt = (%.4f, %.4f, %.4f), %.2f deg from (-0.98, -0.05, -0.19)\n", peers[k], g[k].x(), g[k].y(),
                g[k].z(), angleDeg(g[k], expected));
  }
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      EXPECT_LT(angleDeg(g[a], g[b]), 1.0) << peers[a] << " vs " << peers[b];
      std::printf("%s vs %s: %.2f deg\n", peers[a], peers[b], angleDeg(g[a], g[b]));
    }
  }
}

}  // namespace
}  // namespace rgbdvio
