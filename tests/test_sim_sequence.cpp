// Simulator dataset writer and configuration: a short sequence written then read back with
// OpenCV and the project's loaders, determinism, frame drops, depth outages, time offset, and the
// YAML configuration's validation.
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/imu_csv.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/builtin_trajectories.h>
#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/sequence_writer.h>
#include <rgbdvio/sim/sim_config.h>

#include "shared_data.h"
#include "sim_test_config.h"

#include <gtest/gtest.h>

#include "test_helpers.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace rgbdvio::sim {
namespace {
using test::slurp;

namespace fs = std::filesystem;

// A cheap stand-in for the ray caster: the colour encodes the camera position and the frame
// seed (so determinism and per-frame seeds are visible), depth is a constant 2 m with the left
// column invalid.
class PatternRenderer : public FrameRenderer {
 public:
  PatternRenderer(int w, int h) : w_(w), h_(h) {}
  SimFrameImages renderFrame(const Transform& T_w_c, const Transform&, uint64_t seed) const override {
    SimFrameImages out;
    const cv::Scalar c(static_cast<double>(seed % 256), 128.0 + 20.0 * T_w_c.translation().x(),
                       128.0 + 20.0 * T_w_c.translation().y());
    out.color = cv::Mat(h_, w_, CV_8UC3, c);
    out.depth_m = cv::Mat(h_, w_, CV_32F, cv::Scalar(2.0f));
    out.depth_m.col(0).setTo(0.0f);
    return out;
  }

 private:
  int w_;
  int h_;
};

SimConfig smallConfig(double duration_s) {
  return test::smallSimConfig(duration_s, 5);
}

struct Written {
  Se3Spline spline;
  SequenceSummary summary;
};

Written write(const std::string& dir, const SimConfig& cfg) {
  Written w;
  w.spline = makeBuiltinTrajectory(cfg.builtin, cfg.sequence.duration_s);
  SequenceSource src;
  src.spline_w_b = &w.spline;
  src.description = "builtin " + cfg.builtin;
  const PatternRenderer r(cfg.camera.width, cfg.camera.height);
  w.summary = writeSequence(dir, cfg, src, r);
  return w;
}

// Rows of an ASL image list: timestamp and file name.
std::vector<std::pair<int64_t, std::string>> readImageList(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "#timestamp [ns],filename");
  std::vector<std::pair<int64_t, std::string>> rows;
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    EXPECT_NE(comma, std::string::npos) << line;
    rows.emplace_back(std::stoll(line.substr(0, comma)), line.substr(comma + 1));
  }
  return rows;
}

