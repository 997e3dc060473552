// ATE and RPE of an estimated trajectory against a ground truth.
#include <rgbdvio/eval/trajectory_metrics.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

namespace rgbdvio {
namespace {

std::string secondsText(int64_t t_ns) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3f", nsToSeconds(t_ns));
  return buf;
}

std::string toleranceText(double s) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g s", s);
  return buf;
}

std::string spanText(const Trajectory& traj) {
  return "[" + secondsText(traj.front().t_ns) + ", " + secondsText(traj.back().t_ns) + "] s";
}

constexpr double kPi = 3.14159265358979323846;

/// Rotation angle of a unit quaternion in [0, π], robust near 0 and π.
double quaternionAngle(const Eigen::Quaterniond& q) {
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

}  // namespace

void EvaluationOptions::validate() const {
  association.validate();
  if (!std::isfinite(rpe_delta_m)) throw ConfigError("EvaluationOptions.rpe_delta_m: expected a finite value");
  if (!std::isfinite(rpe_delta_s)) throw ConfigError("EvaluationOptions.rpe_delta_s: expected a finite value");
}

ErrorStats computeErrorStats(const std::vector<double>& errors) {
  if (errors.empty()) throw InputError("computeErrorStats: empty error list");
  ErrorStats s;
  s.count = errors.size();
  const double n = static_cast<double>(errors.size());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const std::size_t mid = sorted.size() / 2;
  s.median = sorted.size() % 2 == 1 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  return s;
}

AteResult computeAte(const std::vector<int64_t>& t_ns, const std::vector<Eigen::Vector3d>& p_gt,
                     const std::vector<Eigen::Vector3d>& p_est, bool sim3) {
  if (t_ns.size() != p_gt.size() || p_gt.size() != p_est.size()) {
    throw InputError("computeAte: stamps, ground-truth and estimate lists differ in size (" +
                     std::to_string(t_ns.size()) + ", " + std::to_string(p_gt.size()) + ", " +
                     std::to_string(p_est.size()) + ")");
  }
  AteResult ate;
  ate.alignment = umeyamaAlignment(p_est, p_gt, sim3);
  ate.matched = p_gt.size();
  ate.t_ns = t_ns;
  ate.p_gt = p_gt;
  ate.p_est_aligned.reserve(p_est.size());
  ate.errors_m.reserve(p_est.size());
  for (std::size_t i = 0; i < p_est.size(); ++i) {
    ate.p_est_aligned.push_back(ate.alignment * p_est[i]);
    ate.errors_m.push_back((p_gt[i] - ate.p_est_aligned.back()).norm());
  }
  for (std::size_t i = 1; i < p_gt.size(); ++i) ate.gt_length_m += (p_gt[i] - p_gt[i - 1]).norm();
  ate.duration_s = nsToSeconds(t_ns.back() - t_ns.front());
  ate.position_m = computeErrorStats(ate.errors_m);
  ate.rmse_percent_of_length = ate.gt_length_m > 0.0 ? 100.0 * ate.position_m.rmse / ate.gt_length_m : 0.0;
  return ate;
}

