// What rgbdvio_run and the Python module share of a run: the options from a calibration and the
// run's settings (in their order), the trajectory rule, and sim: dataset names.
#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator_run.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/sim/simulated_dataset.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace rgbdvio {
namespace {

TEST(EstimatorRun, SettingsApplyOnTopOfTheCalibrationFileThenAssignments) {
  SensorCalibration cal;
  cal.g_norm = 9.79;
  const std::string yaml = std::string(RGBDVIO_TEST_TMP_DIR) + "/estimator_run_options.yaml";
  {
    std::ofstream f(yaml);
    f << "%YAML:1.0\nwindow_size: 8\nmode: fixed_depth\n";
  }
  EstimatorRunSettings s;
  s.mode = EstimatorMode::no_depth;
  s.num_threads = 2;
  s.estimate_td = false;
  s.options_file = yaml;
  s.option_assignments = {"window_size=12"};
  const EstimatorOptions o = estimatorOptionsForRun(cal, s);
  EXPECT_EQ(o.g_norm, 9.79);                      // from the calibration
  EXPECT_EQ(o.mode, EstimatorMode::fixed_depth);  // the file after the mode
  EXPECT_EQ(o.window_size, 12);                   // the assignments after the file
  EXPECT_EQ(o.num_threads, 2);
  EXPECT_FALSE(o.estimate_td);  // the setting over the option's default

  s.option_assignments = {"window_size=1"};
  EXPECT_THROW(estimatorOptionsForRun(cal, s), ConfigError);  // validated
}

TEST(EstimatorRun, UnsetEstimatesKeepTheOptionsDefaultsAndSetOnesOverrideThem) {
  const SensorCalibration cal;
  const EstimatorOptions defaults;
  EstimatorRunSettings s;
  EstimatorOptions o = estimatorOptionsForRun(cal, s);
  EXPECT_EQ(o.estimate_td, defaults.estimate_td);
  EXPECT_EQ(o.estimate_extrinsic, defaults.estimate_extrinsic);
  EXPECT_EQ(o.estimate_depth_scale, defaults.estimate_depth_scale);

  s.estimate_td = !defaults.estimate_td;
  s.estimate_extrinsic = !defaults.estimate_extrinsic;
  s.estimate_depth_scale = !defaults.estimate_depth_scale;
  o = estimatorOptionsForRun(cal, s);
  EXPECT_EQ(o.estimate_td, !defaults.estimate_td);
  EXPECT_EQ(o.estimate_extrinsic, !defaults.estimate_extrinsic);
  EXPECT_EQ(o.estimate_depth_scale, !defaults.estimate_depth_scale);

  // An assignment comes after the settings.
  s.option_assignments = {std::string("estimate_td=") + (defaults.estimate_td ? "true" : "false")};
  EXPECT_EQ(estimatorOptionsForRun(cal, s).estimate_td, defaults.estimate_td);
}

TEST(EstimatorRun, TrajectoryTakesPosesWithLaterStampsOnly) {
  Trajectory t;
  EstimatorResult r;
  r.has_pose = false;
  r.state.t_ns = 10;
  EXPECT_FALSE(appendPose(&t, r));
  r.has_pose = true;
  r.state.p_w_b = Eigen::Vector3d(1.0, 2.0, 3.0);
  r.state.v_w_b = Eigen::Vector3d(0.5, 0.0, 0.0);
  EXPECT_TRUE(appendPose(&t, r));
  EXPECT_FALSE(appendPose(&t, r));  // same stamp
  r.state.t_ns = 5;
  EXPECT_FALSE(appendPose(&t, r));  // earlier
  r.state.t_ns = 20;
  EXPECT_TRUE(appendPose(&t, r));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].t_ns, 10);
  EXPECT_EQ(t[1].T_w_b.translation(), Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(t[1].v_w_b, Eigen::Vector3d(0.5, 0.0, 0.0));
}

TEST(EstimatorRun, SimulationNamesGiveTheirConfig) {
  EXPECT_TRUE(sim::isSimulationSpec("sim:figure_eight"));
  EXPECT_FALSE(sim::isSimulationSpec("data/sim:x"));
  EXPECT_EQ(sim::simConfigFromSpec("sim:figure_eight").builtin, "figure_eight");
  EXPECT_EQ(sim::simConfigFromSpec("sim:").builtin, sim::SimConfig{}.builtin);
  EXPECT_THROW(sim::simConfigFromSpec("figure_eight"), ConfigError);
  EXPECT_THROW(sim::simConfigFromSpec("sim:/no/such/config.yaml"), ConfigError);
}

}  // namespace
}  // namespace rgbdvio