TEST(SequenceWriter, WritesADatasetThatReadsBackWithMonotonicTimestamps) {
  const std::string dir = test::scratchDir("sim_sequence_basic");
  const SimConfig cfg = smallConfig(2.0);
  const Written w = write(dir, cfg);

  // Camera: 30 Hz over 2 s, first frame one period in → 60 frames, all with depth.
  const auto cam = readImageList(dir + "/cam0/data.csv");
  const auto depth = readImageList(dir + "/depth0/data.csv");
  ASSERT_EQ(cam.size(), 60u);
  EXPECT_EQ(w.summary.frames_written, 60u);
  ASSERT_EQ(depth.size(), cam.size());
  for (size_t k = 0; k < cam.size(); ++k) {
    if (k > 0) {
      EXPECT_GT(cam[k].first, cam[k - 1].first);
    }
    EXPECT_EQ(cam[k].second, std::to_string(cam[k].first) + ".png");
    EXPECT_EQ(depth[k], cam[k]);
    const cv::Mat c = cv::imread(dir + "/cam0/data/" + cam[k].second, cv::IMREAD_UNCHANGED);
    const cv::Mat d = cv::imread(dir + "/depth0/data/" + depth[k].second, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(c.type(), CV_8UC3);
    ASSERT_EQ(d.type(), CV_16UC1);
    ASSERT_EQ(c.size(), cv::Size(160, 120));
    ASSERT_EQ(d.size(), c.size());
    EXPECT_EQ(d.at<uint16_t>(50, 50), 2000);  // 2 m × depth_scale 1000
    EXPECT_EQ(d.at<uint16_t>(50, 0), 0);      // invalid stays 0
  }

  // IMU: 200 Hz from t = 0 to 2 s inclusive; GT at the same stamps and on the spline.
  const std::vector<ImuSample> imu = readEurocImuCsv(dir + "/imu0/data.csv");
  ASSERT_EQ(imu.size(), 401u);
  const Trajectory gt = readTumTrajectory(dir + "/groundtruth.tum");
  ASSERT_EQ(gt.size(), imu.size());
  for (size_t k = 0; k < gt.size(); k += 50) {
    EXPECT_EQ(gt[k].t_ns, imu[k].t_ns);
    EXPECT_TRUE(gt[k].T_w_b.isApprox(w.spline.pose(nsToSeconds(gt[k].t_ns)), 1e-6));
  }
  // The camera frames lie inside the IMU span.
  EXPECT_GE(cam.front().first, imu.front().t_ns);
  EXPECT_LE(cam.back().first, imu.back().t_ns);

  // EuRoC GT: 17 columns, velocity equals the spline's.
  std::ifstream gt_csv(dir + "/state_groundtruth_estimate0/data.csv");
  std::string line;
  std::getline(gt_csv, line);
  EXPECT_EQ(line.rfind("#timestamp", 0), 0u);
  std::getline(gt_csv, line);
  std::stringstream ss(line);
  std::vector<double> v;
  for (std::string item; std::getline(ss, item, ',');) v.push_back(std::stod(item));
  ASSERT_EQ(v.size(), 17u);
  const Eigen::Vector3d v0 = w.spline.velocityWorld(0.0);
  EXPECT_NEAR(v[8], v0.x(), 1e-8);
  EXPECT_NEAR(v[9], v0.y(), 1e-8);
  EXPECT_NEAR(v[10], v0.z(), 1e-8);

  // Calibration: loadVinsConfig reads the rig back.
  const SensorCalibration cal = loadVinsConfig(dir + "/calibration.yaml");
  EXPECT_EQ(cal.camera.width(), 160);
  EXPECT_DOUBLE_EQ(cal.camera.fx(), 115.0);
  EXPECT_TRUE(cal.T_b_c.isApprox(cfg.camera.T_b_c(), 1e-12));
  EXPECT_DOUBLE_EQ(cal.depth.depth_scale, 1000.0);
  EXPECT_DOUBLE_EQ(cal.imu_noise.gyro_noise_density, cfg.imu.noise.gyro_noise_density);
  EXPECT_DOUBLE_EQ(cal.td_s, 0.0);

  // Metadata: readable, holds the seed and the config sections.
  cv::FileStorage meta(dir + "/metadata.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(meta.isOpened());
  EXPECT_EQ(static_cast<std::string>(meta["config"]["seed"]), "5");
  EXPECT_EQ(static_cast<std::string>(meta["source"]), "builtin handheld_loop");
  EXPECT_EQ(static_cast<int>(meta["frames_written"]), 60);
  EXPECT_TRUE(meta["config"]["render"].isMap());
  EXPECT_TRUE(meta["config"]["scene"].isMap());
}

TEST(SequenceWriter, TheProjectDatasetReaderStreamsTheWrittenSequence) {
  // The writer and the project's reader (io/dataset_factory.h) agree on the format, including
  // a depth outage (a cam0 row without a depth0 row → a frame without depth).
  SimConfig cfg = smallConfig(1.0);
  cfg.sequence.depth_outages = {{0.5, 0.6}};
  const std::string dir = test::scratchDir("sim_sequence_reader");
  const Written w = write(dir, cfg);
  DatasetOpenOptions o;
  o.trim_imu_after_last_frame = false;
  const auto reader = openDataset(dir, o);
  ASSERT_NE(reader->calibration(), nullptr);
  EXPECT_DOUBLE_EQ(reader->calibration()->camera.fx(), 115.0);
  SensorEvent e;
  size_t frames = 0;
  size_t without_depth = 0;
  size_t imu = 0;
  int64_t last = -1;
  while (reader->next(&e)) {
    const int64_t t = e.kind == SensorEvent::Kind::imu ? e.imu.t_ns : e.frame.t_ns;
    EXPECT_GE(t, last);
    last = t;
    if (e.kind == SensorEvent::Kind::imu) {
      ++imu;
      continue;
    }
    ++frames;
    ASSERT_EQ(e.frame.image.type(), CV_8UC3);
    if (!e.frame.hasDepth()) {
      ++without_depth;
      continue;
    }
    EXPECT_FLOAT_EQ(e.frame.depth.at<float>(10, 10), 2.0f);
  }
  EXPECT_EQ(frames, w.summary.frames_written);
  EXPECT_EQ(without_depth, w.summary.depth_frames_missing);
  EXPECT_GT(without_depth, 0u);
  EXPECT_EQ(imu, w.summary.imu_samples);
  const auto gt = reader->groundTruth();
  ASSERT_TRUE(gt.has_value());
  EXPECT_EQ(gt->size(), w.summary.imu_samples);
}

TEST(SequenceWriter, SameSeedGivesIdenticalFilesAndAnotherSeedDoesNot) {
  SimConfig cfg = smallConfig(1.0);
  cfg.sequence.frame_drop_probability = 0.1;
  const std::string a = test::scratchDir("sim_sequence_det_a");
  const std::string b = test::scratchDir("sim_sequence_det_b");
  const std::string c = test::scratchDir("sim_sequence_det_c");
  write(a, cfg);
  write(b, cfg);
  cfg.seed = 6;
  write(c, cfg);
  size_t compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(fs::path(b) / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(fs::path(b) / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 40u);
  EXPECT_NE(slurp(fs::path(a) / "imu0/data.csv"), slurp(fs::path(c) / "imu0/data.csv"));
}

TEST(SequenceWriter, FrameDropsAndDepthOutagesAppearAsConfigured) {
  SimConfig cfg = smallConfig(20.0);
  cfg.sequence.frame_drop_probability = 0.05;
  cfg.sequence.max_drop_burst = 4;
  cfg.sequence.depth_outages = {{2.0, 3.0}, {10.0, 10.5}};
  const std::string dir = test::scratchDir("sim_sequence_drops");
  const Written w = write(dir, cfg);
  const auto cam = readImageList(dir + "/cam0/data.csv");
  const auto depth = readImageList(dir + "/depth0/data.csv");
  const SequenceSummary& s = w.summary;
  EXPECT_EQ(s.frames_scheduled, 600u);
  EXPECT_EQ(cam.size() + s.frames_dropped, s.frames_scheduled);
  // Bursts start with p = 0.05 per frame outside a burst and last 1–4 frames (mean 2.5): the
  // stationary dropped share is 2.5p / (1 + 1.5p) ≈ 11.6 %; over 600 frames (≈ 28 bursts) its
  // std is about 2.5 points, so [4 %, 20 %] fails only on a wrong mechanism.
  const double share = static_cast<double>(s.frames_dropped) / static_cast<double>(s.frames_scheduled);
  EXPECT_GT(share, 0.04);
  EXPECT_LT(share, 0.20);
  std::set<int64_t> listed;
  for (const auto& r : cam) listed.insert(r.first);
  for (int64_t t : s.dropped_stamps_ns) EXPECT_EQ(listed.count(t), 0u) << t;
  // A burst of more than one frame occurred (max_drop_burst > 1 has an effect).
  bool consecutive = false;
  for (size_t k = 1; k < s.dropped_stamps_ns.size(); ++k) {
    consecutive |= (s.dropped_stamps_ns[k] - s.dropped_stamps_ns[k - 1]) < secondsToNs(1.5 / 30.0);
  }
  EXPECT_TRUE(consecutive);
  // Depth rows are missing exactly for the written frames inside the outages (td = 0, so the
  // stamp is the true time).
  std::set<int64_t> with_depth;
  for (const auto& r : depth) with_depth.insert(r.first);
  size_t missing = 0;
  for (const auto& r : cam) {
    const double t = nsToSeconds(r.first);
    const bool in_outage = (t >= 2.0 && t <= 3.0) || (t >= 10.0 && t <= 10.5);
    EXPECT_EQ(with_depth.count(r.first) == 0, in_outage) << "t = " << t;
    missing += in_outage ? 1 : 0;
    if (in_outage) {
      EXPECT_FALSE(fs::exists(dir + "/depth0/data/" + r.second));
    }
  }
  EXPECT_EQ(missing, s.depth_frames_missing);
  EXPECT_GT(missing, 30u);  // 1.5 s of outages at 30 Hz minus drops
}

TEST(SequenceWriter, TimeOffsetShiftsTheFrameStampsAndCanBeReported) {
  SimConfig cfg = smallConfig(1.0);
  cfg.sequence.time_offset_s = 0.012;
  cfg.sequence.calibration_reports_true_td = true;
  const std::string dir = test::scratchDir("sim_sequence_td");
  write(dir, cfg);
  const auto cam = readImageList(dir + "/cam0/data.csv");
  ASSERT_FALSE(cam.empty());
  // Frame f is exposed at (f + 1)/30 s on the IMU clock and stamped 12 ms earlier.
  EXPECT_EQ(cam.front().first, secondsToNs(1.0 / 30.0 - 0.012));
  EXPECT_DOUBLE_EQ(loadVinsConfig(dir + "/calibration.yaml").td_s, 0.012);
  cv::FileStorage meta(dir + "/metadata.yaml", cv::FileStorage::READ);
  EXPECT_DOUBLE_EQ(static_cast<double>(meta["true_time_offset_s"]), 0.012);
}

TEST(SequenceWriter, InvertedGUnitsScaleTheAccelerometerColumns) {
  SimConfig cfg = smallConfig(0.5);
  const std::string a = test::scratchDir("sim_sequence_si");
  const std::string b = test::scratchDir("sim_sequence_g");
  write(a, cfg);
  cfg.sequence.accel_in_inverted_g = true;
  write(b, cfg);
  const auto si = readEurocImuCsv(a + "/imu0/data.csv");
  const auto g = readEurocImuCsv(b + "/imu0/data.csv");
  ASSERT_EQ(si.size(), g.size());
  for (size_t k = 0; k < si.size(); k += 20) {
    EXPECT_LT((g[k].accel + si[k].accel / 9.8).norm(), 1e-12);
    EXPECT_EQ(g[k].gyro, si[k].gyro);
  }
  // The dataset reader converts back to m/s² from calibration.yaml's imu_accel_unit.
  const auto reader = openDataset(b);
  ASSERT_NEAR(reader->calibration()->accel_scale, -9.8, 1e-12);
  SensorEvent ev;
  size_t k = 0;
  while (reader->next(&ev) && k < si.size()) {
    if (ev.kind != SensorEvent::Kind::imu) continue;
    EXPECT_LT((ev.imu.accel - si[k].accel).norm(), 1e-9) << k;
    ++k;
  }
  EXPECT_GT(k, 50u);
}

TEST(SequenceWriter, RendersTheSceneIntoTheDataset) {
  // The real ray caster on a tiny camera: colour has texture, depth is valid and in range.
  SimConfig cfg = smallConfig(0.2);
  const Se3Spline spline = makeBuiltinTrajectory(cfg.builtin, cfg.sequence.duration_s);
  std::vector<Transform> poses;
  for (double t = 0.0; t <= 0.2; t += 0.1) poses.push_back(spline.pose(t) * cfg.camera.T_b_c());
  cfg.scene.use_photographs = false;  // procedural textures: no dependency on installed photos
  const Scene scene = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), cfg.scene, cfg.seed);
  const RgbdRenderer renderer(scene, cfg.camera.camera(), cfg.camera.depth, cfg.render);
  const SceneFrameRenderer frame_renderer(renderer);
  SequenceSource src;
  src.spline_w_b = &spline;
  src.has_target = true;
  src.target = scene.target();
  const std::string dir = test::scratchDir("sim_sequence_render");
  const SequenceSummary s = writeSequence(dir, cfg, src, frame_renderer);
  ASSERT_EQ(s.frames_written, 6u);
  const auto cam = readImageList(dir + "/cam0/data.csv");
  const cv::Mat c = cv::imread(dir + "/cam0/data/" + cam.back().second, cv::IMREAD_UNCHANGED);
  const cv::Mat d = cv::imread(dir + "/depth0/data/" + cam.back().second, cv::IMREAD_UNCHANGED);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(c, mean, stddev);
  EXPECT_GT(stddev[0], 5.0);  // not a flat image
  const double valid = static_cast<double>(cv::countNonZero(d)) / static_cast<double>(d.total());
  EXPECT_GT(valid, 0.3);
  double lo = 0.0;
  double hi = 0.0;
  cv::minMaxLoc(d, &lo, &hi, nullptr, nullptr, d > 0);
  EXPECT_GE(lo, 300.0);   // 0.3 m
  EXPECT_LE(hi, 5000.0);  // 5 m
  cv::FileStorage meta(dir + "/metadata.yaml", cv::FileStorage::READ);
  EXPECT_EQ(static_cast<std::string>(meta["target"]["name"]), scene.target().name);
}

TEST(SequenceWriter, WritesTheSameFilesWithOneOrSeveralRenderThreads) {
  // The real ray caster, rendered one frame at a time and four at a time: every image and list
  // must match byte for byte (each frame has its own seed; the writer keeps the order).
  SimConfig cfg = smallConfig(0.5);
  const Se3Spline spline = makeBuiltinTrajectory(cfg.builtin, cfg.sequence.duration_s);
  std::vector<Transform> poses;
  for (double t = 0.0; t <= 0.5; t += 0.1) poses.push_back(spline.pose(t) * cfg.camera.T_b_c());
  cfg.scene.use_photographs = false;
  cfg.sequence.frame_drop_probability = 0.2;
  const Scene scene = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), cfg.scene, cfg.seed);
  const RgbdRenderer renderer(scene, cfg.camera.camera(), cfg.camera.depth, cfg.render);
  const SceneFrameRenderer frame_renderer(renderer);
  SequenceSource src;
  src.spline_w_b = &spline;
  std::vector<std::string> dirs;
  for (const int threads : {1, 4}) {
    cfg.sequence.render_threads = threads;
    dirs.push_back(test::scratchDir("sim_sequence_threads_" + std::to_string(threads)));
    const SequenceSummary s = writeSequence(dirs.back(), cfg, src, frame_renderer);
    EXPECT_GT(s.frames_written, 8u);
    EXPECT_GT(s.frames_dropped, 0u);
  }
  size_t compared = 0;
  for (const char* sub : {"cam0", "depth0"}) {
    for (const auto& e : fs::recursive_directory_iterator(fs::path(dirs[0]) / sub)) {
      if (!e.is_regular_file()) continue;
      const fs::path other = fs::path(dirs[1]) / fs::relative(e.path(), dirs[0]);
      ASSERT_TRUE(fs::exists(other)) << other;
      EXPECT_EQ(slurp(e.path()), slurp(other)) << other;
      ++compared;
    }
  }
  EXPECT_GT(compared, 18u);
}

