// The estimator end to end on a simulated sequence with known truth: it initializes, tracks
// with bounded error, degrades without depth and without vision and recovers, and survives
// corrupt input. One 14 s sequence is rendered once and shared by every test.
#include "shared_data.h"

#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/eval/oracle_tracks.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/sim/simulate.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

using namespace rgbdvio;

namespace {

constexpr double kDuration = 14.0;

// A dataset is rendered once per test session and shared: ctest runs each TEST as its own
// process, several at a time, all children of one ctest process. The first to take the lock
// renders into a folder named after that parent; the others wait, then reuse it. Folders of
// finished sessions are removed. `stem` names the sequence (its folders and its lock).
std::string renderShared(const std::string& stem, const std::string& builtin, double duration_s) {
  const std::filesystem::path root(RGBDVIO_TEST_TMP_DIR);
  std::filesystem::create_directories(root);
  const int lock_fd = ::open((root / (stem + ".lock")).c_str(), O_CREAT | O_RDWR, 0644);
  if (lock_fd >= 0) ::flock(lock_fd, LOCK_EX);
  const std::string session = std::to_string(::getppid());
  const std::string prefix = stem + "_";
  const std::filesystem::path d = root / (prefix + session);
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || entry.path() == d || entry.path().extension() == ".lock") continue;
    const pid_t owner = static_cast<pid_t>(std::atoll(name.c_str() + prefix.size()));
    if (owner > 0 && ::kill(owner, 0) != 0) std::filesystem::remove_all(entry.path());
  }
  if (!std::filesystem::exists(d / "COMPLETE")) {
    std::filesystem::remove_all(d);
    sim::SimConfig cfg;
    cfg.seed = 11;
    cfg.builtin = builtin;
    cfg.sequence.duration_s = duration_s;
    cfg.sequence.show_progress = false;
    sim::simulateSequence(cfg, d.string());
    std::ofstream(d / "COMPLETE") << "ok\n";
  }
  if (lock_fd >= 0) {
    ::flock(lock_fd, LOCK_UN);
    ::close(lock_fd);
  }
  return d.string();
}

// The walk most tests share.
const std::string& sequenceDir() {
  static const std::string dir = renderShared("estimator_sequence", "handheld_loop", kDuration);
  return dir;
}

// Back and forth along a wall, every view revisited (map reuse).
const std::string& revisitingSequenceDir() {
  static const std::string dir = renderShared("estimator_revisits", "back_and_forth", 30.0);
  return dir;
}

struct EstimatorRun {
  Trajectory trajectory;
  std::map<EstimatorStatus, int> status_count;
  std::vector<std::pair<int64_t, EstimatorStatus>> statuses;
  std::vector<std::string> messages;
  std::vector<int64_t> message_t_ns;  ///< frame time of each message
  std::vector<double> td_s;           ///< the time offset in force at each frame
  Transform T_b_c;                    ///< the extrinsic in force at the last frame
  double depth_scale = 1.0;           ///< the depth scale in force at the last frame
  EstimatorStats stats;
  int64_t first_t_ns = 0;
};

// The calibration's extrinsic with R_b_c turned by `deg` about (1,1,1)/√3, as the fault
// injector's extrinsic_deg turns it.
Transform turnedExtrinsic(const Transform& T_b_c, double deg) {
  const Eigen::AngleAxisd err(deg * M_PI / 180.0, Eigen::Vector3d::Ones().normalized());
  return Transform(T_b_c.rotation() * Eigen::Quaterniond(err), T_b_c.translation());
}

// The shared sequences' calibration is exact: tests of something other than online calibration
// (on by default, for real rigs) hold it, so that they measure what they are about.
void holdCalibration(EstimatorOptions* o) {
  o->estimate_td = false;
  o->estimate_extrinsic_rotation = false;
}

// Runs the estimator over the shared sequence; `edit` may change (or drop) each event,
// `configure` the options, `setup` the estimator; the estimator believes an extrinsic
// `extrinsic_error_deg` off.
template <typename Edit, typename Configure>
EstimatorRun runSequence(EstimatorMode mode, Edit&& edit, Configure&& configure,
                         const std::string& dir = sequenceDir(), double extrinsic_error_deg = 0.0,
                         const std::function<void(Estimator&)>& setup = {}) {
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  const SensorCalibration& cal = *reader->calibration();
  EstimatorOptions options;
  options.mode = mode;
  options.imu_noise = cal.imu_noise;
  configure(&options);
  Estimator estimator(cal.camera, turnedExtrinsic(cal.T_b_c, extrinsic_error_deg), options);
  if (setup) setup(estimator);
  EstimatorRun run;
  SensorEvent ev;
  bool first = true;
  while (reader->next(&ev)) {
    if (!edit(&ev)) continue;
    if (ev.kind == SensorEvent::Kind::imu) {
      estimator.addImu(ev.imu);
      continue;
    }
    if (first) run.first_t_ns = ev.frame.t_ns;
    first = false;
    const EstimatorResult r = estimator.addFrame(ev.frame);
    ++run.status_count[r.status];
    run.statuses.emplace_back(r.t_ns, r.status);
    run.td_s.push_back(r.td_s);
    run.T_b_c = r.T_b_c;
    run.depth_scale = r.depth_scale;
    if (!r.message.empty()) {
      run.messages.push_back(r.message);
      run.message_t_ns.push_back(r.t_ns);
    }
    if (r.has_pose && (run.trajectory.empty() || r.state.t_ns > run.trajectory.back().t_ns)) {
      StampedPose p;
      p.t_ns = r.state.t_ns;
      p.T_w_b = r.state.T_w_b();
      run.trajectory.push_back(p);
    }
  }
  run.stats = estimator.stats();
  return run;
}

template <typename Edit>
EstimatorRun runSequence(EstimatorMode mode, Edit&& edit) {
  return runSequence(mode, std::forward<Edit>(edit), [](EstimatorOptions*) {});
}

EstimatorRun runSequence(EstimatorMode mode) {
  return runSequence(mode, [](SensorEvent*) { return true; });
}

