// Scoring and table of several estimates of one ground truth. The figure is drawn in
// report.cpp, beside the single-estimate figure whose drawing code it shares.
#include <rgbdvio/eval/comparison.h>

#include <rgbdvio/error.h>

#include <cstdio>
#include <sstream>

namespace rgbdvio {
namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

/// Pipes would end the cell early.
std::string markdownCell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string deltaText(double delta) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", delta);
  return buf;
}

}  // namespace

ComparedEstimate evaluateEstimateFile(const Trajectory& gt, const std::string& gt_path, const std::string& est_path,
                                      const std::string& label, const EvaluationOptions& options) {
  options.validate();  // a bad option is the caller's mistake, not this estimate's
  ComparedEstimate e;
  e.label = label;
  e.path = est_path;
  try {
    TrajectoryFormat format{};
    const Trajectory est = readTrajectory(est_path, &format);
    e.format = trajectoryFormatName(format);
    e.poses = est.size();
    if (est.empty()) throw DataError(est_path + ": no pose in the estimate file");
    try {
      e.result = evaluateTrajectory(gt, est, options);
    } catch (const InputError& x) {
      // The same wording as a single evaluation, so that the message says which file failed.
      throw InputError("evaluating " + est_path + " against " + gt_path + ": " + x.what());
    }
    e.scored = true;
  } catch (const ConfigError&) {
    throw;
  } catch (const Error& x) {
    e.error = x.what();
  }
  return e;
}

std::string fileStem(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

std::string comparisonMarkdown(const std::vector<ComparedEstimate>& estimates, const EvaluationOptions& options) {
  const bool with_rpe_m = options.rpe_delta_m > 0.0;
  const bool with_rpe_s = options.rpe_delta_s > 0.0;
  std::ostringstream os;
  os << "| estimate | ATE RMSE [m] | ATE [% of GT length] | GT length [m] |";
  if (with_rpe_m) {
    const std::string d = deltaText(options.rpe_delta_m);
    os << " RPE/" << d << " m [m] | RPE/" << d << " m [deg] |";
  }
  if (with_rpe_s) {
    const std::string d = deltaText(options.rpe_delta_s);
    os << " RPE/" << d << " s [m] | RPE/" << d << " s [deg] |";
  }
  os << " matched poses | duration [s] |\n";
  const int columns = 6 + (with_rpe_m ? 2 : 0) + (with_rpe_s ? 2 : 0);
  os << "|---|";
  for (int c = 1; c < columns; ++c) os << "---:|";
  os << "\n";

  const std::string dash = "–";
  for (const ComparedEstimate& e : estimates) {
    os << "| " << markdownCell(e.label) << " |";
    if (!e.scored) {
      os << " failed |";
      for (int c = 2; c < columns; ++c) os << " " << dash << " |";
      os << "\n";
      continue;
    }
    const EvaluationResult& r = e.result;
    const AteResult& a = r.ate;
    os << " " << fixed(a.position_m.rmse, 3) << " | " << fixed(a.rmse_percent_of_length, 2) << " | "
       << fixed(a.gt_length_m, 2) << " |";
    auto rpe = [&](bool has, const RpeResult& rpe_result) {
      if (!has) {
        os << " " << dash << " | " << dash << " |";
        return;
      }
      os << " " << fixed(rpe_result.translation_m.rmse, 3) << " | " << fixed(rpe_result.rotation_deg.rmse, 2) << " |";
    };
    if (with_rpe_m) rpe(r.has_rpe_m, r.rpe_m);
    if (with_rpe_s) rpe(r.has_rpe_s, r.rpe_s);
    os << " " << a.matched << " | " << fixed(a.duration_s, 1) << " |\n";
  }
  return os.str();
}

}  // namespace rgbdvio
