// Dataset readers: the project format read back bit for bit, the real EuRoC clip, a TUM RGB-D
// fixture, format detection, and deliberately broken copies that must give a clear DataError.
#include <rgbdvio/error.h>
#include <rgbdvio/io/asl_dataset.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/imu_csv.h>
#include <rgbdvio/io/rosbag_dataset.h>
#include <rgbdvio/io/tum_rgbd_dataset.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "shared_data.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace rgbdvio::test {

struct FixtureContent {
  std::vector<int64_t> frame_t_ns;
  std::vector<cv::Mat> images;     ///< CV_8UC3
  std::vector<cv::Mat> depth_raw;  ///< CV_16UC1, empty where the frame has no depth
  std::vector<ImuSample> imu;
  Trajectory ground_truth;
};

constexpr int kFixtureWidth = 40;
constexpr int kFixtureHeight = 30;

inline std::string fixtureCalibrationYaml(int width, int height, double depth_scale) {
  return "%YAML:1.0\nimage_width: " + std::to_string(width) + "\nimage_height: " + std::to_string(height) +
         "\nprojection_parameters:\n   fx: 30.0\n   fy: 30.0\n   cx: 20.0\n   cy: 15.0\n"
         "extrinsicRotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
         "   data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
         "extrinsicTranslation: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [0.0, 0.0, 0.0]\n"
         "depth_scale: " +
         std::to_string(depth_scale) + "\nacc_n: 0.1\ngyr_n: 0.01\nacc_w: 0.001\ngyr_w: 0.0001\n";
}

/// Writes `frames` frames at 30 Hz with 200 Hz IMU in the project format. Frame `no_depth`
/// (if < frames) has no depth0 row. Camera stamps start on an IMU stamp so that the
/// IMU-first tie rule is exercised.
inline FixtureContent writeProjectFixture(const std::string& dir, int frames, int no_depth = -1) {
  namespace fs = std::filesystem;
  fs::create_directories(dir + "/cam0/data");
  fs::create_directories(dir + "/depth0/data");
  fs::create_directories(dir + "/imu0");
  FixtureContent c;
  cv::RNG rng(12345);
  const int64_t t0 = 1'000'000'000;
  const int64_t frame_dt = 33'333'333;
  std::ofstream cam(dir + "/cam0/data.csv");
  std::ofstream dep(dir + "/depth0/data.csv");
  cam << "#timestamp [ns],filename\n";
  dep << "#timestamp [ns],filename\n";
  for (int i = 0; i < frames; ++i) {
    const int64_t t = t0 + i * frame_dt;
    cv::Mat img(kFixtureHeight, kFixtureWidth, CV_8UC3);
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    cv::Mat d(kFixtureHeight, kFixtureWidth, CV_16UC1);
    rng.fill(d, cv::RNG::UNIFORM, 0, 6000);
    d.at<uint16_t>(0, 0) = 0;  // an invalid pixel
    const std::string name = std::to_string(t) + ".png";
    cv::imwrite(dir + "/cam0/data/" + name, img);
    cam << t << "," << name << "\n";
    if (i != no_depth) {
      cv::imwrite(dir + "/depth0/data/" + name, d);
      dep << t << "," << name << "\n";
    } else {
      d = cv::Mat();
    }
    c.frame_t_ns.push_back(t);
    c.images.push_back(img);
    c.depth_raw.push_back(d);
  }
  // IMU from 20 ms before the first frame to 20 ms after the last, every 5 ms.
  for (int64_t t = t0 - 20'000'000; t <= t0 + (frames - 1) * frame_dt + 20'000'000; t += 5'000'000) {
    ImuSample s;
    s.t_ns = t;
    s.gyro = Eigen::Vector3d(rng.gaussian(0.1), rng.gaussian(0.1), rng.gaussian(0.1));
    s.accel = Eigen::Vector3d(rng.gaussian(1.0), rng.gaussian(1.0), 9.81 + rng.gaussian(1.0));
    c.imu.push_back(s);
  }
  writeEurocImuCsv(dir + "/imu0/data.csv", c.imu);
  for (int i = 0; i < frames; ++i) {
    StampedPose p;
    p.t_ns = c.frame_t_ns[static_cast<size_t>(i)];
    p.T_w_b = Transform(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * i, 0.0, 1.0));
    c.ground_truth.push_back(p);
  }
  writeTumTrajectory(dir + "/groundtruth.tum", c.ground_truth);
  std::ofstream(dir + "/calibration.yaml") << fixtureCalibrationYaml(kFixtureWidth, kFixtureHeight, 1000.0);
  return c;
}

}  // namespace rgbdvio::test