double ate(const EstimatorRun& run, const std::string& dir = sequenceDir()) {
  const std::optional<Trajectory> gt = openDataset(dir)->groundTruth();
  EXPECT_TRUE(gt.has_value());
  return evaluateTrajectory(*gt, run.trajectory).ate.position_m.rmse;
}

double seconds(int64_t t_ns, int64_t t0_ns) {
  return 1e-9 * static_cast<double>(t_ns - t0_ns);
}

// An event edit that blacks out the frames (image black, no depth) between from_s and to_s
// after the first frame, whose stamp it records in *t0 (set *t0 = -1 before each run).
auto blindBetween(double from_s, double to_s, int64_t* t0) {
  return [=](SensorEvent* ev) {
    if (ev->kind != SensorEvent::Kind::frame) return true;
    if (*t0 < 0) *t0 = ev->frame.t_ns;
    const double t = seconds(ev->frame.t_ns, *t0);
    if (t > from_s && t < to_s) {
      ev->frame.image.setTo(cv::Scalar::all(0));
      ev->frame.depth = cv::Mat();
    }
    return true;
  };
}

}  // namespace

TEST(Estimator, InitializesQuicklyAndTracksTheSimulatedWalk) {
  const EstimatorRun run = runSequence(EstimatorMode::rgbdvio);
  ASSERT_GE(run.stats.first_pose_t_ns, 0) << "never initialized";
  // Initialization needs init_min_keyframes (6) keyframes of parallax: ~2 s of walking.
  EXPECT_LT(seconds(run.stats.first_pose_t_ns, run.first_t_ns), 4.0);
  EXPECT_EQ(run.stats.resets, 0);
  EXPECT_GT(run.trajectory.size(), 300u);
  // About 10 m of walking. Measured here: 0.02–0.04 m. The bound is 2.5× that, and well
  // below what a broken factor or wrong extrinsic gives (decimetres to metres).
  const double e = ate(run);
  std::cout << "rgbdvio ATE " << e << " m\n";
  EXPECT_LT(e, 0.08);
}

TEST(Estimator, PerfectTracksLeaveOnlyTheImuNoise) {
  // The front end's tracks replaced by the exact projections of the points they follow
  // (OracleTracks): the measurements then fit one rigid scene and the true trajectory, and what
  // the estimator still gets wrong comes from the IMU's noise or from the back end itself. A
  // factor, prior or gauge that biased the solution would show here, where the image noise
  // cannot hide it.
  const std::unique_ptr<DatasetReader> reader = openDataset(sequenceDir());
  OracleTracks oracle(*reader->groundTruth(), reader->calibration()->camera, reader->calibration()->T_b_c);
  const EstimatorRun perfect = runSequence(
      EstimatorMode::rgbdvio, [](SensorEvent*) { return true; }, [](EstimatorOptions*) {}, sequenceDir(), 0.0,
      [&](Estimator& e) {
        e.setFeatureHook([&](int64_t t_ns, FrameFeatures& f) { oracle.apply(t_ns, f); });
      });
  const EstimatorRun tracked = runSequence(EstimatorMode::rgbdvio);
  ASSERT_GE(perfect.stats.first_pose_t_ns, 0) << "never initialized";
  EXPECT_EQ(perfect.stats.resets, 0);
  const double e_perfect = ate(perfect), e_tracked = ate(tracked);
  std::cout << "ATE with perfect tracks " << e_perfect << " m, with the front end's " << e_tracked << " m\n";
  // Measured over these 20 s of walking: 0.0028 m with perfect tracks, 0.0037 m with the front
  // end's (0.0020 and 0.0031 m with every frame's tracks refined, at `71621b1`; 0.0097 m
  // before the tracks were refined against their first patch). A biased factor or a mishandled
  // gauge gives centimetres.
  EXPECT_LT(e_perfect, 0.004);
  EXPECT_LT(e_perfect, e_tracked);
}

TEST(Estimator, RefiningTheKeyframesTracksOnlyKeepsTheirAccuracy) {
  // tracker.defer_template_refinement: the estimator refines the tracks of its keyframes
  // against their first patch and leaves the other frames to KLT. The window sees only
  // keyframes, so it must do about as well as refining every frame, and clearly better than
  // not refining at all, which is what it would do if the estimator did not ask for it.
  const auto withRefinement = [](bool refine, bool defer) {
    return runSequence(
        EstimatorMode::rgbdvio, [](SensorEvent*) { return true; },
        [&](EstimatorOptions* o) {
          holdCalibration(o);
          o->tracker.refine_against_template = refine;
          o->tracker.defer_template_refinement = defer;
        });
  };
  const EstimatorRun keyframes = withRefinement(true, true);
  const EstimatorRun every = withRefinement(true, false);
  const EstimatorRun none = withRefinement(false, false);
  ASSERT_GE(keyframes.stats.first_pose_t_ns, 0) << "never initialized";
  const double e_keyframes = ate(keyframes), e_every = ate(every), e_none = ate(none);
  std::cout << "ATE refining keyframes only " << e_keyframes << " m, every frame " << e_every << " m, never " << e_none
            << " m\n";
  // Measured: 0.0037 m keyframes only, 0.0030 m every frame, 0.0073 m never.
  EXPECT_LT(e_keyframes, 0.6 * e_none);
  EXPECT_LT(e_keyframes, 1.5 * e_every);
}

TEST(Estimator, AblationModesRunAndStayBounded) {
  for (EstimatorMode mode : {EstimatorMode::fixed_depth, EstimatorMode::no_depth, EstimatorMode::epnp_init}) {
    const EstimatorRun run = runSequence(mode);
    ASSERT_GE(run.stats.first_pose_t_ns, 0) << toString(mode) << " never initialized";
    const double e = ate(run);
    std::cout << toString(mode) << " ATE " << e << " m\n";
    EXPECT_LT(e, 0.25) << toString(mode);
  }
}

