// Real recordings into the project's format: the accelerometer's gravity fit and the spline's
// smoothing on synthetic truths, the TUM pairing, and the converter on the real TUM RGB-D clip.
#include "shared_data.h"

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/estimator_run.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/tum_rgbd_dataset.h>
#include <rgbdvio/sim/gravity.h>
#include <rgbdvio/sim/recording_converter.h>
#include <rgbdvio/sim/se3_spline.h>

#include <opencv2/core.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

namespace rgbdvio::sim {
namespace {

using test::scratchDir;
using test::sharedAvailable;
using test::sharedPath;

// A camera turning about all three axes while it sways: the excitation that separates the
// accelerometer's mounting from gravity.
StampedPose swayingPose(double t) {
  StampedPose p;
  p.t_ns = secondsToNs(t);
  const Eigen::Vector3d phi(0.6 * std::sin(1.3 * t), 0.5 * std::sin(0.9 * t + 1.0), 0.7 * std::sin(0.7 * t + 2.0));
  p.T_w_b = Transform(expQuaternion(phi), Eigen::Vector3d(0.2 * std::sin(t), 0.1 * std::cos(1.7 * t), 0.05 * t));
  return p;
}

// The shared real clip converted with the tum_fr1 preset into the scratch folder `name`.
std::string convertedClip(const std::string& name) {
  const std::string out = scratchDir(name);
  RecordingConversionOptions o;
  o.camera = recordingCameraPreset("tum_fr1");
  convertTumRecording(sharedPath("data/tum-fr1-rpy-clip"), out, o);
  return out;
}

// Runs the estimator over the converted dataset `dir` with its calibration's options, `tune`d,
// and hands each frame's result to `on_result` until it returns false; the run's stats.
template <typename Tune, typename OnResult>
EstimatorStats runEstimator(const std::string& dir, Tune tune, OnResult on_result) {
  const std::unique_ptr<DatasetReader> reader = openDataset(dir, DatasetOpenOptions{});
  EstimatorOptions eo = EstimatorOptions::fromCalibration(*reader->calibration());
  tune(eo);
  Estimator est(reader->calibration()->camera, reader->calibration()->T_b_c, eo);
  SensorEvent ev;
  while (reader->next(&ev)) {
    if (ev.kind == SensorEvent::Kind::imu) {
      est.addImu(ev.imu);
    } else if (!on_result(est.addFrame(ev.frame))) {
      break;
    }
  }
  return est.stats();
}

TEST(AccelerometerGravity, RecoversGravityMountingAndBiasFromARotatingCamera) {
  Trajectory traj;
  for (double t = 0.0; t <= 20.0; t += 0.01) traj.push_back(swayingPose(t));
  const Se3Spline spline = Se3Spline::fit(traj);
  const Eigen::Vector3d g_t = Eigen::Vector3d(0.3, -9.2, 3.2).normalized() * 9.81;
  const Eigen::Quaterniond q_c_a = expQuaternion(Eigen::Vector3d(2.0, -0.4, 0.9));
  const Eigen::Vector3d bias(0.15, -0.08, 0.2);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<AccelerometerObservation> obs;
  for (double t = 0.5; t <= 19.5; t += 0.02) {
    const SplineState s = spline.evaluate(t);
    AccelerometerObservation o;
    o.q_t_c = s.T_w_b.rotation();
    o.accel_t = s.a_w;
    o.specific_force_a = q_c_a.conjugate() * (o.q_t_c.conjugate() * (s.a_w - g_t)) + bias +
                         Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    obs.push_back(o);
  }
  const AccelerometerGravityFit fit = fitAccelerometerGravity(obs);
  EXPECT_LT((fit.gravity_t - g_t).norm(), 0.02);
  EXPECT_LT(rotationAngle(fit.q_c_a, q_c_a), 0.2 * M_PI / 180.0);
  EXPECT_LT((fit.accel_bias - bias).norm(), 0.02);
  EXPECT_NEAR(fit.rms_residual_mps2, 0.05 * std::sqrt(3.0), 0.01);
  EXPECT_GT(fit.attitude_spread_deg, 30.0);
  EXPECT_THROW(fitAccelerometerGravity({obs.begin(), obs.begin() + 5}), InputError);
}

// Mocap samples of a motion with noise: a knot interval far shorter than the motion's time scale
// follows the noise, a far longer one cuts the motion.
Trajectory noisySamples(double freq_hz, double amplitude_m, double noise_m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_m);
  Trajectory traj;
  for (double t = 0.0; t <= 6.0; t += 0.01) {
    StampedPose p;
    p.t_ns = secondsToNs(t);
    const double w = 2.0 * M_PI * freq_hz;
    p.T_w_b = Transform(expQuaternion(Eigen::Vector3d(0.2 * std::sin(w * t), 0.0, 0.0)),
                        Eigen::Vector3d(amplitude_m * std::sin(w * t) + n(rng), n(rng), n(rng)));
    traj.push_back(p);
  }
  return traj;
}

TEST(KnotIntervalChoice, FollowsFastMotionAndSmoothsNoisySlowMotion) {
  const std::vector<double> candidates = {0.01, 0.02, 0.05, 0.1, 0.2};
  const KnotIntervalChoice fast = chooseKnotInterval(noisySamples(4.0, 0.05, 1e-4, 1), candidates);
  EXPECT_LE(fast.knot_interval_s, 0.02);
  const KnotIntervalChoice slow = chooseKnotInterval(noisySamples(0.2, 0.3, 3e-3, 2), candidates);
  EXPECT_GE(slow.knot_interval_s, 0.1);
  ASSERT_EQ(slow.candidates.size(), candidates.size());
  for (const auto& c : slow.candidates) EXPECT_GT(c.score, 0.0);
  EXPECT_THROW(chooseKnotInterval(noisySamples(1.0, 0.1, 1e-3, 3), {}), InputError);
}

TEST(TumPairing, PairsShortestDifferencesFirstAndUsesEachStampOnce) {
  // b[1] is 2 ns from a[1] and 3 ns from a[0]: a[1] gets it, a[0] falls back to b[0].
  const std::vector<int64_t> a = {100, 105, 200};
  const std::vector<int64_t> b = {92, 103, 300};
  const std::vector<std::ptrdiff_t> p = pairByNearestStamp(a, b, 10);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0], 0);
  EXPECT_EQ(p[1], 1);
  EXPECT_EQ(p[2], -1) << "nothing within the tolerance";
}

