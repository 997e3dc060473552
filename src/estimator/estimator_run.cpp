#include <rgbdvio/estimator/estimator_run.h>

#include <rgbdvio/estimator/option_registry.h>

namespace rgbdvio {

EstimatorOptions estimatorOptionsForRun(const SensorCalibration& calibration, const EstimatorRunSettings& settings) {
  EstimatorOptions options = EstimatorOptions::fromCalibration(calibration);
  options.mode = settings.mode;
  if (settings.estimate_td) options.estimate_td = *settings.estimate_td;
  if (settings.estimate_extrinsic) options.estimate_extrinsic = *settings.estimate_extrinsic;
  if (settings.estimate_depth_scale) options.estimate_depth_scale = *settings.estimate_depth_scale;
  options.num_threads = settings.num_threads;
  if (!settings.options_file.empty()) loadEstimatorOptions(settings.options_file, &options);
  for (const std::string& a : settings.option_assignments) setEstimatorOptionAssignment(&options, a);
  options.validate();
  return options;
}

bool appendPose(Trajectory* trajectory, const EstimatorResult& result) {
  if (!result.has_pose) return false;
  StampedPose p;
  p.t_ns = result.state.t_ns;
  p.T_w_b = result.state.T_w_b();
  p.v_w_b = result.state.v_w_b;
  if (!trajectory->empty() && p.t_ns <= trajectory->back().t_ns) return false;
  trajectory->push_back(p);
  return true;
}

}  // namespace rgbdvio
