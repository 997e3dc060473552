// wroma_trial: the reach-the-object trial of the paper's Table II in simulation, with and without
// the device, over many randomized trials. Prints a table, optionally a CSV per trial and a JSON
// summary. --closed-loop runs the whole device in the loop (rendered frames, rgbdvio, NanoDet)
// with the continuous user model; without it the device's pose is a noise model.
#include <wroma/trial.h>

#ifdef WROMA_HAVE_CLOSED_LOOP
#include <wroma/closed_loop_trial.h>
#endif

#include <rgbdvio/error.h>

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <numeric>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

void usage() {
  std::cout << "wroma_trial: simulated W-ROMA reach-the-object trials (paper Table II).\n\n"
               "Usage: wroma_trial [--trials N] [--seed S] [--drift M_PER_SQRT_M] [--yaw-drift DEG_PER_SQRT_M]\n"
               "                   [--dropouts PER_MIN] [--reaction S] [--csv FILE] [--json FILE]\n"
               "       wroma_trial --closed-loop [--trials N] [--seed S] [--record DIR] [--detect-every N]\n"
               "                   [--period S] [--proportional] [--combined] [--speech-approach] [--limit S]\n\n"
               "  --trials N        trials per condition (default 200; 10 with --closed-loop)\n"
               "  --seed S          seed of the first trial (default 1); trial i uses S + i\n"
               "  --drift X         VIO position drift, m per sqrt(m) travelled (default 0.04)\n"
               "  --yaw-drift X     VIO yaw drift, degrees per sqrt(m) (default 0.3)\n"
               "  --dropouts X      tracking losses per minute (default 0.5)\n"
               "  --reaction S      mean reaction delay, seconds (default 0.7)\n"
               "  --csv FILE        one row per trial\n"
               "  --json FILE       the summary of both conditions\n"
               "  --closed-loop     the device in the loop: rendered RGB-D + IMU, rgbdvio, NanoDet, haptic\n"
               "                    bytes through the sketch's decoder, the continuous user model\n"
               "  --record DIR      closed loop: keep the first trial as a dataset wroma_device_loop replays\n"
               "  --detect-every N  closed loop: NanoDet (and guidance) on every N-th 30 Hz frame (default 3)\n"
               "  --period S        closed loop: seconds between commands (default 2)\n"
               "  --proportional    closed loop: lateral pattern length proportional to the angle off axis\n"
               "  --combined        closed loop: small lateral corrections together with the forward motor\n"
               "  --speech-approach closed loop: beyond 1 m from the bowl speech only, haptics for the reach\n"
               "  --say-distance    closed loop: every sentence with a known range ends with the distance\n"
               "  --walk-horizontal closed loop: far away, \"forward, D metres\" gives the horizontal distance\n"
               "  --policy P        closed loop: a set of the policy flags below: paper (the default), better\n"
               "                    (--period 1 --proportional --combined --say-distance --walk-horizontal) or\n"
               "                    reach (better plus --hold --behind-lateral --no-walk-while-walking\n"
               "                    --confirm-window 6) or aim (reach plus --aim) or near (reach plus\n"
               "                    --no-combined-near --backward-spoken --lost-pull-back --reached-margin) or steer\n"
               "                    (near plus --steer-by-heading --aim-by-axes --aim-max-pitch 55\n"
               "                    --reached-after 3 --hold-settle 0.5) or flow (--flow --period 0.1 --hold\n"
               "                    --lost-pull-back --keep-target --aim-max-pitch 55 --confirm-window 6);\n"
               "                    flags after it add to it\n"
               "  --aim             closed loop: within 1.3 m and > 20 deg off the axis, aim the device (no\n"
               "                    distance, pattern = angle / turn or tilt rate) before any near distance\n"
               "  --aim-min D       closed loop: with --aim, aim when the target is more than D degrees off the axis\n"
               "                    (default 20)\n"
               "  --aim-max-pitch D closed loop: with --aim, no aiming when the target is more than D degrees below the\n"
               "                    hand (shift instead; default 90: no limit)\n"
               "  --no-combined-near closed loop: no combined command within reach (0.7 m): the lateral part alone\n"
               "  --backward-spoken closed loop: within reach, before a distance within reach was said, \"backward\" is\n"
               "                    spoken with the distance and not vibrated (a far user turns round at the motor)\n"
               "  --lost-pull-back  closed loop: tracking lost within 0.4 m of the bowl: the pause runs the backward\n"
               "                    motor (the user pulls the hand back) instead of asking to hold still\n"
               "  --reached-margin  closed loop: \"reached\" only within the reached radius minus the memory's sigma\n"
               "                    (at least 4 cm); else a short reach or shift\n"
               "  --near-spoken-first closed loop: within reach, before a distance within reach was said, stop the motors\n"
               "                    and say the distance; vibrate once it has been said\n"
               "  --steer-by-heading closed loop: beyond 1.5 m steer by the horizontal bearing only: forward within\n"
               "                    10 deg, else left or right (also when the bowl is behind), no up or down\n"
               "  --heading-beyond M closed loop: with --steer-by-heading, the distance beyond which it steers (1.5)\n"
               "  --heading-dead D  closed loop: with --steer-by-heading, \"walk forward\" within D deg of the\n"
               "                    heading (default 10)\n"
               "  --aim-dead D      closed loop: with --aim-by-axes, the turn and the tilt only beyond D deg (default 8)\n"
               "  --combined-max D  closed loop: with --combined, a lateral correction within D deg of the axis (or\n"
               "                    of the heading with --steer-by-heading) carries the forward motor (default 20)\n"
               "  --pre-tilt        closed loop: with --steer-by-heading, the last walking pattern also tilts the device\n"
               "                    towards the bowl, for the tilt the aim at 1.5 m would ask for\n"
               "  --walk-spoken     closed loop: with --steer-by-heading, a walk that starts says its length (\"walk\n"
               "                    forward, 2.8 metres\"): it goes on through the yaw corrections\n"
               "  --keep-target     closed loop: an estimator reset keeps the stored bowl, 0.1 m less certain,\n"
               "                    instead of forgetting it\n"
               "  --hold-settle S   closed loop: with --hold, the same lateral pattern is not repeated until S seconds\n"
               "                    after the running one ends (default 0)\n"
               "  --reached-after N closed loop: with --reached-margin, \"reached\" within the reached radius once N\n"
               "                    commands in a row were made within it (default 0: never)\n"
               "  --flow            closed loop: the flow dialogue: one turn, one spoken walk (\"forward, D metres\",\n"
               "                    understood as the turn ends, stopping --flow-end from the bowl), turns while\n"
               "                    walking beyond --flow-walk-dead, a tilt while walking, at the walk's end a turn\n"
               "                    and a tilt beyond --flow-aim-dead, one spoken reach (the distance times\n"
               "                    --flow-overshoot), then hand shifts; each command as soon as the last one is\n"
               "                    expected to be done (with --period 0.1 the scheduler offers one every 0.1 s)\n"
               "  --flow-end M      closed loop: with --flow, the horizontal hand-to-bowl distance where the walk\n"
               "                    ends (default 0.45)\n"
               "  --flow-walk-dead D closed loop: with --flow, a turn while walking only beyond D deg (default 6)\n"
               "  --flow-aim-dead D closed loop: with --flow, the turn and tilt at the walk's end only beyond D deg\n"
               "                    (default 12)\n"
               "  --flow-overshoot K closed loop: with --flow, the spoken reach is the distance times K, at most\n"
               "                    0.7 m (default 1.1)\n"
               "  --flow-walk-lead S closed loop: with --flow, the walk is understood S seconds before the first turn\n"
               "                    ends (default 0.5)\n"
               "  --flow-reach-after-walk closed loop: with --flow, the reach is said once the walk has ended (default:\n"
               "                    during the walk, to be understood as it ends, when the axis will point at the bowl)\n"
               "  --flow-settle S   closed loop: with --flow, seconds after a movement's expected end before the\n"
               "                    next command (default 0.3)\n"
               "  --aim-by-axes     closed loop: within 1.5 m, before a distance within reach was said, turn, then tilt\n"
               "                    the device at the bowl (no distance said within reach), then forward along the\n"
               "                    axis (a reach within 0.7 m, else a walk); not below --aim-max-pitch\n"
               "  --centre-behind F closed loop: the stored bowl F of its box's width (metres, at most 0.15) behind\n"
               "                    the measured surface, along the ray's horizontal part (default 0: off)\n"
               "  --centre-from-extent closed loop: the stored bowl at the centre of its depth readings' extent\n"
               "                    (round objects; replaces --centre-behind)\n"
               "  --behind-lateral  closed loop: a near target behind the image plane gets the lateral direction\n"
               "                    towards it, not \"backward\"\n"
               "  --no-walk-while-walking closed loop: no new walking distance while the estimator says the user walks\n"
               "  --hold            closed loop: one proportional lateral pattern per correction (up to 4 s), not\n"
               "                    repeated while it runs (implies --proportional)\n"
               "  --reached M       closed loop: the device says \"reached\" within M of the bowl (default 0.10)\n"
               "  --confirm-window N closed loop: the bowl is confirmed by 3 detections among the last N detector\n"
               "                    frames (default 0: 3 in a row)\n"
               "  --oracle WHAT     closed loop, a measurement: the device is given the truth in place of its\n"
               "                    perception: target (the bowl's true centre; NanoDet does not run) or all (the\n"
               "                    true pose too; nothing is rendered or estimated). Default none\n"
               "  --photo-bowl      closed loop: the simulator's photograph-textured bowl instead of the glazed one\n"
               "  --limit S         closed loop: time limit per trial (default 120)\n"
               "  --model FILE      closed loop: NanoDet ONNX (default: the installed nanodet.onnx)\n"
               "  --verbose         closed loop: progress of each trial on stderr (with --jobs > 1 after it)\n"
               "  --jobs N          closed loop: run N trials at a time on N threads (default 1)\n";
}