namespace {

using namespace rgbdvio;
using rgbdvio::test::FixtureContent;
using rgbdvio::test::scratchDir;
using rgbdvio::test::writeProjectFixture;
namespace fs = std::filesystem;

/// Reads to the end; a corrupt dataset must end in an exception or in false, never a hang:
/// the loop is bounded far above any fixture's event count.
size_t drain(DatasetReader& reader) {
  SensorEvent ev;
  size_t n = 0;
  while (reader.next(&ev)) {
    if (++n > 1'000'000) ADD_FAILURE() << "reader does not end";
    if (n > 1'000'000) break;
  }
  return n;
}

/// The message of the DataError that `f` throws ("" and a failure when it throws nothing).
template <typename F>
std::string dataErrorOf(F&& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a DataError";
  return {};
}

std::vector<std::string> readLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

void writeLines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const std::string& l : lines) out << l << "\n";
}

TEST(Datasets, ProjectFormatRoundTripIsBitExactAndInterleaved) {
  const std::string dir = scratchDir("datasets_roundtrip");
  const FixtureContent c = writeProjectFixture(dir, 6, /*no_depth=*/3);
  EXPECT_EQ(detectDatasetFormat(dir), DatasetFormat::rgbd_asl);
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  EXPECT_EQ(reader->frameCount(), 6u);
  ASSERT_NE(reader->calibration(), nullptr);
  EXPECT_EQ(reader->calibration()->camera.width(), rgbdvio::test::kFixtureWidth);
  EXPECT_TRUE(reader->contents().colour);
  EXPECT_TRUE(reader->contents().depth);

  SensorEvent ev;
  size_t frame = 0, imu = 0;
  int64_t last_t = INT64_MIN;
  bool last_was_frame = false;
  while (reader->next(&ev)) {
    const int64_t t = ev.kind == SensorEvent::Kind::imu ? ev.imu.t_ns : ev.frame.t_ns;
    ASSERT_GE(t, last_t) << "events out of timestamp order";
    // IMU first on equal stamps: an IMU event never follows a frame with the same stamp.
    if (ev.kind == SensorEvent::Kind::imu && last_was_frame) {
      ASSERT_GT(t, last_t);
    }
    last_t = t;
    last_was_frame = ev.kind == SensorEvent::Kind::frame;
    if (ev.kind == SensorEvent::Kind::imu) {
      ASSERT_LT(imu, c.imu.size());
      // %.17g in the csv round-trips a double exactly.
      EXPECT_EQ(ev.imu.t_ns, c.imu[imu].t_ns);
      EXPECT_EQ(ev.imu.gyro, c.imu[imu].gyro);
      EXPECT_EQ(ev.imu.accel, c.imu[imu].accel);
      ++imu;
      continue;
    }
    ASSERT_LT(frame, c.images.size());
    EXPECT_EQ(ev.frame.t_ns, c.frame_t_ns[frame]);
    ASSERT_EQ(ev.frame.image.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(ev.frame.image, c.images[frame], cv::NORM_INF), 0.0) << "frame " << frame;
    if (frame == 3) {
      EXPECT_FALSE(ev.frame.hasDepth()) << "a missing depth0 row is a depth outage";
    } else {
      ASSERT_TRUE(ev.frame.hasDepth());
      ASSERT_EQ(ev.frame.depth.type(), CV_32FC1);
      cv::Mat expected;
      c.depth_raw[frame].convertTo(expected, CV_64F, 1.0 / 1000.0);
      cv::Mat got;
      ev.frame.depth.convertTo(got, CV_64F);
      // float holds mm/1000 up to 6 m to within half an ulp (< 3e-7 m).
      EXPECT_LT(cv::norm(got, expected, cv::NORM_INF), 1e-6);
      EXPECT_EQ(ev.frame.depth.at<float>(0, 0), 0.0f);
    }
    ++frame;
    EXPECT_EQ(reader->framesRead(), frame);
  }
  EXPECT_EQ(frame, 6u);
  // IMU is trimmed at the last frame's stamp: samples at t ≤ t_last only.
  size_t expected_imu = 0;
  for (const ImuSample& s : c.imu) expected_imu += s.t_ns <= c.frame_t_ns.back() ? 1 : 0;
  EXPECT_EQ(imu, expected_imu);
  EXPECT_LT(expected_imu, c.imu.size());
  const std::optional<Trajectory> gt = reader->groundTruth();
  ASSERT_TRUE(gt.has_value());
  ASSERT_EQ(gt->size(), c.ground_truth.size());
  EXPECT_NEAR((gt->back().T_w_b.translation() - c.ground_truth.back().T_w_b.translation()).norm(), 0.0, 1e-9);
}