TEST(Estimator, DegradesToVioWithoutDepthAndRecovers) {
  // Depth removed from 6 s to 9 s after the first frame.
  int64_t t0 = -1;
  const EstimatorRun run = runSequence(EstimatorMode::rgbdvio, [&](SensorEvent* ev) {
    if (ev->kind != SensorEvent::Kind::frame) return true;
    if (t0 < 0) t0 = ev->frame.t_ns;
    const double t = seconds(ev->frame.t_ns, t0);
    if (t > 6.0 && t < 9.0) ev->frame.depth = cv::Mat();
    return true;
  });
  int degraded_in = 0;
  int ok_after = 0;
  for (const auto& [t_ns, st] : run.statuses) {
    const double t = seconds(t_ns, t0);
    if (t > 6.2 && t < 8.9 && st == EstimatorStatus::degraded_vio) ++degraded_in;
    if (t > 9.5 && st == EstimatorStatus::ok) ++ok_after;
  }
  EXPECT_GT(degraded_in, 60) << "the outage must be reported as degraded_vio";
  EXPECT_GT(ok_after, 60) << "depth must be used again after the outage";
  EXPECT_EQ(run.stats.resets, 0);
  EXPECT_LT(ate(run), 0.12);
}

TEST(Estimator, FallsBackToImuOnlyWithoutVisionAndRecovers) {
  // Black frames (no features) for 1 s from 7 s.
  int64_t t0 = -1;
  const EstimatorRun run = runSequence(EstimatorMode::rgbdvio, blindBetween(7.0, 8.0, &t0));
  int imu_only = 0;
  int tracking_after = 0;
  for (const auto& [t_ns, st] : run.statuses) {
    const double t = seconds(t_ns, t0);
    if (t > 7.1 && t < 7.95 && st == EstimatorStatus::imu_only) ++imu_only;
    if (t > 10.0 && (st == EstimatorStatus::ok || st == EstimatorStatus::degraded_vio)) ++tracking_after;
  }
  EXPECT_GT(imu_only, 15) << "a blind second must be reported as imu_only";
  EXPECT_GT(tracking_after, 60) << "tracking must resume when the images return";
  // 1 s of BMI055 dead reckoning with a converged bias drifts centimetres, not metres.
  EXPECT_LT(ate(run), 0.2);
}

/// The shared walk with no IMU sample in (7 s, 7 s + gap_s) while the camera keeps running.
EstimatorRun runWithImuGap(double gap_s, double imu_max_gap_s = EstimatorOptions{}.imu_max_gap_s) {
  int64_t t0 = -1;
  return runSequence(
      EstimatorMode::rgbdvio,
      [&](SensorEvent* ev) {
        const int64_t t_ns = ev->kind == SensorEvent::Kind::imu ? ev->imu.t_ns : ev->frame.t_ns;
        if (t0 < 0) t0 = t_ns;
        const double t = seconds(t_ns, t0);
        return !(ev->kind == SensorEvent::Kind::imu && t > 7.0 && t < 7.0 + gap_s);
      },
      [&](EstimatorOptions* o) { o->imu_max_gap_s = imu_max_gap_s; });
}

TEST(Estimator, BridgesAnImuGapOfSecondsWithVision) {
  // No IMU for 3 s from 7 s (under imu_max_gap_s, 5 s): the frames in the gap are placed by
  // the images (metric, with depth), each keyframe interval across it carries the gap's motion
  // uncertainty, and nothing resets. Without the bridge the estimator reset here and the
  // output jumped by about the distance walked in the gap.
  constexpr double kGapS = 3.0;
  const EstimatorRun run = runWithImuGap(kGapS);
  const EstimatorRun clean = runSequence(EstimatorMode::rgbdvio);
  int bridged_messages = 0;
  for (const std::string& m : run.messages) bridged_messages += m.find("bridged by vision") != std::string::npos;
  std::printf("[ estimator ] IMU gap 3 s: %ld frames bridged, resets %ld, ATE %.4f m (without the gap %.4f m)\n",
              static_cast<long>(run.stats.frames_in_imu_gap), static_cast<long>(run.stats.resets), ate(run), ate(clean));
  EXPECT_EQ(run.stats.resets, 0);
  // 90 frames in 3 s at 30 Hz, less the first, within imu_gap_step_s of the last sample.
  EXPECT_GE(run.stats.frames_in_imu_gap, 85);
  EXPECT_EQ(bridged_messages, run.stats.frames_in_imu_gap) << "each bridged frame says so";
  int tracking_in_gap = 0;
  for (const auto& [t_ns, st] : run.statuses) {
    const double t = seconds(t_ns, run.first_t_ns);
    if (t > 7.1 && t < 7.0 + kGapS && (st == EstimatorStatus::ok || st == EstimatorStatus::degraded_vio)) {
      ++tracking_in_gap;
    }
  }
  EXPECT_GE(tracking_in_gap, 85) << "frames in the gap keep their poses";
  // The bridge may cost a little accuracy, never the decimetres of a reset.
  EXPECT_LT(ate(run), ate(clean) + 0.02);
}

