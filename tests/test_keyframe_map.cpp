// Map reuse: the binary descriptors that recognise a place (invariant to the camera's roll
// when the patch angle follows it) and the keyframe map that matches a returning keyframe to
// stored landmarks, refusing a wrong place, a stale estimate and the window's own tracks.
#include "test_frontend_scene.h"

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/keyframe_map.h>
#include <rgbdvio/frontend/binary_descriptor.h>
#include <rgbdvio/geometry/so3.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace rgbdvio;

namespace {

int medianOf(std::vector<int> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Hamming distances between the descriptors at `p` in `a` and at `q` in `b`, pairwise.
std::vector<int> pairedDistances(const cv::Mat& a, const std::vector<Eigen::Vector2d>& p, double angle_a,
                                 const cv::Mat& b, const std::vector<Eigen::Vector2d>& q, double angle_b) {
  const std::vector<DescribedPixel> da = describePixels(a, p, angle_a);
  const std::vector<DescribedPixel> db = describePixels(b, q, angle_b);
  std::vector<int> d;
  for (const DescribedPixel& x : da) {
    for (const DescribedPixel& y : db) {
      if (x.index == y.index) d.push_back(hammingDistance(x.descriptor, y.descriptor));
    }
  }
  return d;
}

}  // namespace

TEST(BinaryDescriptor, RecognisesAPointUnderRollWhenThePatchAngleFollowsIt) {
  const cv::Mat image = test::makeNoiseTexture(640, 480, 5);
  // The image turned by 25° about its centre (counter-clockwise on screen, cv's convention):
  // a direction at angle a (atan2 in y-down pixels) is at a − 25° after the turn.
  const double turn_deg = 25.0;
  const cv::Point2f centre(320.f, 240.f);
  const cv::Mat A = cv::getRotationMatrix2D(centre, turn_deg, 1.0);
  cv::Mat turned;
  cv::warpAffine(image, turned, A, image.size(), cv::INTER_LINEAR);
  std::vector<Eigen::Vector2d> p, q, shuffled;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-120.0, 120.0);
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector2d x(320.0 + u(rng), 240.0 + u(rng));
    p.push_back(x);
    q.emplace_back(A.at<double>(0, 0) * x.x() + A.at<double>(0, 1) * x.y() + A.at<double>(0, 2),
                   A.at<double>(1, 0) * x.x() + A.at<double>(1, 1) * x.y() + A.at<double>(1, 2));
  }
  shuffled = q;
  std::rotate(shuffled.begin(), shuffled.begin() + 1, shuffled.end());

  const int same_place = medianOf(pairedDistances(image, p, 90.0, turned, q, 90.0 - turn_deg));
  const int upright = medianOf(pairedDistances(image, p, 90.0, turned, q, 90.0));
  const int other_place = medianOf(pairedDistances(image, p, 90.0, turned, shuffled, 90.0 - turn_deg));
  std::printf("median Hamming distance: same point %d, same point with the patch not turned %d, other points %d\n",
              same_place, upright, other_place);
  EXPECT_LT(same_place, 40);
  EXPECT_GT(upright, same_place + 30);
  EXPECT_GT(other_place, 90);
  // Pixels within ORB's patch of the border are not described.
  EXPECT_TRUE(describePixels(image, {Eigen::Vector2d(3.0, 3.0)}, 0.0).empty());
  EXPECT_THROW(describePixels(cv::Mat(), p, 0.0), InputError);
}

