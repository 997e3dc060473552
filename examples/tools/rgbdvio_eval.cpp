// rgbdvio_eval: ATE/RPE of an estimated trajectory against a ground truth (TUM or VINS csv),
// with optional JSON and PNG output. Exit codes: 0 success, 2 bad arguments or input.
#include <rgbdvio/error.h>
#include <rgbdvio/eval/report.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/io/trajectory_io.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

constexpr int kExitBadInput = 2;

const char* kUsage =
    "usage: rgbdvio_eval GT EST [options]\n"
    "\n"
    "Evaluates the estimated trajectory EST against the ground truth GT. Each file may be TUM\n"
    "('t tx ty tz qx qy qz qw', seconds) or VINS csv ('t_ns, px, py, pz, qw, qx, qy, qz, ...');\n"
    "the format is detected per file. Poses are associated by nearest stamp (each used once),\n"
    "the estimate's positions are aligned to the ground truth by Umeyama (SE(3) by default), and\n"
    "ATE and RPE are printed. See docs/evaluation.md for the exact definitions.\n"
    "\n"
    "options:\n"
    "  --json FILE        write every figure as a JSON object\n"
    "  --plot FILE.png    draw the top view of the aligned estimate over the ground truth and the\n"
    "                     position error over time\n"
    "  --plot-axes AB     position components of the top view: xy (default), xz or yz\n"
    "  --max-diff S       association tolerance in seconds (default 0.02)\n"
    "  --sim3             Sim(3) alignment (estimate the scale too)\n"
    "  --rpe-delta-m D    RPE segment length over the ground-truth path in m (default 1; 0 = off)\n"
    "  --rpe-delta-s S    RPE segment duration in s (default 1; 0 = off)\n"
    "  -h, --help         show this help\n"
    "\n"
    "exit codes: 0 success, 2 bad arguments, unreadable file, no overlap or fewer than 3 matches\n";

struct Arguments {
  std::string gt_path;
  std::string est_path;
  std::string json_path;
  std::string plot_path;
  std::string plot_axes = "xy";
  rgbdvio::EvaluationOptions options;
};

double parseNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
    throw rgbdvio::ConfigError(flag + ": expected a number, got '" + text + "'");
  }
  return v;
}

/// Returns false when --help was asked for.
bool parseArguments(int argc, char** argv, Arguments* args) {
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw rgbdvio::ConfigError(a + ": expected a value after it");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") return false;
    if (a == "--json") {
      args->json_path = value();
    } else if (a == "--plot") {
      args->plot_path = value();
    } else if (a == "--plot-axes") {
      args->plot_axes = value();
    } else if (a == "--max-diff") {
      args->options.association.max_diff_s = parseNumber(a, value());
    } else if (a == "--sim3") {
      args->options.sim3 = true;
    } else if (a == "--rpe-delta-m") {
      args->options.rpe_delta_m = parseNumber(a, value());
    } else if (a == "--rpe-delta-s") {
      args->options.rpe_delta_s = parseNumber(a, value());
    } else if (a.size() > 1 && a[0] == '-') {
      throw rgbdvio::ConfigError("unknown option '" + a + "' (see --help)");
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) {
    throw rgbdvio::ConfigError("expected two files GT and EST, got " + std::to_string(positional.size()) +
                               " (see --help)");
  }
  args->gt_path = positional[0];
  args->est_path = positional[1];
  if (args->plot_axes != "xy" && args->plot_axes != "xz" && args->plot_axes != "yz") {
    throw rgbdvio::ConfigError("--plot-axes: expected xy, xz or yz, got '" + args->plot_axes + "'");
  }
  args->options.validate();
  return true;
}

const char* formatName(rgbdvio::TrajectoryFormat f) {
  return f == rgbdvio::TrajectoryFormat::tum ? "tum" : "vins_csv";
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  try {
    if (!parseArguments(argc, argv, &args)) {
      std::cout << kUsage;
      return 0;
    }
  } catch (const rgbdvio::Error& e) {
    std::cerr << "rgbdvio_eval: " << e.what() << "\n";
    return kExitBadInput;
  }

  try {
    rgbdvio::TrajectoryFormat gt_format{};
    rgbdvio::TrajectoryFormat est_format{};
    const rgbdvio::Trajectory gt = rgbdvio::readTrajectory(args.gt_path, &gt_format);
    const rgbdvio::Trajectory est = rgbdvio::readTrajectory(args.est_path, &est_format);
    if (gt.empty()) throw rgbdvio::DataError(args.gt_path + ": no pose in the ground-truth file");
    if (est.empty()) throw rgbdvio::DataError(args.est_path + ": no pose in the estimate file");

    rgbdvio::EvaluationResult result;
    try {
      result = rgbdvio::evaluateTrajectory(gt, est, args.options);
    } catch (const rgbdvio::InputError& e) {
      throw rgbdvio::InputError("evaluating " + args.est_path + " against " + args.gt_path + ": " + e.what());
    }

    rgbdvio::EvaluationInfo info;
    info.gt_path = args.gt_path;
    info.est_path = args.est_path;
    info.gt_format = formatName(gt_format);
    info.est_format = formatName(est_format);
    info.gt_poses = gt.size();
    info.est_poses = est.size();
    info.options = args.options;
    info.plot_axes[0] = args.plot_axes[0] - 'x';
    info.plot_axes[1] = args.plot_axes[1] - 'x';

    std::cout << rgbdvio::evaluationText(result, info);
    if (!args.json_path.empty()) {
      std::ofstream out(args.json_path);
      out << rgbdvio::evaluationJson(result, info);
      if (!out.good()) throw rgbdvio::DataError(args.json_path + ": cannot write the JSON file");
      std::cout << "json                   " << args.json_path << "\n";
    }
    if (!args.plot_path.empty()) {
      rgbdvio::writeEvaluationPlot(args.plot_path, result, info);
      std::cout << "plot                   " << args.plot_path << "\n";
    }
  } catch (const rgbdvio::Error& e) {
    std::cerr << "rgbdvio_eval: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return 0;
}
