// Several estimates of one ground truth scored side by side (e.g. VINS-Fusion and VINS-RGBD
// outputs of one recording): each read and evaluated on its own, one markdown table of all,
// and one figure with every aligned estimate over the ground truth.
#pragma once

#include <rgbdvio/eval/report.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/io/trajectory_io.h>

#include <cstddef>
#include <string>
#include <vector>

namespace rgbdvio {

/// One estimate of a comparison: its evaluation, or why it could not be scored.
struct ComparedEstimate {
  std::string label;
  std::string path;
  std::string format;  ///< trajectoryFormatName of the file; empty when it could not be read
  std::size_t poses = 0;
  bool scored = false;
  std::string error;        ///< why it was not scored; the message names the file
  EvaluationResult result;  ///< valid when scored
};

/// Reads est_path and evaluates it against gt (read from gt_path, named in the messages). An
/// unreadable, malformed or empty file, or one that cannot be associated or aligned, does not
/// throw: it comes back with scored = false and the reason, so that one bad estimate neither
/// stops the others nor vanishes from their table. Throws ConfigError for invalid options.
ComparedEstimate evaluateEstimateFile(const Trajectory& gt, const std::string& gt_path, const std::string& est_path,
                                      const std::string& label, const EvaluationOptions& options = {});

/// The file name without its folder and last extension ("peers/vins-rgbd/lab_simple1.csv" →
/// "lab_simple1"): the default label of an estimate.
std::string fileStem(const std::string& path);

/// One markdown table, a row per estimate in the given order. Columns: estimate (label), ATE
/// RMSE [m], ATE [% of GT length], GT length [m] (ground-truth path over the matched poses, the
/// length the percentage refers to), translation [m] and rotation [deg] RMSE of the RPE per
/// options.rpe_delta_m metres and per options.rpe_delta_s seconds (each pair only when its delta
/// is > 0; "–" when no segment reaches it), matched poses, duration [s]. An estimate that was not
/// scored keeps its row, with "failed" in the ATE column and "–" in the others.
std::string comparisonMarkdown(const std::vector<ComparedEstimate>& estimates, const EvaluationOptions& options);

/// Draws the whole ground truth gt and every scored estimate (aligned to it on its own) in the
/// plane of info.plot_axes, with a legend of labels and ATE RMSE (estimates not scored listed as
/// such), and below it each estimate's position error over time. Uses info.gt_path,
/// info.options and info.plot_axes. Throws InputError for bad plot_axes or an empty gt,
/// DataError when the PNG cannot be written.
void writeComparisonPlot(const std::string& png_path, const Trajectory& gt,
                         const std::vector<ComparedEstimate>& estimates, const EvaluationInfo& info);

}  // namespace rgbdvio