struct Row {
  bool success = false;
  double time_s = 0.0;
  double approach_s = -1.0;
};

struct Summary {
  int trials = 0, successes = 0;
  double rate = 0.0, mean = 0.0, sd = 0.0, median = 0.0, approach = 0.0;
};

Summary summarizeRows(const std::vector<Row>& rows) {
  Summary s;
  s.trials = static_cast<int>(rows.size());
  std::vector<double> t;
  double a = 0.0;
  for (const auto& r : rows) {
    if (!r.success) continue;
    t.push_back(r.time_s);
    a += r.approach_s;
  }
  s.successes = static_cast<int>(t.size());
  s.rate = s.trials ? static_cast<double>(s.successes) / s.trials : 0.0;
  if (!t.empty()) {
    s.mean = std::accumulate(t.begin(), t.end(), 0.0) / t.size();
    s.approach = a / t.size();
    double v = 0.0;
    for (double x : t) v += (x - s.mean) * (x - s.mean);
    s.sd = t.size() > 1 ? std::sqrt(v / (t.size() - 1)) : 0.0;
    std::sort(t.begin(), t.end());
    const size_t m = t.size() / 2;
    s.median = t.size() % 2 ? t[m] : 0.5 * (t[m - 1] + t[m]);
  }
  return s;
}