TEST(Estimator, ResetsWhenAWrongGravityMakesTheWindowRejectItsTracks) {
  // The accelerometer reads 30° off about x for the first 3 s, so the initializer takes a
  // wrong gravity. When the readings turn right the window can only explain them by velocity
  // and bias, and its solution rejects the tracks; the front end still tracks well and the
  // status used to stay ok while the estimate ran off by metres. The window's disagreement
  // with its tracks must end in a reset with its reason, and the output must go on after it.
  int64_t t0 = -1;
  const Eigen::AngleAxisd tilt(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitX());
  const EstimatorRun run = runSequence(EstimatorMode::rgbdvio, [&](SensorEvent* ev) {
    const int64_t t_ns = ev->kind == SensorEvent::Kind::imu ? ev->imu.t_ns : ev->frame.t_ns;
    if (t0 < 0) t0 = t_ns;
    if (ev->kind == SensorEvent::Kind::imu && seconds(t_ns, t0) < 3.0) ev->imu.accel = tilt * ev->imu.accel;
    return true;
  });
  double reset_s = -1.0;
  for (size_t k = 0; k < run.messages.size(); ++k) {
    if (reset_s < 0.0 && run.messages[k].find("reset: failure: the window rejected the tracks") != std::string::npos) {
      reset_s = seconds(run.message_t_ns[k], run.first_t_ns);
    }
  }
  std::printf("[ estimator ] accelerometer 30 deg off for 3 s: reset at %.2f s, resets %ld, ATE %.3f m\n", reset_s,
              static_cast<long>(run.stats.resets), ate(run));
  ASSERT_GE(reset_s, 0.0) << "the divergence must be detected";
  EXPECT_GT(reset_s, 3.0) << "not before the accelerometer turns right";
  EXPECT_LT(reset_s, 3.0 + 2.0 * EstimatorOptions{}.max_imu_only_s + 1.0);
  int tracking_after = 0;
  for (const auto& [t_ns, st] : run.statuses) {
    tracking_after += seconds(t_ns, run.first_t_ns) > reset_s + 2.0 && st == EstimatorStatus::ok;
  }
  EXPECT_GE(tracking_after, 30 * (kDuration - reset_s - 3.0)) << "re-initialized and tracking after the reset";
  // The output goes on: a pose for the frames before the reset and for those it tracks after.
  const double first_pose_s = seconds(run.stats.first_pose_t_ns, run.first_t_ns);
  int poses_before = 0, poses_after = 0;
  for (const StampedPose& p : run.trajectory) {
    poses_before += seconds(p.t_ns, run.first_t_ns) < reset_s;
    poses_after += seconds(p.t_ns, run.first_t_ns) > reset_s + 2.0;
  }
  EXPECT_GE(poses_before, 0.9 * 30 * (reset_s - first_pose_s)) << "the output before the reset";
  EXPECT_GE(poses_after, tracking_after) << "the output goes on";
}

TEST(Estimator, ResetsOnAnImuGapLongerThanTheBridge) {
  // 1.5 s without IMU is more than an imu_max_gap_s of 1 s: the estimator must reset within
  // it of the gap's start and re-initialize; keyframes inside the gap must not hide it.
  constexpr double kMaxGapS = 1.0;
  const EstimatorRun run = runWithImuGap(1.5, kMaxGapS);
  double first_reset_s = -1.0;
  for (size_t k = 0; k < run.messages.size(); ++k) {
    if (first_reset_s < 0.0 && run.messages[k].find("reset: IMU") != std::string::npos) {
      first_reset_s = seconds(run.message_t_ns[k], run.first_t_ns);
    }
  }
  ASSERT_GE(first_reset_s, 0.0) << "the IMU gap must cause a reset";
  EXPECT_GT(first_reset_s, 7.0);
  EXPECT_LT(first_reset_s, 7.0 + kMaxGapS + 0.05);
  int tracking_after = 0;
  for (const auto& [t_ns, st] : run.statuses) {
    if (seconds(t_ns, run.first_t_ns) > 12.0 && (st == EstimatorStatus::ok || st == EstimatorStatus::degraded_vio)) {
      ++tracking_after;
    }
  }
  EXPECT_GT(tracking_after, 30) << "tracking must resume after the gap";
  std::printf("[ estimator ] IMU gap 1.5 s: reset at %.3f s, ATE %.3f m, resets %ld\n", first_reset_s, ate(run),
              static_cast<long>(run.stats.resets));
  // Without IMU the gap is not dead-reckoned: the output jumps by about the distance walked.
  EXPECT_LT(ate(run), 1.5);
}

TEST(Estimator, ReportsAndSurvivesCorruptInput) {
  int imu_count = 0;
  int frame_count = 0;
  const EstimatorRun run = runSequence(EstimatorMode::rgbdvio, [&](SensorEvent* ev) {
    if (ev->kind == SensorEvent::Kind::imu) {
      ++imu_count;
      if (imu_count == 1500) ev->imu.gyro.x() = std::nan("");  // NaN sample
      if (imu_count == 1700) ev->imu.t_ns -= 8'000'000;        // before the previous sample (5 ms grid)
      return true;
    }
    ++frame_count;
    if (frame_count == 200) ev->frame.image = cv::Mat();                 // empty frame
    if (frame_count == 260) ev->frame.image = cv::Mat(10, 10, CV_8UC1);  // wrong size
    return true;
  });
  EXPECT_GE(run.stats.imu_rejected, 2);
  EXPECT_GE(run.stats.frames_rejected, 1);
  bool nan_reported = false;
  for (const std::string& m : run.messages) nan_reported |= m.find("non-finite") != std::string::npos;
  EXPECT_TRUE(nan_reported);
  EXPECT_EQ(run.stats.resets, 0);
  EXPECT_LT(ate(run), 0.12);
}

// The image noise the estimator reads off its window follows the images: grain added to every
// frame (σ = 25 grey levels) makes the tracks noisier, and the measured σ_τ must rise with it.
TEST(Estimator, MeasuresTheImageNoiseOfItsTracks) {
  const EstimatorRun clean = runSequence(EstimatorMode::rgbdvio);
  cv::RNG rng(5);
  const auto grain = [&rng](SensorEvent* ev) {
    if (ev->kind == SensorEvent::Kind::frame && !ev->frame.image.empty()) {
      cv::Mat noise(ev->frame.image.size(), CV_16SC(ev->frame.image.channels()));
      rng.fill(noise, cv::RNG::NORMAL, 0.0, 25.0);
      cv::Mat noisy;
      cv::add(ev->frame.image, noise, noisy, cv::noArray(), ev->frame.image.type());
      ev->frame.image = noisy;
    }
    return true;
  };
  const EstimatorRun noisy = runSequence(EstimatorMode::rgbdvio, grain);
  std::cout << "image noise measured: " << clean.stats.measured_pixel_sigma_px << " px clean, "
            << noisy.stats.measured_pixel_sigma_px << " px with grain; ATE " << ate(clean) << " / " << ate(noisy)
            << " m; " << clean.stats.window_solves << " window solves for " << clean.stats.keyframes << " keyframes\n";
  EXPECT_GT(clean.stats.measured_pixel_sigma_px, 0.02);
  EXPECT_LT(clean.stats.measured_pixel_sigma_px, 0.6);  // rendered images track to a few tenths of a pixel
  EXPECT_GT(noisy.stats.measured_pixel_sigma_px, 1.3 * clean.stats.measured_pixel_sigma_px);
  EXPECT_EQ(noisy.stats.resets, 0);
  EXPECT_LT(ate(noisy), 0.08);
  // Every keyframe after initialization is optimized, and the solve counted (printed above).
  EXPECT_GE(clean.stats.window_solves, clean.stats.keyframes / 2);
  EXPECT_LE(clean.stats.window_solves_unconverged, clean.stats.window_solves);
}

