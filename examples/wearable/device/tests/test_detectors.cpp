// The replay and simulated detectors the device loop and the trial use.
#include <wroma/replay_detector.h>
#include <wroma/simulated_detector.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace wroma {
namespace {

using rgbdvio::PinholeCamera;
using rgbdvio::Transform;

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(ReplayDetector, ReturnsTheRowsOfTheNearestStampWithinTolerance) {
  const std::string path = writeTemp("wroma_replay.csv",
                                     "t_ns,class_id,label,score,x,y,w,h\n"
                                     "# a comment\n"
                                     "1000000000,45,bowl,0.6,10,20,30,40\n"
                                     "1000000000,41,cup,0.9,100,100,20,20\n"
                                     "1100000000,45,bowl,0.8,12,22,30,40\n");
  ReplayDetector r(path, 5'000'000);
  EXPECT_EQ(r.stampCount(), 2u);
  auto d = r.detect(cv::Mat(), 1'003'000'000);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].label, "cup");  // best first
  EXPECT_FLOAT_EQ(d[1].box.height, 40.0f);
  EXPECT_TRUE(r.detect(cv::Mat(), 1'050'000'000).empty());  // between stamps, too far from both
  d = r.detect(cv::Mat(), 1'096'000'000);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_FLOAT_EQ(d[0].box.x, 12.0f);
  // Round trip through the writer.
  std::ostringstream os;
  writeDetectionsCsvHeader(os);
  writeDetectionsCsv(os, 7, d);
  ReplayDetector again(writeTemp("wroma_replay2.csv", os.str()), 0);
  ASSERT_EQ(again.detect(cv::Mat(), 7).size(), 1u);
  EXPECT_FLOAT_EQ(again.detect(cv::Mat(), 7)[0].score, 0.8f);
}

TEST(ReplayDetector, MalformedRowsNameFileAndLine) {
  const std::string path = writeTemp("wroma_replay_bad.csv", "1,45,bowl,0.5,1,2,3,4\n2,45,bowl,0.5,1,2,-3,4\n");
  try {
    ReplayDetector r(path);
    FAIL() << "no exception";
  } catch (const rgbdvio::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("wroma_replay_bad.csv:2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReplayDetector(writeTemp("wroma_replay_bad2.csv", "x,45,bowl,0.5,1,2,3,4\n")), rgbdvio::DataError);
  EXPECT_THROW(ReplayDetector(writeTemp("wroma_replay_bad3.csv", "1,45,bowl,0.5,1,2,3\n")), rgbdvio::DataError);
  EXPECT_THROW(ReplayDetector("/nonexistent/replay.csv"), rgbdvio::DataError);
}

SimulatedDetectorOptions perfect() {
  SimulatedDetectorOptions o;
  o.target.p_w = Eigen::Vector3d(0.0, 0.0, 2.0);
  o.target.size_m = Eigen::Vector3d(0.2, 0.2, 0.2);
  o.hit_probability = 1.0;
  o.far_hit_probability = 1.0;
  o.box_noise_px = 0.0;
  o.box_noise_fraction = 0.0;
  o.false_positive_rate = 0.0;
  return o;
}

TEST(SimulatedDetector, ProjectsTheTargetBoxThroughTheGroundTruthPose) {
  const PinholeCamera cam(640, 480, 500, 500, 320, 240);
  // Camera 1 m behind the world origin (z forward): the cube's centre is 3 m ahead.
  const Transform T_w_b(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.0, 0.0, -1.0));
  rgbdvio::Trajectory gt = {{0, T_w_b, {}}, {1'000'000'000, T_w_b, {}}};
  SimulatedDetector det(cam, Transform::identity(), perfect(), SimulatedDetector::fromTrajectory(gt));
  const auto d = det.detect(cv::Mat(), 500'000'000);
  ASSERT_EQ(d.size(), 1u);
  // The near face (z = 2.9 m) bounds the box: half-width 0.1 m → 500·0.1/2.9 px.
  const float half = static_cast<float>(500.0 * 0.1 / 2.9);
  EXPECT_NEAR(d[0].box.x, 320.0f - half, 1e-3);
  EXPECT_NEAR(d[0].box.width, 2 * half, 1e-3);
  EXPECT_EQ(d[0].label, "bowl");
  EXPECT_TRUE(det.detect(cv::Mat(), 2'000'000'000).empty());  // outside the trajectory
  // Looking away: nothing.
  const Transform away(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())), Eigen::Vector3d::Zero());
  EXPECT_TRUE(det.detectFrom(away).empty());
  // Half out of the image on the right: below the visible fraction.
  const Transform side(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1.3, 0.0, 0.0));  // centre at u = 662
  double frac = 0.0;
  ASSERT_TRUE(det.projectTarget(side, &frac).has_value());
  EXPECT_LT(frac, 0.5);
  EXPECT_TRUE(det.detectFrom(side).empty());
}

TEST(SimulatedDetector, MissesFalsePositivesAndNoiseAreSeededAndAtTheirRates) {
  const PinholeCamera cam(640, 480, 500, 500, 320, 240);
  SimulatedDetectorOptions o = perfect();
  o.hit_probability = 0.7;
  o.false_positive_rate = 0.1;
  o.box_noise_px = 3.0;
  o.box_noise_fraction = 0.05;
  o.seed = 5;
  SimulatedDetector a(cam, Transform::identity(), o);
  SimulatedDetector b(cam, Transform::identity(), o);
  int hits = 0, fps = 0, n = 4000;
  double sum_du = 0.0, sum_du2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const auto da = a.detectFrom(Transform::identity());
    const auto db = b.detectFrom(Transform::identity());
    ASSERT_EQ(da.size(), db.size());
    for (size_t k = 0; k < da.size(); ++k) EXPECT_EQ(da[k].box, db[k].box);
    for (const auto& d : da) {
      const bool real = std::abs(d.box.x + 0.5f * d.box.width - 320.0f) < 30.0f &&
                        std::abs(d.box.width - 2 * 500 * 0.1 / 1.9) < 30.0f && d.score > 0.7f;
      if (real) {
        ++hits;
        const double du = d.box.x + 0.5 * d.box.width - 320.0;
        sum_du += du;
        sum_du2 += du * du;
      } else {
        ++fps;
      }
    }
  }
  // Binomial: σ(hits/n) = sqrt(0.7·0.3/4000) = 0.007; 4σ bounds. Same for 0.1 (σ = 0.0047).
  EXPECT_NEAR(hits / double(n), 0.7, 0.03);
  EXPECT_NEAR(fps / double(n), 0.1, 0.02);
  // Centre noise σ = 3 px + 5% of the 52.6 px box = 5.6 px.
  const double sd = std::sqrt(sum_du2 / hits - (sum_du / hits) * (sum_du / hits));
  // ~2800 samples: the sample σ is within 2% (1/sqrt(2n)); 0.4 px is > 5 of those.
  EXPECT_NEAR(sd, 3.0 + 0.05 * (2 * 500 * 0.1 / 1.9), 0.4);
  // Halfway between the reliable (3 m) and the maximum range (8 m): halfway from 0.7 to 1.0.
  EXPECT_NEAR(a.hitProbability(5.5), 0.7 + 0.5 * (1.0 - 0.7), 1e-12);
  EXPECT_EQ(a.hitProbability(8.5), 0.0);
  o.max_range_m = 1.0;
  EXPECT_THROW(SimulatedDetector(cam, Transform::identity(), o), rgbdvio::ConfigError);
}

}  // namespace
}  // namespace wroma
