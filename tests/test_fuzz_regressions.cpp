// Inputs found by the libFuzzer targets (benchmarks/fuzz/, docs/fuzzing.md) that crashed a
// parser, replayed through the same calls the fuzz targets make (benchmarks/fuzz/fuzz_targets.h):
// each must return or throw rgbdvio::Error naming what was read. Beside the replay, one test
// per kind of input checks the exact error on a minimal input.
#include <rgbdvio/error.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/fault_injection.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/io/yaml_file.h>

#include "../benchmarks/fuzz/fuzz_targets.h"
#include "shared_data.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

namespace rgbdvio {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> savedInputs(const std::string& target) {
  const fs::path dir = fs::path(RGBDVIO_TEST_DATA_DIR) / "fuzz_regressions" / target;
  std::vector<fs::path> files;
  if (fs::is_directory(dir)) {
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
      // timeout-* hang inside OpenCV's YAML parser; checkYamlLayout() refuses them first.
      if (e.is_regular_file() && e.path().extension() != ".md") files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Every saved input of a file-based target, copied to `file_name` in a scratch folder and
// run; every Error must name that file. Returns how many inputs were replayed.
size_t replayFileTarget(const std::string& target, const std::string& file_name,
                        const std::function<fuzz::Outcomes(const std::string&)>& run) {
  const std::string path = test::scratchDir("fuzz_" + target) + "/" + file_name;
  const std::vector<fs::path> inputs = savedInputs(target);
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(input.string());
    fs::copy_file(input, path, fs::copy_options::overwrite_existing);
    fuzz::Outcomes outcomes;
    EXPECT_NO_THROW(outcomes = run(path)) << "an exception other than rgbdvio::Error escaped";
    for (const fuzz::Outcome& o : outcomes) {
      if (o) {
        EXPECT_NE(o->find(path), std::string::npos) << "the error does not name the file: " << *o;
      }
    }
  }
  return inputs.size();
}

TEST(FuzzRegressions, TrajectoryInputsReplay) {
  EXPECT_GE(replayFileTarget("trajectory", "trajectory.txt", fuzz::runTrajectory), 1u);
}

TEST(FuzzRegressions, VinsConfigInputsReplay) {
  EXPECT_GE(replayFileTarget("vins_config", "vins_config.yaml", fuzz::runVinsConfig), 1u);
}

TEST(FuzzRegressions, EurocYamlInputsReplay) {
  EXPECT_GE(replayFileTarget("euroc_yaml", "sensor.yaml", fuzz::runEurocYaml), 1u);
}

TEST(FuzzRegressions, EstimatorOptionsInputsReplay) {
  // validate() reports the field without the file (it checks a struct, not a file).
  const std::string path = test::scratchDir("fuzz_estimator_options") + "/options.yaml";
  const std::vector<fs::path> inputs = savedInputs("estimator_options");
  ASSERT_GE(inputs.size(), 1u);
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(input.string());
    fs::copy_file(input, path, fs::copy_options::overwrite_existing);
    fuzz::Outcomes outcomes;
    EXPECT_NO_THROW(outcomes = fuzz::runEstimatorOptions(path)) << "an exception other than rgbdvio::Error escaped";
    ASSERT_EQ(outcomes.size(), 1u);
    if (outcomes[0] && outcomes[0]->rfind("EstimatorOptions:", 0) != 0) {
      EXPECT_NE(outcomes[0]->find(path), std::string::npos) << *outcomes[0];
    }
  }
}

TEST(FuzzRegressions, FaultPlanInputsReplay) {
  const std::vector<fs::path> inputs = savedInputs("fault_plan");
  ASSERT_GE(inputs.size(), 1u);
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(input.string());
    fuzz::Outcomes outcomes;
    EXPECT_NO_THROW(outcomes = fuzz::runFaultPlan(readBytes(input)));
    ASSERT_EQ(outcomes.size(), 1u);
    if (outcomes[0]) {
      EXPECT_NE(outcomes[0]->find("ault"), std::string::npos) << *outcomes[0];
    }
  }
}