bool computeRpe(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est, RpeUnit unit, double delta,
                double scale, RpeResult* result) {
  if (gt.size() != est.size()) {
    throw InputError("computeRpe: " + std::to_string(gt.size()) + " ground-truth poses but " +
                     std::to_string(est.size()) + " estimate poses; expected matched lists");
  }
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw InputError("computeRpe: delta must be positive and finite, got " + std::to_string(delta));
  }
  *result = RpeResult();
  result->unit = unit;
  result->delta = delta;
  const int64_t delta_ns = std::llround(delta * 1e9);

  // The first index after i whose path (segment by segment from i, as evo sums it) or time
  // from i reaches delta; gt.size() when none does.
  auto nextIndex = [&](std::size_t i) {
    double path = 0.0;
    for (std::size_t j = i + 1; j < gt.size(); ++j) {
      if (unit == RpeUnit::meters) {
        path += (gt[j].T_w_b.translation() - gt[j - 1].T_w_b.translation()).norm();
        if (path >= delta) return j;
      } else if (gt[j].t_ns - gt[i].t_ns >= delta_ns) {
        return j;
      }
    }
    return gt.size();
  };
  // evo's distance rule (filter_pairs_by_path): the first segment starts where the path from
  // the first pose reaches delta. Time segments start at the first pose.
  std::size_t i = unit == RpeUnit::meters ? nextIndex(0) : 0;
  while (i < gt.size()) {
    const std::size_t j = nextIndex(i);
    if (j >= gt.size()) break;
    const Transform Q_ij = gt[i].T_w_b.inverse() * gt[j].T_w_b;
    Transform P_ij = est[i].T_w_b.inverse() * est[j].T_w_b;
    P_ij.translation() *= scale;
    const Transform E = Q_ij.inverse() * P_ij;
    result->first.push_back(i);
    result->second.push_back(j);
    result->translation_errors_m.push_back(E.translation().norm());
    result->rotation_errors_deg.push_back(quaternionAngle(E.rotation()) * 180.0 / kPi);
    i = j;
  }
  if (result->first.empty()) return false;
  result->translation_m = computeErrorStats(result->translation_errors_m);
  result->rotation_deg = computeErrorStats(result->rotation_errors_deg);
  return true;
}

EvaluationResult evaluateTrajectory(const Trajectory& gt, const Trajectory& est, const EvaluationOptions& options) {
  options.validate();
  if (gt.empty()) throw InputError("evaluateTrajectory: the ground-truth trajectory is empty");
  if (est.empty()) throw InputError("evaluateTrajectory: the estimated trajectory is empty");

  EvaluationResult r;
  r.matches = associate(gt, est, options.association);
  const std::string spans = "ground truth spans " + spanText(gt) + ", estimate spans " + spanText(est);
  if (r.matches.empty()) {
    const bool overlap = est.front().t_ns <= gt.back().t_ns && gt.front().t_ns <= est.back().t_ns;
    throw InputError(std::string(overlap ? "no estimate pose lies within " : "no time overlap: ") +
                     (overlap ? toleranceText(options.association.max_diff_s) + " of a ground-truth pose; " : "") +
                     spans);
  }
  if (r.matches.size() < 3) {
    throw InputError("only " + std::to_string(r.matches.size()) + " pose pair(s) matched within " +
                     toleranceText(options.association.max_diff_s) + "; at least 3 are needed (" + spans + ")");
  }

  std::vector<int64_t> t_ns;
  std::vector<Eigen::Vector3d> p_gt;
  std::vector<Eigen::Vector3d> p_est;
  std::vector<StampedPose> gt_m;
  std::vector<StampedPose> est_m;
  for (const PoseMatch& m : r.matches) {
    t_ns.push_back(gt[m.gt_index].t_ns);
    p_gt.push_back(gt[m.gt_index].T_w_b.translation());
    p_est.push_back(est[m.est_index].T_w_b.translation());
    gt_m.push_back(gt[m.gt_index]);
    est_m.push_back(est[m.est_index]);
  }
  r.ate = computeAte(t_ns, p_gt, p_est, options.sim3);
  const double scale = r.ate.alignment.scale;
  if (options.rpe_delta_m > 0.0)
    r.has_rpe_m = computeRpe(gt_m, est_m, RpeUnit::meters, options.rpe_delta_m, scale, &r.rpe_m);
  if (options.rpe_delta_s > 0.0)
    r.has_rpe_s = computeRpe(gt_m, est_m, RpeUnit::seconds, options.rpe_delta_s, scale, &r.rpe_s);
  return r;
}

Eigen::Vector3d gravityInGroundTruthFrame(const Similarity3& alignment) {
  return alignment.R_gt_est * Eigen::Vector3d(0.0, 0.0, -1.0);
}

}  // namespace rgbdvio