TEST(Datasets, EurocGroundTruthCsvIsReadWhenNoTumFileExists) {
  const std::string dir = scratchDir("datasets_gt_csv");
  writeProjectFixture(dir, 2);
  fs::remove(dir + "/groundtruth.tum");
  fs::create_directories(dir + "/state_groundtruth_estimate0");
  // q = (w, x, y, z) = (0, 1, 0, 0): 180° about x. 17 columns as EuRoC writes them.
  rgbdvio::test::writeFile(dir + "/state_groundtruth_estimate0/data.csv",
                           "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,bw_x,bw_y,bw_z,ba_x,ba_y,ba_z\n"
                           "1000000000,1,2,3,0,1,0,0,0.5,0,0,0,0,0,0,0,0\n"
                           "1033333333,1.1,2,3,0,1,0,0,0.5,0,0,0,0,0,0,0,0\n");
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  const std::optional<Trajectory> gt = reader->groundTruth();
  ASSERT_TRUE(gt.has_value());
  ASSERT_EQ(gt->size(), 2u);
  EXPECT_EQ(gt->front().T_w_b.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(std::abs(gt->front().T_w_b.rotation().x()), 1.0, 1e-12);
  EXPECT_EQ(gt->front().v_w_b, Eigen::Vector3d(0.5, 0, 0));
  rgbdvio::test::writeFile(dir + "/state_groundtruth_estimate0/data.csv", "#h\n1000000000,1,2,3,1,0,0\n");
  const std::string msg = dataErrorOf([&] { reader->groundTruth(); });
  EXPECT_NE(msg.find("data.csv:2"), std::string::npos) << msg;
}

TEST(Datasets, UntrimmedImuStreamsToTheEnd) {
  const std::string dir = scratchDir("datasets_untrimmed");
  const FixtureContent c = writeProjectFixture(dir, 3);
  DatasetOpenOptions opt;
  opt.trim_imu_after_last_frame = false;
  std::unique_ptr<DatasetReader> reader = openDataset(dir, opt);
  EXPECT_EQ(drain(*reader), c.imu.size() + 3);
  EXPECT_EQ(reader->imuSamplesRead(), c.imu.size());
}

TEST(Datasets, EurocClipReads95FramesInOrderWithImuBetween) {
  RGBDVIO_REQUIRE_SHARED("data/euroc-v1_01-clip/cam0/data.csv");
  const std::string dir = rgbdvio::test::sharedPath("data/euroc-v1_01-clip");
  EXPECT_EQ(detectDatasetFormat(dir), DatasetFormat::euroc);
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  EXPECT_EQ(reader->frameCount(), 95u);
  ASSERT_NE(reader->calibration(), nullptr);
  EXPECT_EQ(reader->calibration()->camera.width(), 752);
  EXPECT_FALSE(reader->contents().depth);
  SensorEvent ev;
  size_t frames = 0, imu_since_frame = 0, imu_total = 0;
  int64_t last_t = INT64_MIN;
  while (reader->next(&ev)) {
    const int64_t t = ev.kind == SensorEvent::Kind::imu ? ev.imu.t_ns : ev.frame.t_ns;
    ASSERT_GE(t, last_t);
    last_t = t;
    if (ev.kind == SensorEvent::Kind::imu) {
      ++imu_since_frame;
      ++imu_total;
      continue;
    }
    ASSERT_EQ(ev.frame.image.type(), CV_8UC1);
    ASSERT_EQ(ev.frame.image.cols, 752);
    ASSERT_EQ(ev.frame.image.rows, 480);
    EXPECT_FALSE(ev.frame.hasDepth());
    // 200 Hz IMU, 20 Hz camera: 10 samples per frame interval (the first frame shares its
    // stamp with the first IMU sample, so exactly one precedes it).
    if (frames == 0) {
      EXPECT_EQ(imu_since_frame, 1u);
    } else {
      EXPECT_EQ(imu_since_frame, 10u);  // the clip has no IMU drop among these frames
    }
    imu_since_frame = 0;
    ++frames;
  }
  EXPECT_EQ(frames, 95u);
  EXPECT_EQ(reader->skippedFrames(), 0u);
  // Trimmed at the last frame: about 94 intervals × 10 samples, not the file's 29120.
  EXPECT_LT(imu_total, 1000u);
  const std::optional<Trajectory> gt = reader->groundTruth();
  ASSERT_TRUE(gt.has_value());
  EXPECT_GT(gt->size(), 95u);
}

TEST(Datasets, TumRgbdFixtureAssociatesDepthAndExposesAccelerometerOnly) {
  const std::string dir = scratchDir("datasets_tum");
  fs::create_directories(dir + "/rgb");
  fs::create_directories(dir + "/depth");
  cv::RNG rng(7);
  std::ofstream rgb(dir + "/rgb.txt"), dep(dir + "/depth.txt"), acc(dir + "/accelerometer.txt");
  rgb << "# color images\n# timestamp filename\n";
  dep << "# depth maps\n# timestamp filename\n";
  acc << "# accelerometer data\n# timestamp ax ay az\n";
  std::vector<cv::Mat> depth_raw;
  const double t0 = 1305031102.0;
  for (int i = 0; i < 5; ++i) {
    const double t = t0 + i * 0.1;  // 10 Hz: each depth has one rgb image within 40 ms
    char name[64];
    std::snprintf(name, sizeof(name), "%.6f.png", t);
    cv::Mat img(24, 32, CV_8UC3);
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    cv::imwrite(dir + "/rgb/" + name, img);
    rgb << std::fixed;
    rgb.precision(6);
    rgb << t << " rgb/" << name << "\n";
    // Depth 10 ms after each rgb, except frame 2 whose depth is 30 ms late (beyond 20 ms).
    const double td = t + (i == 2 ? 0.030 : 0.010);
    char dname[64];
    std::snprintf(dname, sizeof(dname), "%.6f.png", td);
    cv::Mat d(24, 32, CV_16UC1, cv::Scalar(5000 + 1000 * i));
    cv::imwrite(dir + "/depth/" + dname, d);
    dep << std::fixed;
    dep.precision(6);
    dep << td << " depth/" << dname << "\n";
    depth_raw.push_back(d);
  }
  for (int k = 0; k < 40; ++k) {
    acc << std::fixed;
    acc.precision(6);
    acc << t0 - 0.05 + k * 0.01 << " 0.1 -9.7 0.3\n";
  }
  rgb.close();
  dep.close();
  acc.close();
  rgbdvio::test::writeFile(dir + "/groundtruth.txt",
                           "# timestamp tx ty tz qx qy qz qw\n1305031102.0 1 2 3 0 0 0 1\n"
                           "1305031102.1 1.1 2 3 0 0 0 1\n");
  EXPECT_EQ(detectDatasetFormat(dir), DatasetFormat::tum_rgbd);
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  EXPECT_EQ(reader->calibration(), nullptr) << "TUM carries no calibration";
  EXPECT_FALSE(reader->contents().gyro);
  EXPECT_TRUE(reader->contents().accel);
  EXPECT_NE(reader->description().find("accelerometer only"), std::string::npos) << reader->description();
  SensorEvent ev;
  int frame = 0, imu = 0;
  while (reader->next(&ev)) {
    if (ev.kind == SensorEvent::Kind::imu) {
      EXPECT_TRUE(std::isnan(ev.imu.gyro.x())) << "TUM has no gyroscope: NaN, not a made-up zero";
      EXPECT_DOUBLE_EQ(ev.imu.accel.y(), -9.7);
      ++imu;
      continue;
    }
    if (frame == 2) {
      EXPECT_FALSE(ev.frame.hasDepth()) << "30 ms apart exceeds the 20 ms association tolerance";
    } else {
      ASSERT_TRUE(ev.frame.hasDepth()) << "frame " << frame;
      // 5000 units per metre: raw 5000 + 1000 i → 1 + 0.2 i m (float: 1e-6 m).
      EXPECT_NEAR(ev.frame.depth.at<float>(3, 4), 1.0 + 0.2 * frame, 1e-6);
    }
    ++frame;
  }
  EXPECT_EQ(frame, 5);
  // All 40 accelerometer rows (t0 − 0.05 … t0 + 0.34 s) precede the last frame (t0 + 0.4 s).
  EXPECT_EQ(imu, 40);
  ASSERT_TRUE(reader->groundTruth().has_value());
  EXPECT_EQ(reader->groundTruth()->size(), 2u);

  DatasetOpenOptions wide;
  wide.tum_max_association_s = 0.04;
  std::unique_ptr<DatasetReader> r2 = openDataset(dir, wide);
  int with_depth = 0;
  while (r2->next(&ev)) with_depth += ev.kind == SensorEvent::Kind::frame && ev.frame.hasDepth() ? 1 : 0;
  EXPECT_EQ(with_depth, 5) << "with 40 ms every rgb image finds its depth";
}

TEST(Datasets, DetectionRejectsEmptyFolderMissingPathAndPlainFile) {
  const std::string dir = scratchDir("datasets_empty");
  EXPECT_NE(dataErrorOf([&] { openDataset(dir); }).find("unknown dataset layout"), std::string::npos);
  EXPECT_NE(dataErrorOf([&] { openDataset(dir + "/nope"); }).find("does not exist"), std::string::npos);
  rgbdvio::test::writeFile(dir + "/x.txt", "hello");
  EXPECT_NE(dataErrorOf([&] { openDataset(dir + "/x.txt"); }).find("not a .bag"), std::string::npos);
}

TEST(Datasets, BagWithoutRosbagSupportSaysHowToEnable) {
  if (rosbagSupportAvailable()) GTEST_SKIP() << "built with ROS bag support; see test_rosbag_dataset";
  const std::string dir = scratchDir("datasets_nobag");
  rgbdvio::test::writeFile(dir + "/a.bag", "#ROSBAG V2.0\n");
  const std::string msg = dataErrorOf([&] { openDataset(dir + "/a.bag"); });
  EXPECT_NE(msg.find("without ROS bag support"), std::string::npos) << msg;
  EXPECT_NE(msg.find("librosbag-storage-dev"), std::string::npos) << msg;
}

TEST(Datasets, OptionsValidateRejectsNonPositiveTolerances) {
  DatasetOpenOptions opt;
  EXPECT_NO_THROW(opt.validate());
  opt.tum_max_association_s = 0.0;
  EXPECT_THROW(opt.validate(), ConfigError);
  opt = DatasetOpenOptions{};
  opt.bag_reorder_window_s = 0.001;  // below the association tolerance
  EXPECT_THROW(opt.validate(), ConfigError);
}

// ---- corrupt copies -------------------------------------------------------------------

TEST(CorruptDatasets, TruncatedPngNamesTheFile) {
  const std::string dir = scratchDir("corrupt_truncated");
  const FixtureContent c = writeProjectFixture(dir, 4);
  const std::string victim = dir + "/cam0/data/" + std::to_string(c.frame_t_ns[2]) + ".png";
  fs::resize_file(victim, fs::file_size(victim) / 2);
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  const std::string msg = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg.find(victim), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot decode"), std::string::npos) << msg;

  DatasetOpenOptions skip;
  skip.bad_image_policy = BadImagePolicy::skip;
  std::unique_ptr<DatasetReader> lenient = openDataset(dir, skip);
  drain(*lenient);
  EXPECT_EQ(lenient->framesRead(), 3u);
  EXPECT_EQ(lenient->skippedFrames(), 1u);
  ASSERT_EQ(lenient->warnings().size(), 1u);
  EXPECT_NE(lenient->warnings()[0].find(victim), std::string::npos);
}

TEST(CorruptDatasets, DeletedImageNamesTheCsvLine) {
  const std::string dir = scratchDir("corrupt_deleted");
  const FixtureContent c = writeProjectFixture(dir, 4);
  fs::remove(dir + "/cam0/data/" + std::to_string(c.frame_t_ns[1]) + ".png");
  // Header is line 1, frame 1 is line 3.
  const std::string msg = dataErrorOf([&] { openDataset(dir); });
  EXPECT_NE(msg.find("cam0/data.csv:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;

  DatasetOpenOptions skip;
  skip.bad_image_policy = BadImagePolicy::skip;
  std::unique_ptr<DatasetReader> lenient = openDataset(dir, skip);
  EXPECT_EQ(lenient->frameCount(), 4u) << "frameCount counts what the index lists";
  drain(*lenient);
  EXPECT_EQ(lenient->framesRead(), 3u);
  EXPECT_EQ(lenient->skippedFrames(), 1u);
}

TEST(CorruptDatasets, SwappedCsvRowsAreNonMonotonic) {
  const std::string dir = scratchDir("corrupt_swapped");
  writeProjectFixture(dir, 4);
  std::vector<std::string> lines = readLines(dir + "/cam0/data.csv");
  std::swap(lines[2], lines[3]);
  writeLines(dir + "/cam0/data.csv", lines);
  const std::string msg = dataErrorOf([&] { openDataset(dir); });
  EXPECT_NE(msg.find("cam0/data.csv:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not after the previous"), std::string::npos) << msg;
}

TEST(CorruptDatasets, SwappedImuRowsFailAtTheLine) {
  const std::string dir = scratchDir("corrupt_swapped_imu");
  writeProjectFixture(dir, 3);
  std::vector<std::string> lines = readLines(dir + "/imu0/data.csv");
  std::swap(lines[5], lines[6]);
  writeLines(dir + "/imu0/data.csv", lines);
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  const std::string msg = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg.find("imu0/data.csv:7"), std::string::npos) << msg;
}

TEST(CorruptDatasets, CutCsvRowNamesTheLine) {
  const std::string dir = scratchDir("corrupt_cut");
  writeProjectFixture(dir, 4);
  std::vector<std::string> lines = readLines(dir + "/depth0/data.csv");
  lines[4] = lines[4].substr(0, 7);  // "1100000" — no comma, no filename
  writeLines(dir + "/depth0/data.csv", lines);
  const std::string msg = dataErrorOf([&] { openDataset(dir); });
  EXPECT_NE(msg.find("depth0/data.csv:5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 2 comma-separated fields"), std::string::npos) << msg;

  const std::string dir2 = scratchDir("corrupt_cut_imu");
  writeProjectFixture(dir2, 3);
  lines = readLines(dir2 + "/imu0/data.csv");
  lines[3] = lines[3].substr(0, lines[3].size() / 2);
  lines[3] = lines[3].substr(0, lines[3].rfind(','));
  writeLines(dir2 + "/imu0/data.csv", lines);
  std::unique_ptr<DatasetReader> reader = openDataset(dir2);
  const std::string msg2 = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg2.find("imu0/data.csv:4"), std::string::npos) << msg2;
}

TEST(CorruptDatasets, TextInImuCsvNamesTheLine) {
  const std::string dir = scratchDir("corrupt_text_imu");
  writeProjectFixture(dir, 3);
  std::vector<std::string> lines = readLines(dir + "/imu0/data.csv");
  lines[8] = "this is not an IMU sample";
  writeLines(dir + "/imu0/data.csv", lines);
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  const std::string msg = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg.find("imu0/data.csv:9"), std::string::npos) << msg;

  lines[8] = "1000000000,0.1,0.2,abc,0.4,0.5,0.6";
  writeLines(dir + "/imu0/data.csv", lines);
  reader = openDataset(dir);
  const std::string msg2 = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg2.find("imu0/data.csv:9"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find("'abc'"), std::string::npos) << msg2;
}