TEST(RecordingCamera, PresetsAndFolderNames) {
  const RecordingCamera fr1 = recordingCameraPreset("tum_fr1");
  EXPECT_DOUBLE_EQ(fr1.fx, 517.3);
  EXPECT_DOUBLE_EQ(fr1.distortion[4], 1.1633);
  EXPECT_EQ(presetForRecordingFolder("/data/rgbd_dataset_freiburg2_desk/"), "tum_fr2");
  EXPECT_EQ(presetForRecordingFolder("/data/tum-fr3-office"), "tum_fr3");
  EXPECT_EQ(presetForRecordingFolder("/data/my_recording"), "");
  EXPECT_EQ(presetForRecordingFolder("/data/freiburg1/fr12_walk"), "") << "the folder's own name, a whole number";
  try {
    recordingCameraPreset("kinect");
    FAIL() << "an unknown preset must throw";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tum_fr3"), std::string::npos) << e.what();
  }
  const std::string dir = scratchDir("recording_camera");
  test::writeFile(dir + "/cam.yaml",
                  "%YAML:1.0\nimage_width: 640\nimage_height: 480\nfx: 500.0\nfy: 501\n"
                  "cx: 320\ncy: 240\nk1: 0.1\ndepth_scale: 1000\nrolling_shutter_tr: 0.02\n");
  const RecordingCamera c = loadRecordingCamera(dir + "/cam.yaml");
  EXPECT_DOUBLE_EQ(c.fy, 501.0);
  EXPECT_DOUBLE_EQ(c.distortion[0], 0.1);
  EXPECT_DOUBLE_EQ(c.depth_scale, 1000.0);
  EXPECT_DOUBLE_EQ(c.rolling_shutter_tr_s, 0.02);
  test::writeFile(dir + "/bad.yaml", "%YAML:1.0\nimage_width: 640\nimage_height: 480\nfx: 500.0\n");
  EXPECT_THROW(loadRecordingCamera(dir + "/bad.yaml"), ConfigError);
}