// Map reuse (on by default) on a walk back and forth along a wall (30 s, every view revisited
// every 10 s). Monocular VIO drifted there by a centimetre when this was written (0.0117 m ATE),
// and tied to the map of its first pass it stayed within a few millimetres (0.0040 m). Since the
// tracks stopped drifting it stays within 4-5 mm without the map too (0.0039 m at 671522a, and
// 0.0039 m with it), which is the map's own floor: the map must cut a larger drift by 40 % or
// keep it under 5 mm. The full mode, at 2 mm without the map, must stay where it is with it
// (0.0022 m). The map keeps the first visit of each place, so it stops growing where the camera
// only returns.
TEST(Estimator, MapReuseTiesRevisitsToTheFirstVisitAndBoundsDrift) {
  const std::string dir = revisitingSequenceDir();
  const auto withMap = [](EstimatorOptions* o) {
    holdCalibration(o);
    o->reuse_map = true;
  };
  const auto keep = [](SensorEvent*) { return true; };
  const EstimatorRun mono = runSequence(
      EstimatorMode::no_depth, keep,
      [](EstimatorOptions* o) {
        holdCalibration(o);
        o->reuse_map = false;
      },
      dir);
  const EstimatorRun mono_map = runSequence(EstimatorMode::no_depth, keep, withMap, dir);
  const EstimatorRun full_map = runSequence(EstimatorMode::rgbdvio, keep, withMap, dir);
  const EstimatorStats& st = full_map.stats;
  std::cout << "ATE no_depth " << ate(mono, dir) << " m, with the map " << ate(mono_map, dir) << " m; full mode with the map "
            << ate(full_map, dir) << " m; " << st.map_recognitions << " of " << st.keyframes
            << " keyframes tied to the map (" << st.map_matches << " points), the map holds " << st.map_keyframes
            << " keyframes\n";
  EXPECT_EQ(mono.stats.map_recognitions, 0);
  EXPECT_GT(mono_map.stats.map_recognitions, 50);
  EXPECT_LT(ate(mono_map, dir), std::max(0.6 * ate(mono, dir), 0.005));
  EXPECT_GT(st.map_recognitions, st.keyframes / 3);
  EXPECT_GT(st.map_matches, 20 * st.map_recognitions);
  EXPECT_LT(ate(full_map, dir), 0.006);
  EXPECT_EQ(st.resets, 0);
  EXPECT_GT(st.map_keyframes, 5);
  EXPECT_LT(st.map_keyframes, st.keyframes / 4);
}

// Blind for 3 s from 12 s on the same walk: the estimator loses track and re-initializes, and
// the new session continues from IMU dead reckoning. The map outlives the reset, so the new
// session is tied back to it (0.0083 m against 0.0176 m without the map when this was written).
// The depth's slope in its noise and the accelerometer-bias prior are off: with them the new
// session drifts less by itself (0.0054 m without the map, 0.0035 m with it), and the test is
// of what the map does to a drifting one.
TEST(Estimator, MapReuseTiesTheSessionAfterAResetBackToTheMap) {
  const std::string dir = revisitingSequenceDir();
  const auto mapReuse = [](bool on) {
    return [on](EstimatorOptions* o) {
      holdCalibration(o);
      o->depth_noise_from_slope = false;
      o->accel_bias_prior_sigma = 0.0;
      o->reuse_map = on;
    };
  };
  int64_t t0 = -1;
  const EstimatorRun lost = runSequence(EstimatorMode::rgbdvio, blindBetween(12.0, 15.0, &t0), mapReuse(false), dir);
  t0 = -1;
  const EstimatorRun relocalized =
      runSequence(EstimatorMode::rgbdvio, blindBetween(12.0, 15.0, &t0), mapReuse(true), dir);
  std::cout << "blind 12-15 s: ATE " << ate(lost, dir) << " m without the map, " << ate(relocalized, dir)
            << " m with it; resets " << lost.stats.resets << " / " << relocalized.stats.resets << "\n";
  EXPECT_GE(lost.stats.resets, 1);
  EXPECT_GE(relocalized.stats.resets, 1);
  EXPECT_LT(ate(relocalized, dir), 0.6 * ate(lost, dir));
}

TEST(EstimatorOptions, DepthScaleIsEstimatedOnlyInModesThatReadDepthIntoTheWindow) {
  EstimatorOptions o;
  EXPECT_FALSE(o.depthScaleEstimated());
  o.estimate_depth_scale = true;
  for (const auto& [mode, estimated] : {std::pair<EstimatorMode, bool>{EstimatorMode::rgbdvio, true},
                                        {EstimatorMode::epnp_init, true},
                                        {EstimatorMode::fixed_depth, false},
                                        {EstimatorMode::no_depth, false}}) {
    o.mode = mode;
    EXPECT_EQ(o.depthScaleEstimated(), estimated) << toString(mode);
  }
}