TEST(CorruptDatasets, EightBitDepthIsRejectedAsWrongType) {
  const std::string dir = scratchDir("corrupt_depth8");
  const FixtureContent c = writeProjectFixture(dir, 3);
  const std::string victim = dir + "/depth0/data/" + std::to_string(c.frame_t_ns[1]) + ".png";
  cv::imwrite(victim, cv::Mat(rgbdvio::test::kFixtureHeight, rgbdvio::test::kFixtureWidth, CV_8UC1, cv::Scalar(9)));
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  const std::string msg = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg.find(victim), std::string::npos) << msg;
  EXPECT_NE(msg.find("16-bit single-channel"), std::string::npos) << msg;

  DatasetOpenOptions skip;
  skip.bad_image_policy = BadImagePolicy::skip;
  reader = openDataset(dir, skip);
  SensorEvent ev;
  int frames = 0, with_depth = 0;
  while (reader->next(&ev)) {
    if (ev.kind != SensorEvent::Kind::frame) continue;
    ++frames;
    with_depth += ev.frame.hasDepth() ? 1 : 0;
  }
  EXPECT_EQ(frames, 3) << "under skip a bad depth drops the depth, not the frame";
  EXPECT_EQ(with_depth, 2);
  EXPECT_EQ(reader->skippedDepth(), 1u);
}