TEST(RecordingConverter, ConvertsTheRealTumClipIntoADatasetTheReadersOpen) {
  const std::string clip = "data/tum-fr1-rpy-clip";
  if (!sharedAvailable(clip)) GTEST_SKIP() << "the real TUM RGB-D clip is not beside the project";
  const std::string out = scratchDir("recording_converter_tum");
  RecordingConversionOptions o;
  o.camera = recordingCameraPreset("tum_fr1");
  const RecordingConversionReport r = convertTumRecording(sharedPath(clip), out, o);

  EXPECT_EQ(r.colour_frames_listed, 150u);
  EXPECT_EQ(r.frames_written + r.frames_outside_ground_truth, 150u);
  EXPECT_GE(r.frames_written, 145u) << "the mocap covers the clip with a second to spare";
  // The clip's README: about 4 % of the colour frames have no depth within 20 ms.
  EXPECT_LE(r.frames_without_depth, 15u);
  // Gravity from the Kinect's accelerometer: its norm is the Earth's to its scale error, and
  // the capture's z axis points up, as the benchmark's mocap is set up.
  ASSERT_TRUE(r.gravity_from_accelerometer);
  EXPECT_NEAR(r.gravity_fit.gravity_t.norm(), 9.81, 0.5);
  // The Kinect's accelerometer is coarse: 0.2-0.8 m/s² of noise per axis about a 50-sample
  // moving average on this clip, so the residual's floor is about 1 m/s².
  EXPECT_LT(r.gravity_fit.rms_residual_mps2, 2.5);
  EXPECT_GT(r.gravity_fit.attitude_spread_deg, 20.0) << "rpy: the turns that make the mounting observable";
  EXPECT_LT(std::acos(std::clamp(-r.gravity_dir_mocap.z(), -1.0, 1.0)) * 180.0 / M_PI, 20.0);
  // The spline's smoothing follows the hand: residual at the capture's millimetre level.
  EXPECT_LT(r.spline_fit.rms_position_error_m, 3e-3);
  EXPECT_EQ(r.knots.candidates.size(), o.knot_intervals_s.size());
  // Colour stamps at 30 Hz with a jitter of a few milliseconds (they alternate 32, 32, 36 ms).
  EXPECT_NEAR(r.colour_frame_period_s, 1.0 / 30.0, 5e-4);
  EXPECT_GT(r.colour_stamp_jitter_rms_s, 5e-4);
  EXPECT_LT(r.colour_stamp_jitter_rms_s, 4e-3);

  DatasetOpenOptions open;
  const std::unique_ptr<DatasetReader> reader = openDataset(out, open);
  ASSERT_NE(reader->calibration(), nullptr);
  const SensorCalibration& cal = *reader->calibration();
  EXPECT_FALSE(cal.camera.hasDistortion()) << "the images are undistorted";
  EXPECT_NEAR(cal.camera.fx(), r.undistorted_camera.fx(), 1e-6);
  EXPECT_DOUBLE_EQ(cal.depth.depth_scale, 5000.0);
  EXPECT_TRUE(cal.T_b_c.isApprox(Transform::identity()));
  EXPECT_DOUBLE_EQ(cal.rolling_shutter_tr_s, o.camera.rolling_shutter_tr_s);
  EXPECT_GT(cal.rolling_shutter_tr_s, 0.0) << "the Kinect's colour camera has a rolling shutter";
  size_t frames = 0;
  size_t with_depth = 0;
  size_t imu = 0;
  int64_t last_imu = 0;
  SensorEvent ev;
  while (reader->next(&ev)) {
    if (ev.kind == SensorEvent::Kind::imu) {
      EXPECT_TRUE(ev.imu.gyro.allFinite());
      last_imu = ev.imu.t_ns;
      ++imu;
      continue;
    }
    ++frames;
    EXPECT_EQ(ev.frame.image.type(), CV_8UC3);
    if (ev.frame.hasDepth()) {
      ++with_depth;
      cv::Mat valid = ev.frame.depth > 0.0f;
      EXPECT_GT(cv::countNonZero(valid), 640 * 480 / 3) << "the Kinect reads most of an office";
      double lo = 0.0;
      double hi = 0.0;
      cv::minMaxLoc(ev.frame.depth, &lo, &hi, nullptr, nullptr, valid);
      EXPECT_GE(lo, o.camera.min_depth_m - 1e-6);
      EXPECT_LE(hi, o.camera.max_depth_m + 1e-6);
    }
    EXPECT_GE(last_imu, ev.frame.t_ns - secondsToNs(0.01)) << "IMU up to each frame";
  }
  EXPECT_EQ(frames, r.frames_written);
  EXPECT_EQ(with_depth, r.frames_written - r.frames_without_depth);
  EXPECT_EQ(imu, r.imu_samples);
  EXPECT_NEAR(static_cast<double>(imu) / 200.0, 1.0 + 150.0 / 30.0, 0.3);
  const std::optional<Trajectory> gt = reader->groundTruth();
  ASSERT_TRUE(gt.has_value());
  EXPECT_GT(gt->size(), 500u) << "the capture's own 100 Hz samples";
}

