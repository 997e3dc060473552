// Tests of the simulator's real_camera profile: each effect (rolling shutter, depth at its own
// time, stamp jitter, exposure steps, vignetting, calibration errors the calibration file does
// not tell, flying pixels, moving objects) is there when on and absent in the default profile.
#include <rgbdvio/error.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/yaml_file.h>
#include <rgbdvio/sim/frame_schedule.h>
#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/sim_config.h>
#include <rgbdvio/sim/simulate.h>
#include <rgbdvio/sim/texture.h>

#include "sim_test_config.h"

#include <gtest/gtest.h>

#include "test_helpers.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

namespace rgbdvio::sim {
namespace {
using test::noiseLibrary;
using test::slurp;

namespace fs = std::filesystem;

PinholeCamera camera640() {
  return PinholeCamera(640, 480, 460.0, 460.0, 319.5, 239.5);
}

// A 40 m wall at z = z_m facing the camera (camera frame = world frame at the identity pose).
Scene wallScene(double z_m) {
  Scene scene(noiseLibrary(), Eigen::Vector3d(0, -1, 0));
  scene.addQuad(Eigen::Vector3d(-20, -20, z_m), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 40, 40, 0, 0.7,
                0.7);
  return scene;
}

Transform yaw(double angle_rad) {
  return Transform(Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitY())), Eigen::Vector3d::Zero());
}

cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::Mat f;
  g.convertTo(f, CV_64F);
  return f;
}

// Horizontal shift (px) of rows [y0, y0 + n) of b against the same rows of a, in the middle
// 160 columns (where a turn about the vertical moves every pixel by f θ to within 1 %).
double rowShift(const cv::Mat& a, const cv::Mat& b, int y0, int n) {
  const cv::Rect strip(240, y0, 160, n);
  cv::Mat win;
  cv::createHanningWindow(win, cv::Size(strip.width, n), CV_64F);
  return cv::phaseCorrelate(grey(a)(strip), grey(b)(strip), win).x;
}

TEST(SimRealCamera, RollingShutterShiftsRowsByTheReadoutUnderAKnownRotation) {
  // Turning at 1 rad/s about the vertical with a 30 ms readout, the bottom row is exposed 30 ms
  // after the top one: the image of a far wall shears by f · ω · Δt between rows.
  const Scene scene = wallScene(4.0);
  const RgbdRenderer renderer(scene, camera640(), DepthSensorParams{}, RenderOptions::ideal());
  const double omega = 1.0, readout = 0.03;
  FrameCapture c;
  c.camera_pose = [&](double dt) { return yaw(omega * dt); };
  c.readout_s = readout;
  c.band_rows = 1;
  const RenderedFrame rolling = renderer.render(c);
  const RenderedFrame global = renderer.render(Transform(), Transform(), 0);
  // Each row is the global-shutter image of its own time: exactly, row by row.
  for (const int y : {0, 120, 239, 400, 479}) {
    const double dt = readout * (static_cast<double>(y) / 480.0 - 0.5);
    const RenderedFrame at_row = renderer.render(yaw(omega * dt), yaw(omega * dt), 0);
    EXPECT_EQ(cv::norm(rolling.color.row(y), at_row.color.row(y), cv::NORM_INF), 0.0) << "row " << y;
  }
  // Rows 40 and 440 apart by 400 rows: 400/480 · 30 ms · 1 rad/s · 460 px = 11.5 px of shear.
  const double top = rowShift(global.color, rolling.color, 30, 20);
  const double bottom = rowShift(global.color, rolling.color, 430, 20);
  const double expected = 460.0 * omega * readout * 400.0 / 480.0;
  EXPECT_NEAR(std::abs(bottom - top), expected, 0.3) << "top " << top << " bottom " << bottom;
  // Without a readout the capture is the global-shutter frame, bit for bit.
  c.readout_s = 0.0;
  const RenderedFrame none = renderer.render(c);
  EXPECT_EQ(cv::norm(none.color, global.color, cv::NORM_INF), 0.0);
}