TEST(Estimator, RejectsInvalidOptions) {
  EstimatorOptions o;
  o.window_size = 2;
  EXPECT_THROW(Estimator(PinholeCamera(640, 480, 460, 460, 320, 240), Transform(), o), ConfigError);
  o = EstimatorOptions();
  o.window_gauge_sigma_m = -0.001;
  EXPECT_THROW(Estimator(PinholeCamera(640, 480, 460, 460, 320, 240), Transform(), o), ConfigError);
  o = EstimatorOptions();
  o.estimate_depth_scale = true;
  o.split_depth_edges = false;  // the paper's 3-d depth edge has no scale block
  EXPECT_THROW(Estimator(PinholeCamera(640, 480, 460, 460, 320, 240), Transform(), o), ConfigError);
  o.split_depth_edges = true;
  o.depth_scale_sigma = 0.0;
  EXPECT_THROW(Estimator(PinholeCamera(640, 480, 460, 460, 320, 240), Transform(), o), ConfigError);
  EXPECT_THROW(parseEstimatorMode("vins"), ConfigError);
  EXPECT_EQ(parseEstimatorMode("fixed_depth"), EstimatorMode::fixed_depth);
}

// A device held still for 4 s, then walked: the static start initializes within the first
// second and from the IMU's gravity alone gets the tilt right; without it the estimator has to
// wait for the walk's parallax.
TEST(Estimator, EstimatesTheCameraImuTimeOffsetOnline) {
  // Frame stamps 25 ms early (t_imu = stamp + 25 ms), as an unsynchronized RGB-D camera gives.
  // Online estimation must find the offset and track better than ignoring it.
  constexpr int64_t kOffsetNs = 25'000'000;
  const auto shift = [](SensorEvent* ev) {
    if (ev->kind == SensorEvent::Kind::frame) ev->frame.t_ns -= kOffsetNs;
    return true;
  };
  const EstimatorRun fixed = runSequence(EstimatorMode::rgbdvio, shift, holdCalibration);
  const EstimatorRun estimated = runSequence(EstimatorMode::rgbdvio, shift, [](EstimatorOptions* o) {
    holdCalibration(o);
    o->estimate_td = true;
    o->td_sigma_s = 0.0;
  });
  ASSERT_FALSE(estimated.td_s.empty());
  // The ground truth is on the IMU clock, the output is too (stamp + t_d): both comparable.
  const double ate_fixed = ate(fixed);
  const double ate_estimated = ate(estimated);
  const double td_final = estimated.td_s.back();
  std::cout << "t_d estimated " << 1e3 * td_final << " ms (true 25 ms); ATE " << ate_estimated << " m estimated, "
            << ate_fixed << " m ignored\n";
  EXPECT_NEAR(td_final, 1e-9 * kOffsetNs, 0.004) << "after " << estimated.td_s.size() << " frames";
  EXPECT_LT(ate_estimated, 0.8 * ate_fixed) << "estimated " << ate_estimated << " m, ignored " << ate_fixed << " m";
  EXPECT_LT(ate_estimated, 0.05);
  EXPECT_DOUBLE_EQ(fixed.td_s.back(), 0.0);
  // Held for longer than the walk has keyframes: t_d never leaves its initial value.
  const EstimatorRun held = runSequence(EstimatorMode::rgbdvio, shift, [](EstimatorOptions* o) {
    holdCalibration(o);
    o->estimate_td = true;
    o->td_hold_keyframes = 100000;
  });
  ASSERT_FALSE(held.td_s.empty());
  EXPECT_DOUBLE_EQ(held.td_s.back(), 0.0);
  // The default prior of 10 ms about the calibration's 0 (td_sigma_s), 2.5σ from the truth,
  // still lets the moving window's tracks find the offset.
  const EstimatorRun with_prior = runSequence(EstimatorMode::rgbdvio, shift, [](EstimatorOptions* o) {
    holdCalibration(o);
    o->estimate_td = true;
    o->td_sigma_s = 0.01;
  });
  ASSERT_FALSE(with_prior.td_s.empty());
  std::cout << "with a 10 ms prior: t_d estimated " << 1e3 * with_prior.td_s.back() << " ms\n";
  EXPECT_NEAR(with_prior.td_s.back(), 1e-9 * kOffsetNs, 0.004);
  EXPECT_LT(ate(with_prior), 0.8 * ate_fixed);
}

TEST(Estimator, CalibratesAWrongExtrinsicRotationOnline) {
  // The estimator is told an R_b_c 2° off the truth, the error of a careless calibration.
  constexpr double kErrorDeg = 2.0;
  const Transform truth = openDataset(sequenceDir())->calibration()->T_b_c;
  const auto keep = [](SensorEvent*) { return true; };
  const auto estimate = [](EstimatorOptions* o) {
    holdCalibration(o);
    o->estimate_extrinsic = true;
  };
  const EstimatorRun wrong = runSequence(EstimatorMode::rgbdvio, keep, holdCalibration, sequenceDir(), kErrorDeg);
  const EstimatorRun calibrated = runSequence(EstimatorMode::rgbdvio, keep, estimate, sequenceDir(), kErrorDeg);
  // On the right extrinsic, calibrating must not walk away from it.
  const EstimatorRun right = runSequence(EstimatorMode::rgbdvio, keep, estimate);
  const auto deg = [](const Transform& a, const Transform& b) {
    return rotationAngle(a.rotation(), b.rotation()) * 180.0 / M_PI;
  };
  std::cout << "told 2 deg off: ATE " << ate(wrong) << " m kept, " << ate(calibrated) << " m calibrated online (left "
            << deg(calibrated.T_b_c, truth) << " deg, " << 1e3 * (calibrated.T_b_c.translation() - truth.translation()).norm()
            << " mm off); told the truth: left " << deg(right.T_b_c, truth) << " deg, ATE " << ate(right) << " m\n";
  EXPECT_NEAR(deg(wrong.T_b_c, truth), kErrorDeg, 1e-9);  // held fixed without the option
  EXPECT_LT(deg(calibrated.T_b_c, truth), 0.25 * kErrorDeg);
  // The lever arm is observed only weakly by a hand-held walk: it may move within its prior's
  // σ (2 cm), not beyond (7 mm when this was written).
  EXPECT_LT((calibrated.T_b_c.translation() - truth.translation()).norm(), 0.015);
  // 0.0152 m kept, 0.0081 m calibrated when this was written; the walk without the error
  // scores about 0.009 m, so calibrating cannot gain more than about 40 %.
  EXPECT_LT(ate(calibrated), 0.7 * ate(wrong));
  EXPECT_LT(deg(right.T_b_c, truth), 0.2);
  EXPECT_EQ(calibrated.stats.resets, 0);
}

