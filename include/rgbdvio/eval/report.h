// Output of a trajectory evaluation: text summary, JSON, and a PNG figure (top view of the
// aligned estimate over the ground truth, and the position error over time).
#pragma once

#include <rgbdvio/eval/trajectory_metrics.h>

#include <cstddef>
#include <string>

namespace rgbdvio {

/// Names and settings printed with the figures.
struct EvaluationInfo {
  std::string gt_path;
  std::string est_path;
  std::string gt_format;  ///< trajectoryFormatName: "tum", "vins_csv" or "euroc_csv"
  std::string est_format;
  std::size_t gt_poses = 0;
  std::size_t est_poses = 0;
  EvaluationOptions options;
  /// Position components drawn in the top view (0 = x, 1 = y, 2 = z); x-y by default.
  int plot_axes[2] = {0, 1};
};

/// Human-readable summary (one figure per line).
std::string evaluationText(const EvaluationResult& result, const EvaluationInfo& info);

/// JSON object with every printed figure. Keys: see docs/evaluation.md.
std::string evaluationJson(const EvaluationResult& result, const EvaluationInfo& info);

/// Draws the figure with OpenCV and writes it as PNG. Throws DataError when it cannot be written.
void writeEvaluationPlot(const std::string& png_path, const EvaluationResult& result, const EvaluationInfo& info);

}  // namespace rgbdvio
