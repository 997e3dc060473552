// The library's main loop as a user writes it: open a dataset, feed its IMU samples and RGB-D
// frames to rgbdvio::Estimator in time order, keep the poses, and score them against the
// dataset's ground truth. README.md shows the part between the "readme-example" markers (a test
// checks that it is a copy). Usage: rgbdvio_quickstart DATASET_FOLDER [ESTIMATE.tum]
#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/trajectory_io.h>

#include <iostream>
#include <memory>
#include <optional>
#include <string>

namespace {

int run(const std::string& dataset_path, const std::string& estimate_path) {
  // [readme-example]
  using namespace rgbdvio;
  std::unique_ptr<DatasetReader> dataset = openDataset(dataset_path);  // format from the folder
  const SensorCalibration* cal = dataset->calibration();
  if (cal == nullptr) throw ConfigError(dataset_path + ": no calibration in the dataset");
  Estimator estimator(cal->camera, cal->T_b_c, EstimatorOptions::fromCalibration(*cal));

  Trajectory estimate;  // body poses T_w_b, one per frame once initialized
  SensorEvent event;
  while (dataset->next(&event)) {  // IMU samples and frames in time order
    if (event.kind == SensorEvent::Kind::imu) {
      estimator.addImu(event.imu);  // returns the IMU-rate state once initialized
      continue;
    }
    const EstimatorResult result = estimator.addFrame(event.frame);
    if (result.has_pose) estimate.push_back({result.t_ns, result.state.T_w_b()});
  }
  const std::optional<Trajectory> gt = dataset->groundTruth();
  if (gt) {
    const EvaluationResult score = evaluateTrajectory(*gt, estimate);  // SE(3) alignment, 20 ms
    std::cout << "ATE rmse " << score.ate.position_m.rmse << " m over " << score.ate.matched << " poses\n";
  }
  // [readme-example]
  std::cout << "frames " << estimator.stats().frames << ", keyframes " << estimator.stats().keyframes << ", resets "
            << estimator.stats().resets << ", poses " << estimate.size() << "\n";
  if (!estimate_path.empty()) writeTumTrajectory(estimate_path, estimate);
  return estimate.empty() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: rgbdvio_quickstart DATASET_FOLDER [ESTIMATE.tum]\n";
    return 2;
  }
  try {
    return run(argv[1], argc == 3 ? argv[2] : "");
  } catch (const rgbdvio::Error& e) {
    std::cerr << "rgbdvio_quickstart: " << e.what() << "\n";
    return 1;
  }
}
