// wroma_trial: the closed-loop trial of the paper's Table II in simulation, with and without
// the device, over many randomized trials. Prints a table (and optionally a CSV per trial).
#include <wroma/trial.h>

#include <rgbdvio/error.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

namespace {

void usage() {
  std::cout << "wroma_trial: simulated W-ROMA reach-the-object trials (paper Table II).\n\n"
               "Usage: wroma_trial [--trials N] [--seed S] [--drift M_PER_SQRT_M] [--yaw-drift DEG_PER_SQRT_M]\n"
               "                   [--dropouts PER_MIN] [--reaction S] [--csv FILE]\n\n"
               "  --trials N        trials per condition (default 200)\n"
               "  --seed S          seed of the first trial (default 1); trial i uses S + i\n"
               "  --drift X         VIO position drift, m per sqrt(m) travelled (default 0.04)\n"
               "  --yaw-drift X     VIO yaw drift, degrees per sqrt(m) (default 0.3)\n"
               "  --dropouts X      tracking losses per minute (default 0.5)\n"
               "  --reaction S      mean reaction delay, seconds (default 0.7)\n"
               "  --csv FILE        one row per trial\n";
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 200;
  uint64_t seed = 1;
  std::string csv;
  wroma::TrialOptions options;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw rgbdvio::ConfigError(a + " needs a value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h") {
        usage();
        return 0;
      } else if (a == "--trials") {
        trials = std::stoi(value());
      } else if (a == "--seed") {
        seed = std::stoull(value());
      } else if (a == "--drift") {
        options.pose_error.position_drift_per_sqrt_m = std::stod(value());
      } else if (a == "--yaw-drift") {
        options.pose_error.yaw_drift_deg_per_sqrt_m = std::stod(value());
      } else if (a == "--dropouts") {
        options.pose_error.dropouts_per_min = std::stod(value());
      } else if (a == "--reaction") {
        options.user.reaction_mean_s = std::stod(value());
      } else if (a == "--csv") {
        csv = value();
      } else {
        throw rgbdvio::ConfigError("unknown argument " + a + " (see --help)");
      }
    }
    if (trials < 1) throw rgbdvio::ConfigError("--trials must be >= 1");
    options.validate();
  } catch (const std::exception& e) {
    std::cerr << "wroma_trial: " << e.what() << "\n";
    return 2;
  }

  try {
    const auto with = wroma::runTrials(options, trials, seed, true);
    const auto without = wroma::runTrials(options, trials, seed, false);
    const wroma::TrialSummary a = wroma::summarize(with);
    const wroma::TrialSummary b = wroma::summarize(without);
    std::printf("W-ROMA simulated trial: %d trials per condition, seeds %llu..%llu, limit %.0f s\n", trials,
                static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed + trials - 1),
                options.time_limit_s);
    std::printf("pose drift %.3f m/sqrt(m), yaw %.2f deg/sqrt(m), %.1f dropouts/min; reaction %.2f s\n\n",
                options.pose_error.position_drift_per_sqrt_m, options.pose_error.yaw_drift_deg_per_sqrt_m,
                options.pose_error.dropouts_per_min, options.user.reaction_mean_s);
    std::printf("| condition      | success        | mean time (s) | sd (s) | median (s) | of which approach (s) |\n");
    std::printf("|----------------|----------------|---------------|--------|------------|-----------------------|\n");
    const auto row = [](const char* name, const wroma::TrialSummary& s) {
      std::printf("| %-14s | %3d/%-3d %5.1f%% | %13.1f | %6.1f | %10.1f | %21.1f |\n", name, s.successes, s.trials,
                  100.0 * s.success_rate, s.mean_time_s, s.sd_time_s, s.median_time_s, s.mean_time_within_reach_s);
    };
    row("with W-ROMA", a);
    row("without", b);
    std::printf("\n(times over successful trials; approach = until the hand is first within arm's reach, %.1f m)\n",
                options.user.arm_reach_m);
    if (!csv.empty()) {
      std::ofstream f(csv);
      if (!f) throw rgbdvio::DataError("cannot write " + csv);
      f << "seed,guided,success,time_s,start_distance_m,final_distance_m,commands,paused_commands,"
           "frames_none,frames_I,frames_II,frames_III,final_pose_error_m,time_within_reach_s\n";
      for (int g = 0; g < 2; ++g) {
        const auto& rs = g == 0 ? with : without;
        for (size_t i = 0; i < rs.size(); ++i) {
          const auto& r = rs[i];
          f << seed + i << ',' << (g == 0) << ',' << r.success << ',' << r.time_s << ',' << r.start_distance_m << ','
            << r.final_distance_m << ',' << r.commands << ',' << r.paused_commands << ',' << r.frames_case[0] << ','
            << r.frames_case[1] << ',' << r.frames_case[2] << ',' << r.frames_case[3] << ',' << r.final_pose_error_m
            << ',' << r.time_within_reach_s << '\n';
        }
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "wroma_trial: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