TEST(FuzzRegressions, DatasetInputsReplay) {
  const fs::path base = test::scratchDir("fuzz_dataset");
  fuzz::prepareDatasetFolders(base);
  const std::vector<fs::path> inputs = savedInputs("dataset");
  ASSERT_GE(inputs.size(), 1u);
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(input.string());
    const std::string bytes = readBytes(input);
    fuzz::Outcomes outcomes;
    EXPECT_NO_THROW(outcomes = fuzz::runDataset(base, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
    ASSERT_FALSE(outcomes.empty());
    for (const fuzz::Outcome& o : outcomes) {
      if (o) {
        EXPECT_NE(o->find(base.string()), std::string::npos) << "the error names no dataset file: " << *o;
      }
    }
  }
}

// ---- the fixed bugs, each on a minimal input ---------------------------------------------

template <typename Exception, typename Fn>
std::string messageOf(Fn&& fn) {
  try {
    fn();
  } catch (const Exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return {};
}

// A TUM stamp of more whole seconds than int64 nanoseconds hold would overflow (UB) in the ns
// conversion: a DataError naming the line. The largest representable stamp reads.
TEST(FuzzRegressions, TumStampBeyondInt64NanosecondsIsADataError) {
  const std::string dir = test::scratchDir("fuzz_tum_range");
  const std::string integral = dir + "/integral.tum";
  test::writeFile(integral, "# t x y z qx qy qz qw\n1403715273491214 0 0 0 0 0 0 1\n");
  const std::string msg = messageOf<DataError>([&] { readTrajectory(integral); });
  EXPECT_NE(msg.find(integral + ":2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;

  const std::string fractional = dir + "/fractional.tum";
  test::writeFile(fractional, "14037152731.26214 0.8 2.1 0.9 0 0 0 1\n");
  EXPECT_NE(messageOf<DataError>([&] { readTumTrajectory(fractional); }).find(fractional + ":1"), std::string::npos);

  const std::string edge = dir + "/edge.tum";
  test::writeFile(edge, "-9223372035.5 0 0 0 0 0 0 1\n9223372035.999999999 0 0 0 0 0 0 1\n");
  const Trajectory t = readTumTrajectory(edge);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].t_ns, -9223372035500000000LL);
  EXPECT_EQ(t[1].t_ns, 9223372035999999999LL);
}

// strtoll saturates silently on a stamp beyond int64: "not an integer timestamp".
TEST(FuzzRegressions, VinsCsvStampBeyondInt64IsADataError) {
  const std::string path = test::scratchDir("fuzz_vins_range") + "/traj.csv";
  test::writeFile(path, "99999999999999999999,0,0,0,1,0,0,0\n");
  const std::string msg = messageOf<DataError>([&] { readVinsCsvTrajectory(path); });
  EXPECT_NE(msg.find(path + ":1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an integer timestamp"), std::string::npos) << msg;
}

// seed=-1 / 1e308 would be an out-of-range float-to-uint64 conversion (UB).
TEST(FuzzRegressions, FaultPlanSeedMustBeANonNegativeInteger) {
  for (const char* spec : {"seed=-1", ",,,,,,seed=1e308,,", "seed=2.5", "seed=18446744073709551616"}) {
    SCOPED_TRACE(spec);
    const std::string msg = messageOf<ConfigError>([&] { parseFaultPlan(spec); });
    EXPECT_NE(msg.find("seed="), std::string::npos) << msg;
    EXPECT_NE(msg.find("non-negative integer"), std::string::npos) << msg;
  }
  EXPECT_EQ(parseFaultPlan("seed=0").seed, 0u);
  EXPECT_EQ(parseFaultPlan("drop=1:2,seed=4294967296").seed, 4294967296ull);
}

// OpenCV's YAML parser throws std::length_error on a key-less "  : value" line inside a map;
// each of the three YAML loaders turns it into a ConfigError naming the file.
TEST(FuzzRegressions, YamlParserLengthErrorBecomesAConfigError) {
  const std::string dir = test::scratchDir("fuzz_yaml_length_error");
  const std::string yaml = "%YAML:1.0\ndepth_noise:\n  a: 0.001\n  : c0.003\n";
  const std::string path = dir + "/bad.yaml";
  test::writeFile(path, yaml);
  for (const auto& load : std::vector<std::function<void()>>{
           [&] { loadVinsConfig(path); }, [&] { loadEurocCameraYaml(path); }, [&] { loadEurocImuYaml(path); },
           [&] {
             EstimatorOptions options;
             loadEstimatorOptions(path, &options);
           }}) {
    const std::string msg = messageOf<ConfigError>(load);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
  }
}

// Integers beyond int were converted from double with UB (image size, resolution, int options).
TEST(FuzzRegressions, IntegerFieldsBeyondIntAreConfigErrors) {
  const std::string dir = test::scratchDir("fuzz_int_range");
  const std::string vins = dir + "/vins.yaml";
  test::writeFile(vins, "%YAML:1.0\nimage_width: 1e12\nimage_height: 6\n");
  std::string msg = messageOf<ConfigError>([&] { loadVinsConfig(vins); });
  EXPECT_NE(msg.find("'image_width' must be a positive integer"), std::string::npos) << msg;

  const std::string cam = dir + "/sensor.yaml";
  test::writeFile(cam, "%YAML:1.0\ncamera_model: pinhole\nresolution: [4294967296, 480]\nintrinsics: [1, 1, 1, 1]\n");
  msg = messageOf<ConfigError>([&] { loadEurocCameraYaml(cam); });
  EXPECT_NE(msg.find(cam + ": field 'resolution'"), std::string::npos) << msg;

  const std::string opts = dir + "/options.yaml";
  test::writeFile(opts, "%YAML:1.0\nwindow_size: 1e12\n");
  EstimatorOptions options;
  msg = messageOf<ConfigError>([&] { loadEstimatorOptions(opts, &options); });
  EXPECT_NE(msg.find("window_size"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an integer"), std::string::npos) << msg;
  EXPECT_THROW(setEstimatorOption(&options, "window_size", "-3e9"), ConfigError);
  setEstimatorOption(&options, "window_size", "12");
  EXPECT_EQ(options.window_size, 12);
}

// TUM RGB-D lists and accelerometer.txt: a stamp of 1e300 s would become LLONG_MIN ns and
// overflow the association (UB): a DataError naming the file and line.
TEST(FuzzRegressions, TumRgbdStampOutOfRangeIsADataError) {
  const std::string dir = test::scratchDir("fuzz_tum_rgbd_range");
  const fs::path d(dir);
  fs::create_directories(d / "rgb");
  fs::create_directories(d / "depth");
  test::writeFile(dir + "/rgb.txt", "# rgb\n1e300 rgb/0.png\n");
  test::writeFile(dir + "/depth.txt", "1.0 depth/0.png\n");
  std::string msg = messageOf<DataError>([&] { openDataset(dir); });
  EXPECT_NE(msg.find(dir + "/rgb.txt:2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;

  fuzz::writeBytes(d / "rgb.txt", "1.0 rgb/0.png\n");
  cv::imwrite(dir + "/rgb/0.png", cv::Mat(6, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite(dir + "/depth/0.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(5000)));
  test::writeFile(dir + "/accelerometer.txt", "0.5 0 0 9.8\n-1e19 0 0 9.8\n");
  const std::unique_ptr<DatasetReader> reader = openDataset(dir);
  SensorEvent event;
  ASSERT_TRUE(reader->next(&event));
  EXPECT_EQ(event.kind, SensorEvent::Kind::imu);
  msg = messageOf<DataError>([&] { reader->next(&event); });
  EXPECT_NE(msg.find(dir + "/accelerometer.txt:2"), std::string::npos) << msg;
}

TEST(YamlLayout, RefusesWhatHungOpenCvAndAcceptsRealFiles) {
  const fs::path dir = fs::path(RGBDVIO_TEST_TMP_DIR) / ("yaml_layout_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto check = [&](const std::string& text) {
    const std::string p = (dir / "f.yaml").string();
    std::ofstream(p) << text;
    checkYamlLayout(p);
  };
  // The two shapes the fuzzer found: a line dedented to a level that no block opened.
  EXPECT_THROW(check("%YAML:1.0\nmap:\n  fx: 1.0\n y: 2\n"), ConfigError);
  EXPECT_THROW(check("%YAML:1.0\n   rows: 3\n   cols: 1\n  5, -0.01 ]\n"), ConfigError);
  EXPECT_THROW(check("a:\n\tb: 1\n"), ConfigError);
  EXPECT_THROW(check("a: [1, 2\nb: 3\n"), ConfigError);
  EXPECT_THROW(check("a: 1 ]\n"), ConfigError);
  try {
    check("%YAML:1.0\nmap:\n  fx: 1.0\n y: 2\n");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("f.yaml:4:"), std::string::npos) << e.what();
  }
  // Valid layouts: nested maps, flow sequences over several lines, comments, sequences.
  EXPECT_NO_THROW(
      check("%YAML:1.0\n---\na: 1 # c\nm: !!opencv-matrix\n   rows: 1\n   data: [ 1.,\n       2. ]\n"
            "s:\n  - 1\n  - 2\nn:\n  k:\n    j: 'x # not a comment'\n  l: 2\nz: 0\n"));
  for (const char* rel : {"data/vcu-rvi/structure_core.yaml", "data/euroc-v1_01-clip/cam0/sensor.yaml",
                          "data/euroc-v1_01-clip/imu0/sensor.yaml", "data/euroc-v1_01-clip/body.yaml"}) {
    const fs::path p = fs::path(RGBDVIO_SHARED_DIR) / rel;
    if (fs::exists(p)) {
      EXPECT_NO_THROW(checkYamlLayout(p.string())) << p;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdvio
