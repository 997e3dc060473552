// Timestamp association of an estimated trajectory to a ground truth, as TUM's associate.py
// and evo do it: nearest stamps within a tolerance, every pose used at most once.
#pragma once

#include <rgbdvio/io/trajectory_io.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rgbdvio {

struct AssociationOptions {
  /// Largest |t_gt - t_est| accepted for a pair [s]. 20 ms is half a frame at 25-30 Hz.
  double max_diff_s = 0.02;
  /// Throws ConfigError unless 0 ≤ max_diff_s < 10 s and finite.
  void validate() const;
};

/// One matched pair: indices into the ground truth and the estimate.
struct PoseMatch {
  std::size_t gt_index = 0;
  std::size_t est_index = 0;
  int64_t dt_ns = 0;  ///< t_est - t_gt
};

/// Greedy association by increasing |dt|: all candidate pairs with |t_gt - t_est| ≤ max_diff_s
/// are sorted by |dt| (ties by estimate then ground-truth index, so the result is
/// deterministic) and accepted when neither pose has been used yet. The result is sorted by
/// estimate time; ground-truth indices are then increasing too (a crossing pair can never beat
/// both of the pairs it crosses). Both trajectories must be sorted in time (as readTrajectory
/// guarantees); returns an empty vector when nothing matches.
std::vector<PoseMatch> associate(const Trajectory& gt, const Trajectory& est, const AssociationOptions& options = {});

}  // namespace rgbdvio