TEST(SimRealCamera, DepthIsCapturedAtItsOwnTime) {
  // Walking at 0.5 m/s towards a wall 2 m ahead, a depth image 20 ms later reads 1 cm less.
  const Scene scene = wallScene(2.0);
  const RgbdRenderer renderer(scene, camera640(), DepthSensorParams{}, RenderOptions::ideal());
  FrameCapture c;
  c.camera_pose = [](double dt) { return Transform(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.5 * dt)); };
  const RenderedFrame same = renderer.render(c);
  c.depth_offset_s = 0.02;
  const RenderedFrame later = renderer.render(c);
  EXPECT_NEAR(same.depth_true_m.at<float>(240, 320), 2.0f, 1e-5f);
  EXPECT_NEAR(later.depth_true_m.at<float>(240, 320), 1.99f, 1e-5f);
  EXPECT_EQ(cv::norm(same.color, later.color, cv::NORM_INF), 0.0);  // the colour is the frame's
}

TEST(SimRealCamera, StampJitterHasTheConfiguredRmsAndIsOffByDefault) {
  SimConfig cfg = test::smallSimConfig(30.0, 3);
  for (const double sigma : {0.0, 0.00165}) {
    cfg.real_camera.stamp_jitter_s = sigma;
    FrameSchedule schedule(cfg, 0.0, 30.0);
    ScheduledFrame f;
    double ss = 0.0;
    int n = 0;
    int64_t last = 0;
    while (schedule.next(&f)) {
      const double e = 1e-9 * static_cast<double>(f.stamp_ns) - f.t_true_s;
      ss += e * e;
      ++n;
      EXPECT_GT(f.stamp_ns, last);
      last = f.stamp_ns;
    }
    ASSERT_GT(n, 800);
    const double rms = std::sqrt(ss / n);
    if (sigma == 0.0) {
      EXPECT_LT(rms, 1e-9);
    } else {
      EXPECT_NEAR(rms, sigma, 0.1 * sigma);  // 900 draws: the RMS is within 5 % (2σ)
    }
  }
}

TEST(SimRealCamera, ExposureStepsComeAtTheConfiguredRateAndTheAutoExposureDoesNotUndoThem) {
  SimConfig cfg = test::smallSimConfig(30.0, 4);
  FrameSchedule off(cfg, 0.0, 30.0);
  ScheduledFrame f;
  while (off.next(&f)) ASSERT_EQ(f.exposure_gain, 1.0);
  cfg.real_camera.exposure_step_interval_s = 0.5;
  cfg.real_camera.exposure_step_log_sigma = 0.05;
  FrameSchedule on(cfg, 0.0, 30.0);
  int changes = 0;
  double last = 1.0;
  while (on.next(&f)) {
    changes += f.exposure_gain != last ? 1 : 0;
    last = f.exposure_gain;
  }
  EXPECT_NEAR(changes, 60, 20);  // 30 s / 0.5 s, Poisson: ±8 is 1σ

  // The step multiplies the image after the renderer's own auto-exposure, so the frame is 20 %
  // brighter; the same factor before it is mostly taken back.
  const Scene scene = wallScene(3.0);
  RenderOptions opt = RenderOptions::ideal();
  opt.auto_exposure = true;
  const RgbdRenderer renderer(scene, camera640(), DepthSensorParams{}, opt);
  FrameCapture c;
  c.camera_pose = [](double) { return Transform(); };
  const double base = cv::mean(grey(renderer.render(c).color))[0];
  c.post_exposure_gain = 1.2;
  EXPECT_NEAR(cv::mean(grey(renderer.render(c).color))[0] / base, 1.2, 0.01);
  c.post_exposure_gain = 1.0;
  c.exposure_gain = 1.2;
  EXPECT_LT(cv::mean(grey(renderer.render(c).color))[0] / base, 1.1);
}

TEST(SimRealCamera, VignettingDarkensTheCornersByTheConfiguredFactor) {
  const Scene scene = wallScene(3.0);
  RenderOptions opt = RenderOptions::ideal();
  const cv::Mat flat =
      grey(RgbdRenderer(scene, camera640(), DepthSensorParams{}, opt).render(Transform(), Transform(), 0).color);
  SimConfig profile;
  profile.applyProfile("real_camera");
  for (const double v : {profile.render.vignetting, SimConfig().render.vignetting}) {
    opt.vignetting = v;
    const cv::Mat img =
        grey(RgbdRenderer(scene, camera640(), DepthSensorParams{}, opt).render(Transform(), Transform(), 0).color);
    // Brightness 1 − v (r / r_corner)²: 1 − v in the corner pixels, 1 in the centre.
    const cv::Rect corner(0, 0, 4, 4), centre(318, 238, 4, 4);
    EXPECT_NEAR(cv::sum(img(corner))[0] / cv::sum(flat(corner))[0], 1.0 - v, 0.01) << "vignetting " << v;
    EXPECT_NEAR(cv::sum(img(centre))[0] / cv::sum(flat(centre))[0], 1.0, 0.01);
  }
  EXPECT_LT(profile.render.vignetting, SimConfig().render.vignetting);  // fr1's is weaker (docs/simulator.md)
}

