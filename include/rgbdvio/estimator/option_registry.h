// Every tunable number of EstimatorOptions by a dotted name ("window_size",
// "tracker.max_features", "keyframes.min_parallax_px"), so programs can set them from the
// command line or a YAML file without one parser per field.
#pragma once

#include <rgbdvio/estimator/estimator_options.h>

#include <string>
#include <vector>

namespace rgbdvio {

/// Sets one option from its text value ("12", "0.5", "true", "prior"). Throws ConfigError for
/// an unknown name (listing the close ones) or a value of the wrong type; does not validate()
/// the whole struct (several fields may have to change together).
void setEstimatorOption(EstimatorOptions* options, const std::string& name, const std::string& value);

/// `name=value` → setEstimatorOption(name, value).
void setEstimatorOptionAssignment(EstimatorOptions* options, const std::string& assignment);

/// Reads an OpenCV YAML file of `name: value` pairs (flat dotted names, or nested maps such as
/// `tracker: {max_features: 200}`) into `options`. Throws ConfigError naming the file and key.
void loadEstimatorOptions(const std::string& yaml_path, EstimatorOptions* options);

/// "name = value" for every registered option, in registry order (for logs and --help).
std::vector<std::string> describeEstimatorOptions(const EstimatorOptions& options);

}  // namespace rgbdvio