// The estimator's first pose on real images: the real camera's short first windows fit a
// gravity far off (fr1_rpy: 13-15 deg on every IMU noise draw, the alignment's own 1-sigma
// 8 deg; on this clip's conversion 6 deg), and the alignment must wait for a window that observes it
// (init_max_gravity_tilt_std_deg). Tilt: the angle between the estimated and the true gravity
// in the body frame, which no yaw or origin of the world changes.
TEST(RecordingConverter, TheEstimatorWaitsForAGravityTheRealClipObserves) {
  const std::string clip = "data/tum-fr1-rpy-clip";
  if (!sharedAvailable(clip)) GTEST_SKIP() << "the real TUM RGB-D clip is not beside the project";
  const std::string out = convertedClip("recording_converter_tum_first_pose");
  struct FirstPose {
    double t_s = -1.0;
    double tilt_deg = 180.0;
  };
  const std::optional<Trajectory> gt = openDataset(out, DatasetOpenOptions{})->groundTruth();
  ASSERT_TRUE(gt.has_value());
  const auto firstPose = [&](double max_tilt_std_deg) {
    FirstPose first;
    int64_t t0 = -1;
    runEstimator(
        out, [&](EstimatorOptions& eo) { eo.init_max_gravity_tilt_std_deg = max_tilt_std_deg; },
        [&](const EstimatorResult& r) {
          if (t0 < 0) t0 = r.t_ns;
          if (!r.has_pose) return true;
          const auto closer = [&](const StampedPose& a, const StampedPose& b) {
            return std::abs(a.t_ns - r.t_ns) < std::abs(b.t_ns - r.t_ns);
          };
          const auto nearest = std::min_element(gt->begin(), gt->end(), closer);
          const Eigen::Vector3d up_est = r.state.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
          const Eigen::Vector3d up_true = nearest->T_w_b.rotation().conjugate() * Eigen::Vector3d::UnitZ();
          first.t_s = 1e-9 * static_cast<double>(r.t_ns - t0);
          first.tilt_deg = std::atan2(up_est.cross(up_true).norm(), up_est.dot(up_true)) * 180.0 / M_PI;
          return false;
        });
    return first;
  };
  const FirstPose checked = firstPose(EstimatorOptions{}.init_max_gravity_tilt_std_deg);
  const FirstPose unchecked = firstPose(1e9);
  ASSERT_GE(checked.t_s, 0.0) << "never initialized";
  ASSERT_GE(unchecked.t_s, 0.0) << "never initialized without the check";
  RecordProperty("unchecked_first_pose",
                 std::to_string(unchecked.t_s) + " s, tilt " + std::to_string(unchecked.tilt_deg));
  RecordProperty("checked_first_pose", std::to_string(checked.t_s) + " s, tilt " + std::to_string(checked.tilt_deg));
  EXPECT_GT(unchecked.tilt_deg, 4.0) << "the clip's first window must be one that gets gravity wrong";
  EXPECT_LT(checked.tilt_deg, 0.5 * unchecked.tilt_deg)
      << "first pose at " << checked.t_s << " s, tilt " << checked.tilt_deg << " deg; without the check at "
      << unchecked.t_s << " s, tilt " << unchecked.tilt_deg << " deg";
  EXPECT_LT(checked.t_s, 2.0) << "initialization within 2 s (90 % of fr1_rpy's frames posed)";
}