TEST(SimConfig, LoadsFieldsAndRejectsUnknownOrMalformedOnes) {
  const std::string dir = test::scratchDir("sim_config");
  const std::string good = dir + "/good.yaml";
  test::writeFile(good,
                  "%YAML:1.0\nseed: 42\nbuiltin: figure_eight\ngravity: [ -0.98, -0.05, -0.19 ]\n"
                  "imu: { rate_hz: 400, add_noise: false }\n"
                  "sequence: { time_offset_s: 0.005, depth_outages: [ 1.0, 2.0, 5.0, 6.5 ] }\n"
                  "render: { motion_blur_samples: 4 }\nscene: { blank_walls: 2 }\n");
  SimConfig cfg;
  cfg.loadYaml(good);
  EXPECT_EQ(cfg.seed, 42u);
  EXPECT_EQ(cfg.builtin, "figure_eight");
  EXPECT_TRUE(cfg.gravity_set);
  EXPECT_DOUBLE_EQ(cfg.gravity_dir.x(), -0.98);
  EXPECT_DOUBLE_EQ(cfg.imu.rate_hz, 400.0);
  EXPECT_FALSE(cfg.imu.add_noise);
  ASSERT_EQ(cfg.sequence.depth_outages.size(), 2u);
  EXPECT_DOUBLE_EQ(cfg.sequence.depth_outages[1].end_s, 6.5);
  EXPECT_EQ(cfg.render.motion_blur_samples, 4);
  EXPECT_EQ(cfg.scene.blank_walls, 2);

  // What write() prints, loadYaml() reads back to the same configuration.
  const std::string dumped = dir + "/dumped.yaml";
  {
    cv::FileStorage fs(dumped, cv::FileStorage::WRITE);
    cfg.write(fs);
  }
  SimConfig again;
  again.loadYaml(dumped);
  const std::string redumped = dir + "/redumped.yaml";
  {
    cv::FileStorage fs(redumped, cv::FileStorage::WRITE);
    again.write(fs);
  }
  EXPECT_EQ(slurp(dumped), slurp(redumped));

  const auto expectError = [&](const std::string& text, const std::string& fragment) {
    const std::string path = dir + "/bad.yaml";
    test::writeFile(path, "%YAML:1.0\n" + text);
    SimConfig c;
    try {
      c.loadYaml(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    }
  };
  expectError("imu: { rate_hzz: 100 }\n", "rate_hzz");
  expectError("imu: { rate_hz: fast }\n", "imu.rate_hz");
  expectError("imu: { rate_hz: -5 }\n", "rate_hz");
  expectError("camera: { extrinsic_rotation: [ 1, 0, 0 ] }\n", "extrinsic_rotation");
  expectError("sequence: { depth_outages: [ 3.0, 2.0 ] }\n", "depth_outages");
  expectError("sequence: { frame_drop_probability: 1.5 }\n", "frame_drop_probability");
  expectError("colour: 3\n", "colour");
  expectError("gravity: [ 1, 2 ]\n", "gravity");
  EXPECT_THROW(SimConfig().loadYaml(dir + "/missing.yaml"), ConfigError);
}

}  // namespace
}  // namespace rgbdvio::sim