namespace {

const PinholeCamera kCamera(640, 480, 460.0, 460.0, 320.0, 240.0);

BinaryDescriptor randomDescriptor(std::mt19937_64& rng) {
  return {rng(), rng(), rng(), rng()};
}

// Flips `bits` random bits: the same point seen again, slightly differently.
BinaryDescriptor perturbed(BinaryDescriptor d, int bits, std::mt19937_64& rng) {
  for (int k = 0; k < bits; ++k) {
    const uint64_t bit = rng() % 256;
    d[bit / 64] ^= uint64_t{1} << (bit % 64);
  }
  return d;
}

// A camera 2 m before a wall of 80 described points, stored at t = 0, and the features a
// return visit at `T_w_c_true` sees of them (exact projections, a few bits changed).
struct MapScene {
  std::mt19937_64 rng{17};
  Transform T_w_c_first{expQuaternion({0.02, -0.03, 0.01}), Eigen::Vector3d(0.1, 0.0, 0.0)};
  StoredKeyframe stored;
  MapScene() {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    stored.t_ns = 0;
    stored.T_w_c = T_w_c_first;
    for (uint64_t k = 0; k < 80; ++k) {
      MapPoint p;
      p.p_w = T_w_c_first * Eigen::Vector3d(1.2 * u(rng), 0.9 * u(rng), 2.0 + 0.3 * u(rng));
      p.descriptor = randomDescriptor(rng);
      p.track_id = 1000 + k;
      stored.points.push_back(p);
    }
  }
  std::vector<MapQueryFeature> seenFrom(const Transform& T_w_c_true) {
    std::vector<MapQueryFeature> f;
    uint64_t id = 5000;
    for (const MapPoint& p : stored.points) {
      const Eigen::Vector3d P_c = T_w_c_true.inverse() * p.p_w;
      MapQueryFeature q;
      q.track_id = id++;
      q.xy = P_c.head<2>() / P_c.z();
      q.uv = kCamera.project(P_c);
      q.descriptor = perturbed(p.descriptor, 12, rng);
      if (q.uv.x() >= 0 && q.uv.y() >= 0 && q.uv.x() < 640 && q.uv.y() < 480) f.push_back(q);
    }
    return f;
  }
};

constexpr int64_t kLater = 20'000'000'000;  // 20 s

}  // namespace

TEST(KeyframeMap, RecognisesAReturnAndRecoversTheTruePoseFromADriftedEstimate) {
  MapScene scene;
  KeyframeMap map(kCamera);
  ASSERT_TRUE(map.add(scene.stored));
  const Transform T_w_c_true(expQuaternion({0.03, 0.05, -0.02}), Eigen::Vector3d(0.25, 0.05, -0.1));
  const std::vector<MapQueryFeature> features = scene.seenFrom(T_w_c_true);
  ASSERT_GE(features.size(), 60u);
  // The estimate has drifted by 3 cm and 1° since the first visit (about 15 px at 2 m, within
  // search_radius_px).
  const Transform T_w_c_est(T_w_c_true.rotation() * expQuaternion({0.0, 0.0175, 0.0}),
                            T_w_c_true.translation() + Eigen::Vector3d(0.025, -0.015, 0.01));
  const MapQueryResult r = map.query(T_w_c_est, kLater, features, {});
  EXPECT_EQ(r.candidates, 1);
  EXPECT_GE(r.descriptor_matches, static_cast<int>(features.size()) - 2);
  EXPECT_GE(r.inliers.size(), features.size() - 2);
  for (const MapMatch& m : r.inliers) {
    const Eigen::Vector3d P_c = T_w_c_true.inverse() * m.p_w;
    EXPECT_LT((P_c.head<2>() / P_c.z() - features[m.feature].xy).norm(), 1e-9) << "a wrong match";
  }
  EXPECT_LT((r.T_w_c_verified.translation() - T_w_c_true.translation()).norm(), 1e-4);
  EXPECT_LT(rotationAngle(r.T_w_c_verified.rotation(), T_w_c_true.rotation()), 1e-4);
}

TEST(KeyframeMap, ScalesItsPoseThresholdWithTheTrackNoise) {
  // A real camera's tracks scatter by a few pixels (2–4 px on a Kinect): the same return
  // visit with 6 px of per-axis noise on every feature. At σ_τ = 1 px (3 px threshold) about
  // nine in ten matches fall outside the RANSAC's threshold and the place is not recognised;
  // told the window's σ_τ of 6 px (18 px threshold) the map recognises it and finds the pose.
  MapScene scene;
  KeyframeMap map(kCamera);
  ASSERT_TRUE(map.add(scene.stored));
  const Transform T_w_c_true(expQuaternion({0.03, 0.05, -0.02}), Eigen::Vector3d(0.25, 0.05, -0.1));
  std::vector<MapQueryFeature> features = scene.seenFrom(T_w_c_true);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise_px(0.0, 6.0);
  for (MapQueryFeature& f : features) {
    const Eigen::Vector2d d(noise_px(rng), noise_px(rng));
    f.uv += d;
    f.xy += d / kCamera.focalLength();
  }
  const MapQueryResult at_floor = map.query(T_w_c_true, kLater, features, {}, 1.0);
  const MapQueryResult at_measured = map.query(T_w_c_true, kLater, features, {}, 6.0);
  std::printf("inliers at sigma 1 px: %zu, at sigma 6 px: %zu of %zu features\n", at_floor.inliers.size(),
              at_measured.inliers.size(), features.size());
  EXPECT_TRUE(at_floor.inliers.empty());
  EXPECT_GE(at_measured.inliers.size(), features.size() * 9 / 10);
  EXPECT_LT((at_measured.T_w_c_verified.translation() - T_w_c_true.translation()).norm(), 0.05);
  EXPECT_THROW(map.query(T_w_c_true, kLater, features, {}, 0.0), ConfigError);
}