void printTable(const Summary& a, const Summary& b) {
  std::printf("| condition      | success        | mean time (s) | sd (s) | median (s) | of which approach (s) |\n");
  std::printf("|----------------|----------------|---------------|--------|------------|-----------------------|\n");
  const auto row = [](const char* name, const Summary& s) {
    std::printf("| %-14s | %3d/%-3d %5.1f%% | %13.1f | %6.1f | %10.1f | %21.1f |\n", name, s.successes, s.trials,
                100.0 * s.rate, s.mean, s.sd, s.median, s.approach);
  };
  row("with W-ROMA", a);
  row("without", b);
}

void jsonSummary(std::ostream& f, const char* key, const Summary& s) {
  f << "  \"" << key << "\": {\"trials\": " << s.trials << ", \"successes\": " << s.successes
    << ", \"success_rate\": " << s.rate << ", \"mean_time_s\": " << s.mean << ", \"sd_time_s\": " << s.sd
    << ", \"median_time_s\": " << s.median << ", \"mean_approach_s\": " << s.approach << "}";
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * v.size())) - (p > 0 ? 1 : 0));
  return v[i];
}

}  // namespace

int main(int argc, char** argv) {
  int trials = -1;
  uint64_t seed = 1;
  std::string csv, json, record;
  bool closed_loop = false;
  bool verbose = false;
  int jobs = 1;
  wroma::TrialOptions options;
#ifdef WROMA_HAVE_CLOSED_LOOP
  wroma::ClosedLoopOptions cl;
#endif
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw rgbdvio::ConfigError(a + " needs a value");
        return argv[++i];
      };
      const auto closedOnly = [&]() {
#ifndef WROMA_HAVE_CLOSED_LOOP
        throw rgbdvio::ConfigError(a + ": this build has no closed-loop trial (needs rgbdvio::sim)");
#endif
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
      } else if (a == "--json") {
        json = value();
      } else if (a == "--closed-loop") {
        closedOnly();
        closed_loop = true;
#ifdef WROMA_HAVE_CLOSED_LOOP
      } else if (a == "--record") {
        record = value();
      } else if (a == "--detect-every") {
        cl.detect_every = std::stoi(value());
      } else if (a == "--period") {
        cl.policy.period_s = std::stod(value());
      } else if (a == "--proportional") {
        cl.policy.proportional = true;
      } else if (a == "--combined") {
        cl.policy.combined = true;
      } else if (a == "--walk-horizontal") {
        cl.policy.walk_horizontal = true;
      } else if (a == "--say-distance") {
        cl.policy.say_distance = true;
      } else if (a == "--speech-approach") {
        cl.policy.speech_for_approach = true;
      } else if (a == "--policy") {
        wroma::applyPolicyPreset(value(), &cl);
      } else if (a == "--aim") {
        cl.policy.aim_before_reach = true;
      } else if (a == "--aim-min") {
        cl.policy.aim_min_deg = std::stod(value());
      } else if (a == "--aim-max-pitch") {
        cl.policy.aim_max_pitch_deg = std::stod(value());
      } else if (a == "--no-combined-near") {
        cl.policy.combined_far_only = true;
      } else if (a == "--backward-spoken") {
        cl.policy.backward_near_spoken = true;
      } else if (a == "--lost-pull-back") {
        cl.policy.lost_pull_back = true;
      } else if (a == "--reached-margin") {
        cl.policy.reached_margin = true;
      } else if (a == "--near-spoken-first") {
        cl.policy.near_spoken_first = true;
      } else if (a == "--flow") {
        cl.policy.flow = true;
      } else if (a == "--flow-end") {
        cl.policy.flow_end_m = std::stod(value());
      } else if (a == "--flow-walk-dead") {
        cl.policy.flow_walk_dead_deg = std::stod(value());
      } else if (a == "--flow-aim-dead") {
        cl.policy.flow_aim_dead_deg = std::stod(value());
      } else if (a == "--flow-overshoot") {
        cl.policy.flow_overshoot = std::stod(value());
      } else if (a == "--flow-walk-lead") {
        cl.policy.flow_walk_lead_s = std::stod(value());
      } else if (a == "--flow-reach-after-walk") {
        cl.policy.flow_reach_on_walk = false;
      } else if (a == "--flow-settle") {
        cl.policy.flow_settle_s = std::stod(value());
      } else if (a == "--steer-by-heading") {
        cl.policy.steer_by_heading = true;
      } else if (a == "--pre-tilt") {
        cl.policy.pre_tilt = true;
      } else if (a == "--walk-spoken") {
        cl.policy.walk_spoken = true;
      } else if (a == "--keep-target") {
        cl.policy.keep_target_across_reset = true;
      } else if (a == "--hold-settle") {
        cl.policy.hold_settle_s = std::stod(value());
      } else if (a == "--reached-after") {
        cl.policy.reached_after_commands = std::stoi(value());
      } else if (a == "--aim-by-axes") {
        cl.policy.aim_by_axes = true;
      } else if (a == "--heading-beyond") {
        cl.policy.heading_beyond_m = std::stod(value());
      } else if (a == "--heading-dead") {
        cl.policy.heading_dead_deg = std::stod(value());
      } else if (a == "--aim-dead") {
        cl.policy.aim_axes_dead_deg = std::stod(value());
      } else if (a == "--combined-max") {
        cl.policy.combined_max_deg = std::stod(value());
      } else if (a == "--centre-behind") {
        cl.guidance.centre_behind_surface = std::stod(value());
      } else if (a == "--oracle") {
        cl.oracle = wroma::perceptionOracleFromString(value());
      } else if (a == "--centre-from-extent") {
        cl.guidance.centre_from_extent = true;
      } else if (a == "--behind-lateral") {
        cl.policy.behind_as_lateral = true;
      } else if (a == "--no-walk-while-walking") {
        cl.policy.no_walk_while_walking = true;
      } else if (a == "--hold") {
        cl.policy.proportional = true;
        cl.policy.hold = true;
      } else if (a == "--reached") {
        cl.guidance.reached_distance_m = std::stod(value());
      } else if (a == "--confirm-window") {
        cl.guidance.confirm_window = std::stoi(value());
      } else if (a == "--photo-bowl") {
        cl.glazed_bowl = false;
      } else if (a == "--limit") {
        cl.time_limit_s = std::stod(value());
      } else if (a == "--jobs") {
        jobs = std::stoi(value());
        if (jobs < 1) throw rgbdvio::ConfigError("--jobs: expected >= 1");
      } else if (a == "--verbose") {
        verbose = true;
      } else if (a == "--model") {
        cl.model_path = value();
#endif
      } else {
        throw rgbdvio::ConfigError("unknown argument " + a + " (see --help)");
      }
    }
    if (trials < 0) trials = closed_loop ? 10 : 200;
    if (trials < 1) throw rgbdvio::ConfigError("--trials must be >= 1");
    if (!record.empty() && !closed_loop) throw rgbdvio::ConfigError("--record needs --closed-loop");
    options.validate();
