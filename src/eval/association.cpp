// Greedy nearest-stamp association (see association.h for the rule).
#include <rgbdvio/eval/association.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace rgbdvio {

void AssociationOptions::validate() const {
  if (!std::isfinite(max_diff_s) || max_diff_s < 0.0 || max_diff_s >= 10.0) {
    throw ConfigError("AssociationOptions.max_diff_s: expected a finite value in [0, 10) s, got " +
                      std::to_string(max_diff_s));
  }
}

std::vector<PoseMatch> associate(const Trajectory& gt, const Trajectory& est, const AssociationOptions& options) {
  options.validate();
  const int64_t max_diff_ns = std::llround(options.max_diff_s * 1e9);

  // Candidate pairs: for each estimate pose, the ground-truth poses inside its window. Both
  // lists are sorted, so the window start only moves forward.
  std::vector<PoseMatch> candidates;
  std::size_t g_begin = 0;
  for (std::size_t e = 0; e < est.size(); ++e) {
    const int64_t t_e = est[e].t_ns;
    while (g_begin < gt.size() && gt[g_begin].t_ns < t_e - max_diff_ns) ++g_begin;
    for (std::size_t g = g_begin; g < gt.size() && gt[g].t_ns <= t_e + max_diff_ns; ++g) {
      candidates.push_back({g, e, t_e - gt[g].t_ns});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const PoseMatch& a, const PoseMatch& b) {
    const int64_t da = std::llabs(a.dt_ns);
    const int64_t db = std::llabs(b.dt_ns);
    if (da != db) return da < db;
    if (a.est_index != b.est_index) return a.est_index < b.est_index;
    return a.gt_index < b.gt_index;
  });

  std::vector<bool> gt_used(gt.size(), false);
  std::vector<bool> est_used(est.size(), false);
  std::vector<PoseMatch> accepted;
  for (const PoseMatch& c : candidates) {
    if (gt_used[c.gt_index] || est_used[c.est_index]) continue;
    gt_used[c.gt_index] = true;
    est_used[c.est_index] = true;
    accepted.push_back(c);
  }
  std::sort(accepted.begin(), accepted.end(),
            [](const PoseMatch& a, const PoseMatch& b) { return a.est_index < b.est_index; });

  // Greedy matching can leave a crossing pair (e1↔g2 accepted first, then e2↔g1 with e2 > e1,
  // g1 < g2) when the tolerance exceeds the sampling interval. Such a pair would put the
  // matched ground truth out of time order; drop it so that both index lists increase.
  std::vector<PoseMatch> matches;
  matches.reserve(accepted.size());
  for (const PoseMatch& m : accepted) {
    if (!matches.empty() && m.gt_index <= matches.back().gt_index) continue;
    matches.push_back(m);
  }
  return matches;
}

}  // namespace rgbdvio