TEST(SimRealCamera, FlyingPixelsLieBetweenTheTwoSurfacesOfAnEdge) {
  // A box 1.5 m ahead of a wall at 3 m: with flying pixels on, pixels of the discontinuity read
  // depths between box and wall; off, those pixels are invalid.
  Scene scene = wallScene(3.0);
  scene.addBox(Transform(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())),
                         Eigen::Vector3d(0.0, -0.3, 1.5)),
               Eigen::Vector3d(0.6, 0.6, 0.6), {0}, 0.5, Eigen::Vector3f::Ones(), "box", true);
  RenderOptions opt = RenderOptions::ideal();
  opt.depth_edge_threshold = 0.04;
  opt.depth_edge_band_px = 0;
  const auto between = [&](double p) {
    opt.flying_pixel_probability = p;
    const RenderedFrame f =
        RgbdRenderer(scene, camera640(), DepthSensorParams{}, opt).render(Transform(), Transform(), 7);
    int n = 0;
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        const float z = f.depth_m.at<float>(y, x);
        if (z > 1.85f && z < 2.95f) ++n;  // on neither the box (1.2–1.8 m) nor the wall
      }
    }
    return n;
  };
  EXPECT_EQ(between(0.0), 0);
  const int half = between(0.5), all = between(1.0);
  EXPECT_GT(all, 300);  // the box's outline
  EXPECT_NEAR(static_cast<double>(half) / all, 0.5, 0.1);
}

TEST(SimRealCamera, MoversCrossTheViewDuringTheirWalkOnly) {
  Scene scene = wallScene(4.0);
  const size_t first = scene.primitives().size();
  // A 0.5 m wide box 2 m ahead, walking from x = −2 m to +2 m at 1 m/s over t ∈ [0, 4] s.
  scene.addBox(Transform(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())),
                         Eigen::Vector3d(-2.0, 0.5, 2.0)),
               Eigen::Vector3d(0.5, 0.3, 1.0), {0}, 0.5, Eigen::Vector3f::Ones(), "mover");
  scene.addMover(first, Eigen::Vector3d(1.0, 0.0, 0.0), 0.0, 4.0);
  ASSERT_NE(scene.moverOf(first), nullptr);
  EXPECT_EQ(scene.moverOf(0), nullptr);
  const RgbdRenderer renderer(scene, camera640(), DepthSensorParams{}, RenderOptions::ideal());
  const auto centreDepth = [&](double t) {
    FrameCapture c;
    c.camera_pose = [](double) { return Transform(); };
    c.t_s = t;
    return renderer.render(c).depth_true_m.at<float>(240, 320);
  };
  EXPECT_NEAR(centreDepth(-1.0), 4.0f, 1e-4f);         // not there yet
  EXPECT_NEAR(centreDepth(2.0), 2.0f - 0.15f, 0.01f);  // in front, its near face 0.15 m before its centre
  EXPECT_NEAR(centreDepth(3.0), 4.0f, 1e-4f);          // walked on (x = +1 m)
  EXPECT_NEAR(centreDepth(5.0), 4.0f, 1e-4f);          // gone
  EXPECT_THROW(scene.addMover(first, Eigen::Vector3d::Zero(), 0.0, 1.0), InputError);  // overlaps
}

// The frame of least stamp in an ASL image folder.
cv::Mat firstImage(const fs::path& dir) {
  fs::path best;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (best.empty() || std::stoll(e.path().stem().string()) < std::stoll(best.stem().string())) best = e.path();
  }
  return best.empty() ? cv::Mat() : cv::imread(best.string());
}