TEST(KeyframeMap, RefusesAWrongPlaceARecentKeyframeTheWindowsOwnTracksAndAFarEstimate) {
  MapScene scene;
  KeyframeMap map(kCamera);
  ASSERT_TRUE(map.add(scene.stored));
  const Transform T_w_c_true = scene.T_w_c_first;
  const std::vector<MapQueryFeature> features = scene.seenFrom(T_w_c_true);

  // Another place that happens to project alike: descriptors unrelated to the stored ones.
  std::vector<MapQueryFeature> elsewhere = features;
  for (MapQueryFeature& f : elsewhere) f.descriptor = randomDescriptor(scene.rng);
  EXPECT_TRUE(map.query(T_w_c_true, kLater, elsewhere, {}).inliers.empty());

  // Stored under min_age_s (5 s) ago: the window's own recent past.
  const MapQueryResult recent = map.query(T_w_c_true, 3'000'000'000, features, {});
  EXPECT_EQ(recent.candidates, 0);
  EXPECT_TRUE(recent.inliers.empty());

  // Points made by tracks still in the window are not matched.
  std::unordered_set<uint64_t> live;
  for (const MapPoint& p : scene.stored.points) live.insert(p.track_id);
  EXPECT_TRUE(map.query(T_w_c_true, kLater, features, live).inliers.empty());

  // An estimate 3 m away is not near the stored keyframe; one 0.5 m off the pose the matches
  // agree on is more likely a wrong place than drift (max_correction_m 0.3).
  const Transform far(T_w_c_true.rotation(), T_w_c_true.translation() + Eigen::Vector3d(3.0, 0.0, 0.0));
  EXPECT_EQ(map.query(far, kLater, features, {}).candidates, 0);
  KeyframeMapOptions wide;
  wide.search_radius_px = 400.0;
  KeyframeMap wide_map(kCamera, wide);
  ASSERT_TRUE(wide_map.add(scene.stored));
  const Transform off(T_w_c_true.rotation(), T_w_c_true.translation() + Eigen::Vector3d(0.5, 0.0, 0.0));
  const MapQueryResult r_off = wide_map.query(off, kLater, features, {});
  EXPECT_GE(r_off.descriptor_matches, 60);
  EXPECT_TRUE(r_off.inliers.empty());
}

TEST(KeyframeMap, KeepsTheFirstVisitOfAPlaceAndStaysBounded) {
  MapScene scene;
  KeyframeMapOptions o;
  o.max_keyframes = 3;
  KeyframeMap map(kCamera, o);
  ASSERT_TRUE(map.add(scene.stored));
  StoredKeyframe again = scene.stored;
  again.t_ns = kLater;
  again.T_w_c.translation() += Eigen::Vector3d(0.05, 0.0, 0.0);
  EXPECT_FALSE(map.add(again)) << "5 cm from a stored keyframe: the first visit stays the reference";
  for (int k = 1; k <= 5; ++k) {
    StoredKeyframe next = scene.stored;
    next.T_w_c.translation() += Eigen::Vector3d(0.5 * k, 0.0, 0.0);
    EXPECT_TRUE(map.add(next));
  }
  EXPECT_EQ(map.size(), 3u);
  EXPECT_EQ(map.numPoints(), 3u * scene.stored.points.size());
  EXPECT_FALSE(map.add(StoredKeyframe{})) << "a keyframe without points is not stored";

  KeyframeMapOptions bad;
  bad.min_inliers = 3;
  EXPECT_THROW(KeyframeMap(kCamera, bad), ConfigError);
  bad = KeyframeMapOptions{};
  bad.ratio = 1.5;
  EXPECT_THROW(bad.validate(), ConfigError);
}