#ifdef WROMA_HAVE_CLOSED_LOOP
    cl.validate();
#endif
  } catch (const std::exception& e) {
    std::cerr << "wroma_trial: " << e.what() << "\n";
    return 2;
  }

  try {
    // Without the device the searcher is the same in both modes (memory only, no pose).
    const auto without = wroma::runTrials(options, trials, seed, false);
    std::vector<Row> rows_without;
    for (const auto& r : without) rows_without.push_back({r.success, r.time_s, r.time_within_reach_s});
    std::vector<Row> rows_with;
    std::vector<std::string> csv_with;
    std::string extra_json;
    std::string csv_header =
        "seed,guided,success,time_s,start_distance_m,final_distance_m,commands,paused_commands,"
        "frames_none,frames_I,frames_II,frames_III,final_pose_error_m,time_within_reach_s";
    if (!closed_loop) {
      const auto with = wroma::runTrials(options, trials, seed, true);
      for (size_t i = 0; i < with.size(); ++i) {
        const auto& r = with[i];
        rows_with.push_back({r.success, r.time_s, r.time_within_reach_s});
        csv_with.push_back(std::to_string(seed + i) + ",1," + std::to_string(r.success) + ',' +
                           std::to_string(r.time_s) + ',' + std::to_string(r.start_distance_m) + ',' +
                           std::to_string(r.final_distance_m) + ',' + std::to_string(r.commands) + ',' +
                           std::to_string(r.paused_commands) + ',' + std::to_string(r.frames_case[0]) + ',' +
                           std::to_string(r.frames_case[1]) + ',' + std::to_string(r.frames_case[2]) + ',' +
                           std::to_string(r.frames_case[3]) + ',' + std::to_string(r.final_pose_error_m) + ',' +
                           std::to_string(r.time_within_reach_s));
      }
      std::printf("W-ROMA simulated trial: %d trials per condition, seeds %llu..%llu, limit %.0f s\n", trials,
                  static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed + trials - 1),
                  options.time_limit_s);
      std::printf("pose drift %.3f m/sqrt(m), yaw %.2f deg/sqrt(m), %.1f dropouts/min; reaction %.2f s\n\n",
                  options.pose_error.position_drift_per_sqrt_m, options.pose_error.yaw_drift_deg_per_sqrt_m,
                  options.pose_error.dropouts_per_min, options.user.reaction_mean_s);
    } else {
#ifdef WROMA_HAVE_CLOSED_LOOP
      csv_header +=
          ",misreadings,haptic_frames_sent,haptic_frames_accepted,detector_frames_bowl_visible,"
          "detector_frames_bowl_detected,detector_false_boxes,init_time_s,estimator_resets,frames,wall_s,"
          "phase_orient_s,phase_walk_s,phase_near_s,phase_final_s,idle_orient_s,idle_walk_s,idle_near_s,"
          "idle_final_s";
      // The device on one core per trial (the cost figure), OpenCV's own threads off:
      // the trial's thread CPU times then hold all of its work.
      cv::setNumThreads(1);
      const auto wall0 = std::chrono::steady_clock::now();
      int visible = 0, detected = 0, false_boxes = 0, det_frames = 0, guid_frames = 0;
      int vis_bin[3] = {0, 0, 0}, det_bin[3] = {0, 0, 0};
      std::vector<double> latency;
      double c_front = 0, c_window = 0, c_det = 0, c_guid = 0, c_render = 0, c_user = 0;
      int frames = 0;
      // The successes' time per search phase (SearchPhaseClock) and, of it, the hand still.
      int phase_n = 0;
      double phase_sum[wroma::kSearchPhases] = {0, 0, 0, 0}, idle_sum[wroma::kSearchPhases] = {0, 0, 0, 0};
      // Trials are independent: `jobs` threads take them in turn (each trial has its own scene,
      // renderer, estimator and detector); the rows come out in seed order.
      std::vector<wroma::ClosedLoopResult> results(static_cast<size_t>(trials));
      std::vector<double> walls(static_cast<size_t>(trials), 0.0);
      std::vector<std::string> logs(static_cast<size_t>(trials));
      std::vector<std::string> errors(static_cast<size_t>(trials));
      std::atomic<int> next{0};
      std::mutex print_mutex;
      const auto worker = [&]() {
        for (int i = next++; i < trials; i = next++) {
          const auto t0 = std::chrono::steady_clock::now();
          std::vector<wroma::ClosedLoopCommand> cmds;
          std::ostringstream log;
          try {
            results[i] = wroma::runClosedLoopTrial(cl, seed + i, i == 0 ? record : std::string(), i == 0 ? &cmds : nullptr,
                                                   verbose ? (jobs == 1 ? static_cast<std::ostream*>(&std::cerr) : &log)
                                                           : nullptr);
          } catch (const std::exception& e) {
            errors[i] = e.what();
          }
          walls[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (jobs > 1 && verbose) {
            const std::lock_guard<std::mutex> lock(print_mutex);
            std::cerr << log.str();
          }
        }
      };
      std::vector<std::thread> pool;
      for (int j = 1; j < std::min(jobs, trials); ++j) pool.emplace_back(worker);
      worker();
      for (auto& th : pool) th.join();
      for (int i = 0; i < trials; ++i) {
        if (!errors[i].empty()) throw std::runtime_error("trial of seed " + std::to_string(seed + i) + ": " + errors[i]);
      }
      for (int i = 0; i < trials; ++i) {
        const auto& r = results[i];
        const double wall = walls[i];
        rows_with.push_back({r.success, r.time_s, r.time_within_reach_s});
        visible += r.detector_frames_bowl_visible;
        detected += r.detector_frames_bowl_detected;
        false_boxes += r.detector_false_boxes;
        for (int k = 0; k < 3; ++k) vis_bin[k] += r.visible_by_range[k], det_bin[k] += r.detected_by_range[k];
        det_frames += r.cost.detector_frames;
        guid_frames += r.cost.guidance_frames;
        latency.insert(latency.end(), r.cost.latency_ms.begin(), r.cost.latency_ms.end());
        c_front += r.cost.frontend_ms, c_window += r.cost.window_ms, c_det += r.cost.detector_ms;
        c_guid += r.cost.guidance_ms, c_render += r.cost.render_ms, c_user += r.cost.user_ms;
        frames += r.cost.frames;
        char line[1024];
        std::snprintf(line, sizeof(line),
                      "%llu,1,%d,%.3f,%.3f,%.3f,%d,%d,%d,%d,%d,%d,%.3f,%.3f,%d,%d,%d,%d,%d,%d,%.3f,%d,%d,%.1f",
                      static_cast<unsigned long long>(seed + i), r.success, r.time_s, r.start_distance_m,
                      r.final_distance_m, r.commands, r.paused_commands, r.frames_case[0], r.frames_case[1],
                      r.frames_case[2], r.frames_case[3], r.final_pose_error_m, r.time_within_reach_s, r.misreadings,
                      r.haptic_frames_sent, r.haptic_frames_accepted, r.detector_frames_bowl_visible,
                      r.detector_frames_bowl_detected, r.detector_false_boxes, r.init_time_s, r.estimator_resets,
                      r.cost.frames, wall);
        std::string row = line;
        for (const double* v : {r.phase_s, r.phase_idle_s}) {
          for (int p = 0; p < wroma::kSearchPhases; ++p) {
            char cell[32];
            std::snprintf(cell, sizeof(cell), ",%.2f", v[p]);
            row += cell;
          }
        }
        csv_with.push_back(row);
        if (r.success) {
          ++phase_n;
          for (int p = 0; p < wroma::kSearchPhases; ++p) phase_sum[p] += r.phase_s[p], idle_sum[p] += r.phase_idle_s[p];
        }
        std::fprintf(stderr,
                     "wroma_trial: closed-loop trial %d/%d (seed %llu): %s in %.1f s, %d commands, bowl detected "
                     "on %d of %d detector frames it was in view, pose error %.2f m; %.0f s wall\n",
                     i + 1, trials, static_cast<unsigned long long>(seed + i), r.success ? "reached" : "failed",
                     r.time_s, r.commands, r.detector_frames_bowl_detected, r.detector_frames_bowl_visible,
                     r.final_pose_error_m, wall);
      }
      const double wall_all = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      timespec cpu_ts{};
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &cpu_ts);
      const double cpu_all = static_cast<double>(cpu_ts.tv_sec) + 1e-9 * static_cast<double>(cpu_ts.tv_nsec);
      double mean_lat = 0.0;
      for (double x : latency) mean_lat += x;
      if (!latency.empty()) mean_lat /= latency.size();
      const double device = c_front + c_window + c_det + c_guid;
      std::printf("W-ROMA closed-loop trial: %d trials per condition, seeds %llu..%llu, limit %.0f s\n", trials,
                  static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed + trials - 1),
                  cl.time_limit_s);
      std::printf("policy: period %.2f s, pattern %u ms%s%s%s%s; NanoDet on every %d-th frame\n", cl.policy.period_s,
                  cl.policy.pattern_ms, cl.policy.proportional ? ", proportional" : "",
                  cl.policy.combined ? ", combined" : "", cl.policy.speech_for_approach ? ", speech for approach" : "",
                  cl.policy.say_distance ? ", distance in every sentence" : "", cl.detect_every);
      if (cl.policy.walk_horizontal) std::printf("policy: far away the spoken distance is the horizontal one\n");
      std::printf("policy: hold %s, behind as lateral %s, no walk while walking %s, aim before reach %s (beyond %.0f "
                  "deg off the axis, max pitch %.0f deg); confirm window %d; bowl %s\n",
                  cl.policy.hold ? "on" : "off", cl.policy.behind_as_lateral ? "on" : "off",
                  cl.policy.no_walk_while_walking ? "on" : "off", cl.policy.aim_before_reach ? "on" : "off",
                  cl.policy.aim_min_deg, cl.policy.aim_max_pitch_deg, cl.guidance.confirm_window, cl.glazed_bowl ? "glazed" : "photograph");
      std::printf("policy: no combined near %s, backward spoken near %s, pull back when lost near %s, reached "
                  "margin %s, near spoken first %s, steer by heading %s (beyond %.1f m, forward within %.0f deg), aim by "
                  "axes %s, pre-tilt %s, walk spoken %s, keep target across resets %s; stored bowl "
                  "%.2f of the box width behind the surface, from the extent %s\n",
                  cl.policy.combined_far_only ? "on" : "off", cl.policy.backward_near_spoken ? "on" : "off",
                  cl.policy.lost_pull_back ? "on" : "off", cl.policy.reached_margin ? "on" : "off",
                  cl.policy.near_spoken_first ? "on" : "off", cl.policy.steer_by_heading ? "on" : "off",
                  cl.policy.heading_beyond_m, cl.policy.heading_dead_deg, cl.policy.aim_by_axes ? "on" : "off",
                  cl.policy.pre_tilt ? "on" : "off", cl.policy.walk_spoken ? "on" : "off",
                  cl.policy.keep_target_across_reset ? "on" : "off", cl.guidance.centre_behind_surface,
                  cl.guidance.centre_from_extent ? "on" : "off");
      if (cl.policy.flow) {
        std::printf("policy: flow dialogue (walk ends %.2f m from the bowl, turns while walking beyond %.0f deg, aim "
                    "beyond %.0f deg, reach x%.2f, walk lead %.2f s, reach %s, settle %.2f s)\n",
                    cl.policy.flow_end_m, cl.policy.flow_walk_dead_deg, cl.policy.flow_aim_dead_deg,
                    cl.policy.flow_overshoot, cl.policy.flow_walk_lead_s,
                    cl.policy.flow_reach_on_walk ? "said during the walk" : "after the walk", cl.policy.flow_settle_s);
      }
      const auto pct = [](int x, int n) { return n ? 100.0 * x / n : 0.0; };
      std::printf(
          "detection: bowl boxed on %d of %d detector frames with the bowl in view (%.1f%%; < 1.5 m %d/%d "
          "%.0f%%, 1.5-3 m %d/%d %.0f%%, >= 3 m %d/%d %.0f%%), %d bowl boxes elsewhere\n",
          detected, visible, pct(detected, visible), det_bin[0], vis_bin[0], pct(det_bin[0], vis_bin[0]), det_bin[1],
          vis_bin[1], pct(det_bin[1], vis_bin[1]), det_bin[2], vis_bin[2], pct(det_bin[2], vis_bin[2]), false_boxes);
      std::printf(
          "cost: %.0f s wall, %.0f s process CPU (%d jobs) for %d trials (%d frames); device per frame: front end "
          "%.1f ms, window %.1f ms, "
          "detector %.1f ms per run (%d runs), guidance %.2f ms; simulator: render %.1f ms, user+IMU %.1f ms\n",
          wall_all, cpu_all, jobs, trials, frames, c_front / frames, c_window / frames, det_frames ? c_det / det_frames : 0.0,
          det_frames, c_guid / std::max(1, guid_frames), c_render / frames, c_user / frames);
      std::printf(
          "latency frame -> command: mean %.1f ms, p99 %.1f ms (%zu commands); CPU share of the device: "
          "front end %.0f%%, window %.0f%%, detector %.0f%%, guidance %.1f%%\n",
          mean_lat, percentile(latency, 0.99), latency.size(), 100 * c_front / device, 100 * c_window / device,
          100 * c_det / device, 100 * c_guid / device);
      std::string phase_json = "  \"phases_s\": {\"successes\": " + std::to_string(phase_n);
      std::printf("phases (mean over the %d successes, s; of it the hand still):", phase_n);
      for (int p = 0; p < wroma::kSearchPhases; ++p) {
        const double m = phase_n ? phase_sum[p] / phase_n : 0.0, idle = phase_n ? idle_sum[p] / phase_n : 0.0;
        const char* name = wroma::toString(static_cast<wroma::SearchPhase>(p));
        std::printf("%s %s %.1f (%.1f still)", p ? "," : "", name, m, idle);
        char cell[128];
        std::snprintf(cell, sizeof(cell), ", \"%s\": %.3f, \"%s_still\": %.3f", name, m, name, idle);
        phase_json += cell;
      }
      phase_json += "},\n";
      std::printf("\n\n");
      char buf[4096];
      std::snprintf(
          buf, sizeof(buf),
          "  \"detection\": {\"frames_bowl_visible\": %d, \"frames_bowl_detected\": %d, \"rate\": %.4f, "
          "\"false_boxes\": %d, \"by_range_m\": {\"below_1.5\": [%d, %d], \"1.5_to_3\": [%d, %d], "
          "\"from_3\": [%d, %d]}},\n  \"cost\": {\"wall_s\": %.1f, \"process_cpu_s\": %.1f, \"jobs\": %d, \"frames\": %d, \"frontend_ms_per_frame\": "
          "%.2f, \"window_ms_per_frame\": %.2f, \"detector_ms_per_run\": %.2f, \"detector_runs\": %d, "
          "\"guidance_ms_per_run\": %.3f, \"render_ms_per_frame\": %.2f, \"latency_mean_ms\": %.2f, "
          "\"latency_p99_ms\": %.2f},\n  \"policy\": {\"period_s\": %.3f, \"pattern_ms\": %u, "
          "\"proportional\": %s, \"combined\": %s, \"speech_for_approach\": %s, \"say_distance\": %s, "
          "\"walk_horizontal\": %s, \"hold\": %s, \"behind_as_lateral\": %s, \"no_walk_while_walking\": %s, "
          "\"aim_before_reach\": %s, \"aim_min_deg\": %.1f, \"aim_max_pitch_deg\": %.1f, \"combined_far_only\": %s, "
          "\"backward_near_spoken\": %s, \"lost_pull_back\": %s, \"reached_margin\": %s, \"confirm_window\": %d, "
          "\"glazed_bowl\": %s, \"detect_every\": %d, \"near_spoken_first\": %s, \"steer_by_heading\": %s, "
          "\"heading_beyond_m\": %.2f, \"heading_dead_deg\": %.1f, \"aim_by_axes\": %s, \"pre_tilt\": %s, \"walk_spoken\": %s, "
          "\"keep_target_across_reset\": %s, "
          "\"centre_behind_surface\": %.3f, \"centre_from_extent\": %s, \"flow\": %s, \"flow_end_m\": %.2f, "
          "\"flow_walk_dead_deg\": %.1f, \"flow_aim_dead_deg\": %.1f, \"flow_overshoot\": %.2f, "
          "\"flow_walk_lead_s\": %.2f, \"flow_reach_on_walk\": %s, \"flow_settle_s\": %.2f, \"oracle\": \"%s\"},\n",
          visible, detected, visible ? static_cast<double>(detected) / visible : 0.0, false_boxes, det_bin[0],
          vis_bin[0], det_bin[1], vis_bin[1], det_bin[2], vis_bin[2], wall_all, cpu_all, jobs, frames, c_front / frames,
          c_window / frames, det_frames ? c_det / det_frames : 0.0, det_frames, c_guid / std::max(1, guid_frames),
          c_render / frames, mean_lat, percentile(latency, 0.99), cl.policy.period_s, cl.policy.pattern_ms,
          cl.policy.proportional ? "true" : "false", cl.policy.combined ? "true" : "false",
          cl.policy.speech_for_approach ? "true" : "false", cl.policy.say_distance ? "true" : "false",
          cl.policy.walk_horizontal ? "true" : "false", cl.policy.hold ? "true" : "false",
          cl.policy.behind_as_lateral ? "true" : "false", cl.policy.no_walk_while_walking ? "true" : "false",
          cl.policy.aim_before_reach ? "true" : "false", cl.policy.aim_min_deg, cl.policy.aim_max_pitch_deg,
          cl.policy.combined_far_only ? "true" : "false", cl.policy.backward_near_spoken ? "true" : "false",
          cl.policy.lost_pull_back ? "true" : "false", cl.policy.reached_margin ? "true" : "false",
          cl.guidance.confirm_window, cl.glazed_bowl ? "true" : "false", cl.detect_every,
          cl.policy.near_spoken_first ? "true" : "false", cl.policy.steer_by_heading ? "true" : "false",
          cl.policy.heading_beyond_m, cl.policy.heading_dead_deg, cl.policy.aim_by_axes ? "true" : "false",
          cl.policy.pre_tilt ? "true" : "false", cl.policy.walk_spoken ? "true" : "false",
          cl.policy.keep_target_across_reset ? "true" : "false", cl.guidance.centre_behind_surface,
          cl.guidance.centre_from_extent ? "true" : "false", cl.policy.flow ? "true" : "false", cl.policy.flow_end_m,
          cl.policy.flow_walk_dead_deg, cl.policy.flow_aim_dead_deg, cl.policy.flow_overshoot,
          cl.policy.flow_walk_lead_s, cl.policy.flow_reach_on_walk ? "true" : "false", cl.policy.flow_settle_s,
          wroma::toString(cl.oracle));
      extra_json = std::string(buf) + phase_json;