// no_depth on the real clip: the camera turns far more than it moves, so the window's parallax
// triangulates few landmarks. Without assumed depths their λ shrink together while the velocity
// runs away (measured 0.122 m over the clip's 0.33 m path); with them 0.052 m.
TEST(RecordingConverter, NoDepthHoldsOnTheRealClipWithAssumedDepths) {
  const std::string clip = "data/tum-fr1-rpy-clip";
  if (!sharedAvailable(clip)) GTEST_SKIP() << "the real TUM RGB-D clip is not beside the project";
  const std::string out = convertedClip("recording_converter_tum_no_depth");
  const std::optional<Trajectory> gt = openDataset(out, DatasetOpenOptions{})->groundTruth();
  ASSERT_TRUE(gt.has_value());
  const auto ateWith = [&](double assumed_depth_m) {
    Trajectory trajectory;
    runEstimator(
        out,
        [&](EstimatorOptions& eo) {
          eo.mode = EstimatorMode::no_depth;
          eo.assumed_depth_m = assumed_depth_m;
        },
        [&](const EstimatorResult& r) {
          appendPose(&trajectory, r);
          return true;
        });
    EXPECT_GT(trajectory.size(), 100u) << "assumed_depth_m " << assumed_depth_m;
    return evaluateTrajectory(*gt, trajectory).ate.position_m.rmse;
  };
  const double assumed = ateWith(EstimatorOptions{}.assumed_depth_m);
  const double waiting = ateWith(0.0);
  RecordProperty("ate_assumed_m", std::to_string(assumed));
  RecordProperty("ate_waiting_m", std::to_string(waiting));
  EXPECT_LT(assumed, 0.12);
  EXPECT_LT(assumed, 0.6 * waiting) << "with assumed depths " << assumed << " m, without " << waiting << " m";
}

// The accelerometer bias while the window is young: a window that turns more than it moves
// lets the bias trade with its tilt, and on the real clip a loose prior lets it wander far
// beyond the synthesized IMU's (about 0.1 m/s²). Measured: at most 0.31 m/s² with the default prior,
// 1.64 m/s² with σ = 0.5 m/s².
TEST(RecordingConverter, TheAccelerometerBiasStaysNearItsOffsetOnTheRealClip) {
  const std::string clip = "data/tum-fr1-rpy-clip";
  if (!sharedAvailable(clip)) GTEST_SKIP() << "the real TUM RGB-D clip is not beside the project";
  const std::string out = convertedClip("recording_converter_tum_accel_bias");
  const auto largestBias = [&](double prior_sigma) {
    double largest = 0.0;
    int poses = 0;
    const EstimatorStats stats = runEstimator(
        out, [&](EstimatorOptions& eo) { eo.accel_bias_prior_sigma = prior_sigma; },
        [&](const EstimatorResult& r) {
          if (r.has_pose) {
            ++poses;
            largest = std::max(largest, r.state.accel_bias.norm());
          }
          return true;
        });
    EXPECT_GT(poses, 100) << "accel_bias_prior_sigma " << prior_sigma;
    EXPECT_EQ(stats.resets, 0) << "accel_bias_prior_sigma " << prior_sigma;
    return largest;
  };
  const double held = largestBias(EstimatorOptions{}.accel_bias_prior_sigma);
  const double loose = largestBias(0.5);
  RecordProperty("largest_accel_bias_default", std::to_string(held));
  RecordProperty("largest_accel_bias_loose", std::to_string(loose));
  EXPECT_LT(held, 0.5);
  EXPECT_LT(held, 0.4 * loose) << "default prior " << held << " m/s², σ = 0.5 m/s²: " << loose << " m/s²";
}

TEST(RecordingConverter, NamesWhatIsMissing) {
  const std::string dir = scratchDir("recording_converter_missing");
  test::writeFile(dir + "/rgb.txt", "# none\n");
  test::writeFile(dir + "/depth.txt", "# none\n");
  RecordingConversionOptions o;
  o.camera = recordingCameraPreset("tum_fr3");
  try {
    convertTumRecording(dir, dir + "/out", o);
    FAIL() << "no ground truth must throw";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("groundtruth.txt"), std::string::npos) << e.what();
  }
  RecordingConversionOptions bad;
  EXPECT_THROW(convertTumRecording(dir, dir + "/out", bad), ConfigError) << "no camera given";
}

}  // namespace
}  // namespace rgbdvio::sim
