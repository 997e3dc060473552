// What a whole run over a dataset shares between its front doors (rgbdvio_run, the Python
// module): the estimator's options from a calibration and the run's settings, and the rule
// that turns the per-frame results into the trajectory a run writes.
#pragma once

#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/trajectory_io.h>

#include <optional>
#include <string>
#include <vector>

namespace rgbdvio {

/// The settings of one run, in the order they are applied on top of the calibration's options.
struct EstimatorRunSettings {
  EstimatorMode mode = EstimatorMode::rgbdvio;
  /// Set: turns the estimate on or off; unset: the option's default (EstimatorOptions).
  std::optional<bool> estimate_td;
  std::optional<bool> estimate_extrinsic;
  std::optional<bool> estimate_depth_scale;
  int num_threads = 1;
  /// YAML of `name: value` options (loadEstimatorOptions); empty: none.
  std::string options_file;
  /// `name=value` assignments (setEstimatorOptionAssignment), after the file.
  std::vector<std::string> option_assignments;
};

/// EstimatorOptions::fromCalibration, then the settings above in their order, validated.
/// Throws ConfigError naming the option, the file or the field.
EstimatorOptions estimatorOptionsForRun(const SensorCalibration& calibration, const EstimatorRunSettings& settings);

/// Appends the pose of `result` to `trajectory` when it has one and its stamp is later than the
/// last pose's (a run's trajectory has strictly increasing stamps). Returns whether it did.
bool appendPose(Trajectory* trajectory, const EstimatorResult& result);

}  // namespace rgbdvio