TEST(SimRealCamera, TheCalibrationKeepsTheNominalValuesAndTheMetadataHasTheTrueOnes) {
  const fs::path root = fs::path(RGBDVIO_TEST_TMP_DIR) / "sim_real_camera";
  fs::remove_all(root);
  SimConfig cfg = test::smallSimConfig(0.3, 2);
  cfg.scene.use_photographs = false;
  simulateSequence(cfg, (root / "default").string());
  cfg.applyProfile("real_camera");
  simulateSequence(cfg, (root / "real").string());

  const SensorCalibration nominal = loadVinsConfig((root / "default/calibration.yaml").string());
  const SensorCalibration told = loadVinsConfig((root / "real/calibration.yaml").string());
  EXPECT_EQ(nominal.rolling_shutter_tr_s, 0.0);
  EXPECT_EQ(told.rolling_shutter_tr_s, cfg.real_camera.rolling_shutter_readout_s);  // told, as fr1's is
  EXPECT_EQ(told.camera.fx(), nominal.camera.fx());
  EXPECT_EQ(told.camera.cx(), nominal.camera.cx());
  EXPECT_TRUE(told.T_b_c.rotation().isApprox(nominal.T_b_c.rotation(), 1e-12));
  EXPECT_EQ(told.td_s, 0.0);
  EXPECT_EQ(told.depth_td_s, 0.0);

  EXPECT_EQ(slurp(root / "default/metadata.yaml").find("true_calibration"), std::string::npos);
  EXPECT_EQ(slurp(root / "default/metadata.yaml").find("profile"), std::string::npos);
  cv::FileStorage meta = openYamlFile((root / "real/metadata.yaml").string());
  const cv::FileNode truth = meta["true_calibration"];
  ASSERT_FALSE(truth.empty());
  EXPECT_NEAR(static_cast<double>(truth["fx"]), nominal.camera.fx() * (1.0 + cfg.real_camera.focal_error), 1e-9);
  EXPECT_NEAR(static_cast<double>(truth["cy"]), nominal.camera.cy() + cfg.real_camera.principal_point_error_px[1],
              1e-9);
  EXPECT_NEAR(static_cast<double>(truth["extrinsic_rotation_error_deg"]), cfg.real_camera.extrinsic_rotation_error_deg,
              1e-9);
  EXPECT_NEAR(static_cast<double>(truth["td"]), cfg.sequence.time_offset_s, 1e-12);
  EXPECT_NEAR(static_cast<double>(truth["depth_td"]), cfg.real_camera.depth_time_offset_s, 1e-12);
  EXPECT_EQ(static_cast<std::string>(meta["config"]["profile"]), "real_camera");
  EXPECT_EQ(meta["movers"].size(), 1u);

  // The images differ from the default profile's (same seed): the true camera is another one.
  const cv::Mat a = firstImage(root / "default/cam0/data"), b = firstImage(root / "real/cam0/data");
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total()), 1.0);
}

TEST(SimRealCamera, ProfilesAreNamedAndTheConfigFileCanChooseAndOverrideOne) {
  SimConfig cfg;
  EXPECT_FALSE(cfg.real_camera.any());
  EXPECT_THROW(cfg.applyProfile("no_such_camera"), ConfigError);
  cfg.applyProfile("real_camera");
  EXPECT_TRUE(cfg.real_camera.any());
  EXPECT_GT(cfg.real_camera.rolling_shutter_readout_s, 0.0);
  EXPECT_NO_THROW(cfg.validate());
  cfg.applyProfile("default");
  EXPECT_FALSE(cfg.real_camera.any());

  const fs::path path = fs::path(RGBDVIO_TEST_TMP_DIR) / "sim_real_camera_profile.yaml";
  std::ofstream(path) << "%YAML:1.0\n---\nprofile: real_camera\nreal_camera: { movers: 0 }\n";
  SimConfig loaded;
  loaded.loadYaml(path.string());
  EXPECT_EQ(loaded.profile, "real_camera");
  EXPECT_EQ(loaded.real_camera.movers, 0);
  EXPECT_GT(loaded.real_camera.rolling_shutter_readout_s, 0.0);
  std::ofstream(path) << "%YAML:1.0\n---\nreal_camera: { stamp_jitter_s: 0.5 }\n";
  EXPECT_THROW(SimConfig().loadYaml(path.string()), ConfigError);  // beyond 10 ms
}

}  // namespace
}  // namespace rgbdvio::sim