TEST(Estimator, CalibratesOnlyTheExtrinsicRotationOnlineWithTheTranslationExact) {
  // The estimator is told an R_b_c 2° off the truth (the lever arm right); with
  // estimate_extrinsic_rotation it must find the rotation while the translation stays the
  // calibration's to the bit.
  constexpr double kErrorDeg = 2.0;
  const Transform truth = openDataset(sequenceDir())->calibration()->T_b_c;
  const auto keep = [](SensorEvent*) { return true; };
  const auto rotation = [](EstimatorOptions* o) {
    holdCalibration(o);
    o->estimate_extrinsic_rotation = true;
  };
  const EstimatorRun wrong = runSequence(EstimatorMode::rgbdvio, keep, holdCalibration, sequenceDir(), kErrorDeg);
  const EstimatorRun calibrated = runSequence(EstimatorMode::rgbdvio, keep, rotation, sequenceDir(), kErrorDeg);
  const EstimatorRun right = runSequence(EstimatorMode::rgbdvio, keep, rotation);
  // Held for longer than the walk has keyframes: the rotation never leaves the calibration.
  const EstimatorRun held = runSequence(
      EstimatorMode::rgbdvio, keep,
      [](EstimatorOptions* o) {
        holdCalibration(o);
        o->estimate_extrinsic_rotation = true;
        o->extrinsic_rotation_hold_keyframes = 100000;
      },
      sequenceDir(), kErrorDeg);
  const auto deg = [](const Transform& a, const Transform& b) {
    return rotationAngle(a.rotation(), b.rotation()) * 180.0 / M_PI;
  };
  std::cout << "told 2 deg off: ATE " << ate(wrong) << " m kept, " << ate(calibrated)
            << " m with the rotation calibrated online (left " << deg(calibrated.T_b_c, truth)
            << " deg); told the truth: left " << deg(right.T_b_c, truth) << " deg, ATE " << ate(right) << " m\n";
  for (const EstimatorRun* run : {&calibrated, &right, &held}) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(run->T_b_c.translation()[k], truth.translation()[k]);
  }
  EXPECT_LT(deg(calibrated.T_b_c, truth), 0.25 * kErrorDeg);
  EXPECT_LT(deg(right.T_b_c, truth), 0.2);
  EXPECT_LT(ate(calibrated), 0.7 * ate(wrong));
  EXPECT_EQ(calibrated.stats.resets, 0);
  EXPECT_EQ(right.stats.resets, 0);
  EXPECT_EQ(held.T_b_c.rotation().coeffs(), turnedExtrinsic(truth, kErrorDeg).rotation().coeffs());
}

TEST(Estimator, TheWholeExtrinsicTakesThePlaceOfItsRotationAlone) {
  // The rotation is estimated by default; asking for the whole extrinsic is then no conflict
  // (the window puts the whole of it on the pose manifold: WindowResiduals tests).
  EstimatorOptions o;
  ASSERT_TRUE(o.estimate_extrinsic_rotation);
  o.estimate_extrinsic = true;
  EXPECT_NO_THROW(o.validate());
  EXPECT_TRUE(o.extrinsicEstimated());
}

TEST(Estimator, EstimatesTheDepthCamerasScaleOnline) {
  // Every depth reading 2 % long, as a depth camera with a stale calibration gives: the IMU's
  // metric scale then contradicts the depth's. Estimating the scale must find it and track
  // better than trusting the sensor.
  constexpr double kScale = 1.02;
  const auto stretch = [](SensorEvent* ev) {
    if (ev->kind == SensorEvent::Kind::frame && ev->frame.hasDepth()) {
      ev->frame.depth = ev->frame.depth * kScale;  // 0 (no reading) stays 0
    }
    return true;
  };
  const auto keep = [](SensorEvent*) { return true; };
  const auto estimate = [](EstimatorOptions* o) { o->estimate_depth_scale = true; };
  const EstimatorRun trusted = runSequence(EstimatorMode::rgbdvio, stretch, [](EstimatorOptions*) {});
  const EstimatorRun estimated = runSequence(EstimatorMode::rgbdvio, stretch, estimate);
  // On a right sensor, estimating must not walk away from 1.
  const EstimatorRun right = runSequence(EstimatorMode::rgbdvio, keep, estimate);
  std::cout << "depth 2 % long: ATE " << ate(trusted) << " m trusted, " << ate(estimated)
            << " m estimated (scale " << estimated.depth_scale << "); right sensor: scale " << right.depth_scale
            << ", ATE " << ate(right) << " m\n";
  EXPECT_DOUBLE_EQ(trusted.depth_scale, 1.0);  // held without the option
  // With the depth's scale free the metric comes from the IMU alone, which a 20 s walk observes
  // to about 1 % (the suite's handheld_loop in no_depth mode: Sim(3) scale 0.989): half the
  // error, at most, may remain.
  EXPECT_NEAR(estimated.depth_scale, kScale, 0.01);
  EXPECT_NEAR(right.depth_scale, 1.0, 0.01);
  // The suite's handheld_loop: 0.0737 m trusted, 0.0243 m estimated when this was written.
  EXPECT_LT(ate(estimated), 0.6 * ate(trusted));
  EXPECT_EQ(estimated.stats.resets, 0);
  EXPECT_EQ(right.stats.resets, 0);
}

