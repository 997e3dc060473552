// One call from a simulator configuration to a dataset on disk: the motion (a trajectory file
// fitted with the spline, or a built-in trajectory) re-expressed in the gravity-aligned W, the
// room built around the camera path, the renderer, and the sequence writer.
#pragma once

#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/se3_spline.h>
#include <rgbdvio/sim/sequence_writer.h>
#include <rgbdvio/sim/sim_config.h>

#include <iosfwd>
#include <string>

namespace rgbdvio::sim {

struct SimulationRun {
  SequenceSummary summary;
  Se3Spline spline_w_b;  ///< the body motion in W that was simulated
  TargetObject target;
  std::string scene_summary;
  size_t num_primitives = 0;
  double scene_build_seconds = 0.0;
  bool has_fit_report = false;  ///< true when the motion came from a trajectory file
  Se3SplineFitReport fit_report;
};

/// Validates `config`, simulates and writes the dataset into `out_dir`. `log` (nullptr: quiet)
/// gets one line per stage, `progress` (nullptr: none) the writer's progress. Throws
/// ConfigError, InputError or DataError with the file or field at fault.
SimulationRun simulateSequence(const SimConfig& config, const std::string& out_dir, std::ostream* progress = nullptr,
                               std::ostream* log = nullptr);

}  // namespace rgbdvio::sim