#endif
    }
    const Summary a = summarizeRows(rows_with);
    const Summary b = summarizeRows(rows_without);
    printTable(a, b);
    std::printf("\n(times over successful trials; approach = until the hand is first within arm's reach, %.1f m)\n",
                options.user.arm_reach_m);
    if (!csv.empty()) {
      std::ofstream f(csv);
      if (!f) throw rgbdvio::DataError("cannot write " + csv);
      f << csv_header << '\n';
      for (const auto& line : csv_with) f << line << '\n';
      for (size_t i = 0; i < without.size(); ++i) {
        const auto& r = without[i];
        f << seed + i << ",0," << r.success << ',' << r.time_s << ',' << r.start_distance_m << ',' << r.final_distance_m
          << ',' << r.commands << ',' << r.paused_commands << ',' << r.frames_case[0] << ',' << r.frames_case[1] << ','
          << r.frames_case[2] << ',' << r.frames_case[3] << ',' << r.final_pose_error_m << ',' << r.time_within_reach_s
          << '\n';
      }
    }
    if (!json.empty()) {
      std::ofstream f(json);
      if (!f) throw rgbdvio::DataError("cannot write " + json);
      f << "{\n  \"closed_loop\": " << (closed_loop ? "true" : "false") << ",\n  \"trials\": " << trials
        << ",\n  \"seed\": " << seed << ",\n  \"success_rate\": " << a.rate << ",\n  \"mean_time_s\": " << a.mean
        << ",\n  \"without_success_rate\": " << b.rate << ",\n  \"without_mean_time_s\": " << b.mean << ",\n"
        << extra_json;
      jsonSummary(f, "with", a);
      f << ",\n";
      jsonSummary(f, "without", b);
      f << "\n}\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "wroma_trial: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
