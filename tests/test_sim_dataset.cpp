// The in-memory simulated dataset against the same configuration written to disk and read back:
// the same events in the same order, the same images, the same calibration and ground truth.
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/sim/simulate.h>
#include <rgbdvio/sim/simulated_dataset.h>

#include "shared_data.h"
#include "sim_test_config.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <vector>

namespace rgbdvio::sim {
namespace {

SimConfig smallSceneConfig() {
  SimConfig cfg = test::smallSimConfig(2.0, 11);
  cfg.sequence.time_offset_s = 0.012;
  cfg.sequence.frame_drop_probability = 0.1;
  cfg.sequence.max_drop_burst = 3;
  cfg.sequence.depth_outages = {{0.5, 0.8}};
  cfg.scene.use_photographs = false;  // procedural textures: no dependency on installed photos
  return cfg;
}

std::vector<SensorEvent> drain(DatasetReader* reader) {
  std::vector<SensorEvent> out;
  SensorEvent e;
  while (reader->next(&e)) out.push_back(e);
  return out;
}

TEST(SimulatedDataset, StreamsTheEventsOfTheSameSequenceWrittenAndReadBack) {
  const SimConfig cfg = smallSceneConfig();
  const std::string dir = test::scratchDir("sim_dataset_vs_disk");
  const SimulationRun run = simulateSequence(cfg, dir);
  ASSERT_GT(run.summary.frames_dropped, 0u);
  ASSERT_GT(run.summary.depth_frames_missing, 0u);
  DatasetOpenOptions o;
  o.trim_imu_after_last_frame = false;
  const auto disk = openDataset(dir, o);
  SimulatedDataset mem(cfg);
  EXPECT_EQ(mem.frameCount(), disk->frameCount());

  const std::vector<SensorEvent> a = drain(disk.get());
  const std::vector<SensorEvent> b = drain(&mem);
  ASSERT_EQ(a.size(), b.size());
  size_t frames = 0, without_depth = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].kind, b[k].kind) << "event " << k;
    if (a[k].kind == SensorEvent::Kind::imu) {
      ASSERT_EQ(a[k].imu.t_ns, b[k].imu.t_ns) << "event " << k;
      // The csv keeps 9 significant digits.
      EXPECT_LT((a[k].imu.gyro - b[k].imu.gyro).norm(), 1e-7) << "event " << k;
      EXPECT_LT((a[k].imu.accel - b[k].imu.accel).norm(), 1e-6) << "event " << k;
      continue;
    }
    ++frames;
    const RgbdFrame& fa = a[k].frame;
    const RgbdFrame& fb = b[k].frame;
    ASSERT_EQ(fa.t_ns, fb.t_ns) << "event " << k;
    ASSERT_EQ(fa.image.size(), fb.image.size());
    ASSERT_EQ(fa.image.type(), fb.image.type());
    EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0) << "frame at " << fa.t_ns;
    ASSERT_EQ(fa.hasDepth(), fb.hasDepth()) << "frame at " << fa.t_ns;
    if (!fa.hasDepth()) {
      ++without_depth;
      continue;
    }
    ASSERT_EQ(fb.depth.type(), CV_32FC1);
    EXPECT_EQ(cv::norm(fa.depth, fb.depth, cv::NORM_INF), 0.0) << "frame at " << fa.t_ns;
  }
  EXPECT_EQ(frames, run.summary.frames_written);
  EXPECT_EQ(without_depth, run.summary.depth_frames_missing);
  EXPECT_EQ(mem.framesRead(), frames);

  const SensorCalibration* ca = disk->calibration();
  const SensorCalibration* cb = mem.calibration();
  ASSERT_NE(ca, nullptr);
  ASSERT_NE(cb, nullptr);
  EXPECT_NEAR(ca->camera.fx(), cb->camera.fx(), 1e-9);
  EXPECT_NEAR(ca->camera.cy(), cb->camera.cy(), 1e-9);
  EXPECT_LT((ca->T_b_c.translation() - cb->T_b_c.translation()).norm(), 1e-9);
  EXPECT_LT(ca->T_b_c.rotation().angularDistance(cb->T_b_c.rotation()), 1e-9);
  EXPECT_NEAR(ca->imu_noise.gyro_noise_density, cb->imu_noise.gyro_noise_density, 1e-12);
  EXPECT_NEAR(ca->depth.depth_scale, cb->depth.depth_scale, 1e-12);
  EXPECT_NEAR(ca->td_s, cb->td_s, 1e-12);

  const auto ga = disk->groundTruth();
  const auto gb = mem.groundTruth();
  ASSERT_TRUE(ga.has_value());
  ASSERT_TRUE(gb.has_value());
  ASSERT_EQ(ga->size(), gb->size());
  for (size_t k = 0; k < ga->size(); ++k) {
    ASSERT_EQ((*ga)[k].t_ns, (*gb)[k].t_ns);
    EXPECT_LT(((*ga)[k].T_w_b.translation() - (*gb)[k].T_w_b.translation()).norm(), 1e-6);
    EXPECT_LT((*ga)[k].T_w_b.rotation().angularDistance((*gb)[k].T_w_b.rotation()), 1e-6);
  }
}

TEST(SimulatedDataset, RejectsAnInvalidConfigurationNamingTheField) {
  SimConfig cfg = smallSceneConfig();
  cfg.sequence.max_drop_burst = 0;
  try {
    SimulatedDataset d(cfg);
    FAIL() << "an invalid config was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_drop_burst"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rgbdvio::sim