TEST(Estimator, StaticStartInitializesBeforeAnyMotion) {
  const std::filesystem::path d =
      std::filesystem::path(RGBDVIO_TEST_TMP_DIR) / ("static_start_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  sim::SimConfig cfg;
  cfg.seed = 5;
  cfg.builtin = "static_start";
  cfg.sequence.duration_s = 6.0;
  cfg.sequence.show_progress = false;
  sim::simulateSequence(cfg, d.string());
  Eigen::Vector3d first_gyro_bias = Eigen::Vector3d::Zero();
  const auto run = [&](bool static_start, Trajectory* trajectory) {
    std::unique_ptr<DatasetReader> reader = openDataset(d.string());
    const SensorCalibration& cal = *reader->calibration();
    EstimatorOptions options;
    options.imu_noise = cal.imu_noise;
    options.static_start = static_start;
    Estimator estimator(cal.camera, cal.T_b_c, options);
    SensorEvent ev;
    int64_t t0 = -1;
    while (reader->next(&ev)) {
      if (ev.kind == SensorEvent::Kind::imu) {
        estimator.addImu(ev.imu);
        continue;
      }
      if (t0 < 0) t0 = ev.frame.t_ns;
      const EstimatorResult r = estimator.addFrame(ev.frame);
      if (r.has_pose && trajectory != nullptr) {
        if (trajectory->empty()) first_gyro_bias = r.state.gyro_bias;
        trajectory->push_back({r.state.t_ns, r.state.T_w_b()});
      }
    }
    return estimator.stats().first_pose_t_ns < 0 ? -1.0 : seconds(estimator.stats().first_pose_t_ns, t0);
  };
  Trajectory est;
  const double t_static = run(true, &est);
  const double t_motion = run(false, nullptr);
  EXPECT_GT(t_static, 0.0);
  EXPECT_LT(t_static, 1.5) << "the still window is 1 s";
  EXPECT_TRUE(t_motion < 0.0 || t_motion > 3.5) << "without the static start it needs the walk: " << t_motion;

  // Tilt of the first pose: the body's up vector in W against the truth (both frames z up).
  const Trajectory gt = *openDataset(d.string())->groundTruth();
  ASSERT_FALSE(est.empty());
  const auto truthAt = [&](int64_t t) {
    return std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, int64_t x) { return p.t_ns < x; })
        ->T_w_b;
  };
  const Eigen::Vector3d up_est = est.front().T_w_b.rotation().inverse() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_gt = truthAt(est.front().t_ns).rotation().inverse() * Eigen::Vector3d::UnitZ();
  // A still IMU cannot tell an accelerometer bias from tilt: the floor of the error is the
  // bias component across gravity, |b_a⊥| / g (the simulator draws b_a with σ = 0.05 m/s²).
  std::ifstream gt_csv(d / "state_groundtruth_estimate0" / "data.csv");
  std::string line;
  std::getline(gt_csv, line);
  std::getline(gt_csv, line);
  std::vector<double> row;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
  ASSERT_EQ(row.size(), 17u);
  const Eigen::Vector3d b_a(row[14], row[15], row[16]);
  const double bias_tilt_deg = (b_a - b_a.dot(up_gt) * up_gt).norm() / 9.81 * 180.0 / M_PI;
  const double tilt_deg = std::acos(std::min(1.0, up_est.dot(up_gt))) * 180.0 / M_PI;
  // Plus the hand's slow sway: over a 1 s window its mean acceleration is not zero (a 1 cm sway
  // at 0.5 Hz averages to ~0.1 m/s², 0.6°). Measured here: 1.18° against a floor of 0.47°.
  EXPECT_LT(tilt_deg, bias_tilt_deg + 1.0) << "bias floor " << bias_tilt_deg << " deg";
  // The hand at rest turns the device by about 2°/s: the IMU's mean rate over the still
  // window is that turn plus the bias (0.036 rad/s off on both seeds of the suite's
  // static_start, when it was the estimate). The bias is the raw gyro's turn beyond the
  // images' (init/image_stillness.h).
  const Eigen::Vector3d b_g(row[11], row[12], row[13]);
  std::cout << "gyro bias at the static start: " << first_gyro_bias.transpose() << " (truth " << b_g.transpose()
            << ")\n";
  EXPECT_LT((first_gyro_bias - b_g).norm(), 0.003);
  // Held still and then walking 2 m: the track stays within a few centimetres.
  EXPECT_LT(evaluateTrajectory(gt, est).ate.position_m.rmse, 0.05);
  std::filesystem::remove_all(d);
}

// lab_manual2 begins with the device pushed at a steady 0.38 m/s: to the IMU that is rest
// (no acceleration, no turn), and a static start there placed the first half second 18 cm
// behind. The images see the motion and refuse it.
TEST(Estimator, StaticStartRefusesASteadyPushTheImuTakesForRest) {
  const std::filesystem::path trajectory = std::filesystem::path(RGBDVIO_SHARED_DIR) / "data/vcu-rvi/groundtruth/lab_manual2.tum";
  if (!std::filesystem::exists(trajectory)) GTEST_SKIP() << "needs " << trajectory;
  const std::filesystem::path d =
      std::filesystem::path(RGBDVIO_TEST_TMP_DIR) / ("steady_push_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  sim::SimConfig cfg;
  cfg.seed = 1;
  cfg.trajectory = trajectory.string();
  cfg.sequence.duration_s = 5.0;
  cfg.sequence.show_progress = false;
  sim::simulateSequence(cfg, d.string());
  const EstimatorRun run = runSequence(EstimatorMode::rgbdvio, [](SensorEvent*) { return true; },
                                       [](EstimatorOptions*) {}, d.string());
  bool refused = false;
  for (const std::string& m : run.messages) {
    EXPECT_EQ(m.find("initialized from a static start"), std::string::npos) << m;
    refused = refused || m.find("constant velocity, not rest") != std::string::npos;
  }
  EXPECT_TRUE(refused);
  ASSERT_FALSE(run.trajectory.empty());
  const double ate_m = ate(run, d.string());
  std::cout << "steady push: first pose " << seconds(run.trajectory.front().t_ns, run.first_t_ns) << " s, ATE "
            << ate_m << " m\n";
  EXPECT_LT(ate_m, 0.02);
  std::filesystem::remove_all(d);
}