TEST(CorruptDatasets, MisSizedImagesAreRejected) {
  const std::string dir = scratchDir("corrupt_size");
  const FixtureContent c = writeProjectFixture(dir, 3);
  const std::string img = dir + "/cam0/data/" + std::to_string(c.frame_t_ns[0]) + ".png";
  cv::imwrite(img, cv::Mat(10, 12, CV_8UC3, cv::Scalar(1, 2, 3)));
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  std::string msg = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg.find(img), std::string::npos) << msg;
  EXPECT_NE(msg.find("12x10, expected 40x30"), std::string::npos) << msg;

  const std::string dir2 = scratchDir("corrupt_depth_size");
  const FixtureContent c2 = writeProjectFixture(dir2, 3);
  const std::string dimg = dir2 + "/depth0/data/" + std::to_string(c2.frame_t_ns[2]) + ".png";
  cv::imwrite(dimg, cv::Mat(30, 20, CV_16UC1, cv::Scalar(1000)));
  reader = openDataset(dir2);
  msg = dataErrorOf([&] { drain(*reader); });
  EXPECT_NE(msg.find(dimg), std::string::npos) << msg;
  EXPECT_NE(msg.find("aligned"), std::string::npos) << msg;
}

TEST(CorruptDatasets, MissingFilesAndFoldersAreNamed) {
  const std::string dir = scratchDir("corrupt_missing");
  writeProjectFixture(dir, 2);
  fs::remove(dir + "/calibration.yaml");
  EXPECT_NE(dataErrorOf([&] { openDataset(dir); }).find("calibration.yaml"), std::string::npos);

  const std::string dir2 = scratchDir("corrupt_missing_imu");
  writeProjectFixture(dir2, 2);
  fs::remove(dir2 + "/imu0/data.csv");
  EXPECT_NE(dataErrorOf([&] { openDataset(dir2); }).find("imu0/data.csv"), std::string::npos);

  const std::string dir3 = scratchDir("corrupt_missing_cam");
  writeProjectFixture(dir3, 2);
  fs::remove_all(dir3 + "/cam0/data");
  EXPECT_NE(dataErrorOf([&] { openDataset(dir3); }).find("does not exist"), std::string::npos);

  const std::string dir4 = scratchDir("corrupt_empty_csv");
  writeProjectFixture(dir4, 2);
  rgbdvio::test::writeFile(dir4 + "/cam0/data.csv", "");
  std::unique_ptr<DatasetReader> reader = openDataset(dir4);
  EXPECT_EQ(reader->frameCount(), 0u);
  drain(*reader);  // an empty index ends at once
  EXPECT_EQ(reader->framesRead(), 0u);
}

TEST(CorruptDatasets, TumListsAndAccelerometerErrorsNameTheLine) {
  const std::string dir = scratchDir("corrupt_tum");
  fs::create_directories(dir + "/rgb");
  cv::imwrite(dir + "/rgb/a.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  rgbdvio::test::writeFile(dir + "/rgb.txt", "# c\n1.0 rgb/a.png\n0.5 rgb/a.png\n");
  rgbdvio::test::writeFile(dir + "/depth.txt", "# d\n");
  EXPECT_NE(dataErrorOf([&] { openDataset(dir); }).find("rgb.txt:3"), std::string::npos);
  rgbdvio::test::writeFile(dir + "/rgb.txt", "1.0 rgb/a.png\n");
  rgbdvio::test::writeFile(dir + "/accelerometer.txt", "0.5 1 2\n");
  std::unique_ptr<DatasetReader> reader = openDataset(dir);
  EXPECT_NE(dataErrorOf([&] { drain(*reader); }).find("accelerometer.txt:1"), std::string::npos);
}

}  // namespace
