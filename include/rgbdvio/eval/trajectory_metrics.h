// Trajectory error metrics against a ground truth: absolute trajectory error (ATE) after
// Umeyama alignment and relative pose error (RPE) over travelled distance or time.
#pragma once

#include <rgbdvio/eval/alignment.h>
#include <rgbdvio/eval/association.h>
#include <rgbdvio/io/trajectory_io.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rgbdvio {

struct EvaluationOptions {
  AssociationOptions association;
  /// Sim(3) alignment (scale estimated) instead of the default SE(3).
  bool sim3 = false;
  /// RPE segment length over the ground-truth path [m]; ≤ 0 disables the distance RPE.
  double rpe_delta_m = 1.0;
  /// RPE segment duration [s]; ≤ 0 disables the time RPE.
  double rpe_delta_s = 1.0;
  /// Throws ConfigError for a bad association tolerance or a non-finite delta.
  void validate() const;
};

/// Summary of a list of non-negative errors. std is the population standard deviation
/// (divides by n, as numpy.std and evo do); median averages the two middle values for even n.
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
};

/// Throws InputError for an empty list.
ErrorStats computeErrorStats(const std::vector<double>& errors);

/// Absolute trajectory error: e_i = |p_gt_i − (s R p_est_i + p)| over the matched pairs.
struct AteResult {
  ErrorStats position_m;
  Similarity3 alignment;                       ///< maps the estimate's frame into the ground-truth frame
  std::size_t matched = 0;                     ///< number of associated pose pairs
  double duration_s = 0.0;                     ///< t_gt of the last minus the first matched pair
  double gt_length_m = 0.0;                    ///< Σ |p_gt_{i+1} − p_gt_i| over matched ground-truth poses
  double rmse_percent_of_length = 0.0;         ///< 100 · rmse / gt_length_m (0 when the length is 0)
  std::vector<int64_t> t_ns;                   ///< ground-truth stamp of each pair
  std::vector<Eigen::Vector3d> p_gt;           ///< matched ground-truth positions
  std::vector<Eigen::Vector3d> p_est_aligned;  ///< matched estimate positions after alignment
  std::vector<double> errors_m;                ///< e_i per pair
};

enum class RpeUnit { meters, seconds };

/// Relative pose error over segments (i, j) of the matched poses, with
/// E_ij = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j), Q ground truth, P estimate (its translation multiplied by
/// the alignment scale under Sim(3); a rigid alignment cancels in P_i⁻¹ P_j).
/// Translation error |trans(E_ij)| [m], rotation error angle(rot(E_ij)) [deg].
/// Segments: next(i) = the first index after i whose ground-truth path length from i (unit
/// meters, summed pose to pose) or time from i (unit seconds) reaches delta. Pairs are
/// (i_k, i_{k+1} = next(i_k)), consecutive and not overlapping, with i_0 = next(0) for meters
/// (exactly evo's filter_pairs_by_path without all_pairs) and i_0 = 0 for seconds.
struct RpeResult {
  RpeUnit unit = RpeUnit::meters;
  double delta = 0.0;
  ErrorStats translation_m;
  ErrorStats rotation_deg;
  std::vector<std::size_t> first;   ///< i of each segment (index into the matched pairs)
  std::vector<std::size_t> second;  ///< j of each segment
  std::vector<double> translation_errors_m;
  std::vector<double> rotation_errors_deg;
};

/// Everything the evaluator measures.
struct EvaluationResult {
  std::vector<PoseMatch> matches;
  AteResult ate;
  bool has_rpe_m = false;  ///< false when disabled or when the path is shorter than one delta
  RpeResult rpe_m;
  bool has_rpe_s = false;
  RpeResult rpe_s;
};

/// Associates, aligns (Umeyama on the matched positions) and measures ATE and RPE.
/// Throws InputError for an empty trajectory, no time overlap, fewer than 3 matched pairs, or
/// a degenerate alignment; the messages give the time spans involved.
EvaluationResult evaluateTrajectory(const Trajectory& gt, const Trajectory& est, const EvaluationOptions& options = {});

/// ATE of already matched pose lists (same length, pair k ↔ pair k); t_ns are the stamps.
AteResult computeAte(const std::vector<int64_t>& t_ns, const std::vector<Eigen::Vector3d>& p_gt,
                     const std::vector<Eigen::Vector3d>& p_est, bool sim3);

/// RPE of matched pose lists (same length, time-ordered). scale multiplies the estimate's
/// relative translations (the Sim(3) scale, 1 otherwise). Returns false (and leaves *result
/// with no segments) when no segment reaches delta. Throws InputError for delta ≤ 0 or lists
/// of different size.
bool computeRpe(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est, RpeUnit unit, double delta,
                double scale, RpeResult* result);

/// Direction of gravity in the ground-truth frame, R_gt_est · (0, 0, −1), for an estimate
/// expressed in a gravity-aligned world frame with z up (VINS, OpenVINS output).
Eigen::Vector3d gravityInGroundTruthFrame(const Similarity3& alignment);

}  // namespace rgbdvio
