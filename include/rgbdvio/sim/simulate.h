// From a simulator configuration to a sequence: the motion (a trajectory file fitted with the
// spline, or a built-in trajectory) re-expressed in the gravity-aligned W, the room built around
// the camera path and the renderer (SimulationWorld), then written to disk (simulateSequence)
// or streamed from memory (SimulatedDataset, simulated_dataset.h).
#pragma once

#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/se3_spline.h>
#include <rgbdvio/sim/sequence_writer.h>
#include <rgbdvio/sim/sim_config.h>

#include <iosfwd>
#include <memory>
#include <string>

namespace rgbdvio::sim {

/// The motion, the scene and the renderer of one configuration. Not copyable (the renderer
/// refers to the scene).
class SimulationWorld {
 public:
  /// Validates `config` and builds everything; `log` (nullptr: quiet) gets one line per stage.
  /// Throws ConfigError, InputError or DataError with the file or field at fault.
  explicit SimulationWorld(const SimConfig& config, std::ostream* log = nullptr);
  SimulationWorld(const SimulationWorld&) = delete;
  SimulationWorld& operator=(const SimulationWorld&) = delete;

  const SimConfig& config() const { return config_; }
  /// Body motion in W.
  const Se3Spline& spline() const { return spline_w_b_; }
  /// The simulated span on the spline's clock: the whole spline, or its first duration_s.
  double beginTime() const { return t_begin_; }
  double endTime() const { return t_end_; }
  const Scene& scene() const { return *scene_; }
  const RgbdRenderer& renderer() const { return *renderer_; }
  const FrameRenderer& frameRenderer() const { return *frame_renderer_; }
  /// For the metadata (its spline pointer refers to spline()).
  const SequenceSource& source() const { return source_; }
  double sceneBuildSeconds() const { return scene_build_seconds_; }

 private:
  SimConfig config_;
  Se3Spline spline_w_b_;
  double t_begin_ = 0.0, t_end_ = 0.0;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<RgbdRenderer> renderer_;
  std::unique_ptr<SceneFrameRenderer> frame_renderer_;
  SequenceSource source_;
  double scene_build_seconds_ = 0.0;
};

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
