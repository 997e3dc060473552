// rgbdvio_run: runs the estimator over a dataset (project format, EuRoC, TUM RGB-D, ROS bag when
// built with it) and writes the trajectory; with --gt it evaluates it at once.
// Exit codes: 0 success, 2 bad arguments or input, 3 the estimator never initialized.
#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/eval/report.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/fault_injection.h>
#include <rgbdvio/io/prefetching_reader.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/sim_config.h>
#include <rgbdvio/sim/simulated_dataset.h>

#include <opencv2/core/utility.hpp>

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitNoInit = 3;

const char* kUsage =
    "usage: rgbdvio_run DATASET --out TRAJ.tum [options]\n"
    "\n"
    "Runs RGBD-VIO over DATASET (a folder in the project's format, a EuRoC ASL folder, a TUM RGB-D\n"
    "folder, or a ROS1 .bag when built with rosbag support) and writes the estimated body\n"
    "trajectory (TUM format; VINS csv with --csv).\n"
    "\n"
    "DATASET sim:NAME (a built-in trajectory of rgbdvio_sim, e.g. sim:handheld_loop) or\n"
    "sim:FILE.yaml (an rgbdvio_sim config) simulates the sequence in memory while it runs:\n"
    "frames rendered on demand, nothing written to disk, constant memory for any length.\n"
    "\n"
    "options:\n"
    "  --config FILE    VINS-style YAML calibration (camera, extrinsics, IMU noise, depth range);\n"
    "                   default: the calibration the dataset carries\n"
    "  --out FILE       trajectory output, TUM format (required)\n"
    "  --csv FILE       also write the VINS csv output format (t_ns, p, q(w,x,y,z), v)\n"
    "  --mode M         rgbdvio (default) | fixed_depth | no_depth | epnp_init\n"
    "  --gt FILE        ground truth (TUM or VINS csv): print ATE/RPE at the end; default: the\n"
    "                   dataset's own ground truth when it has one\n"
    "  --no-gt          do not evaluate even if the dataset has a ground truth\n"
    "  --json FILE      write the run's summary (and the evaluation) as JSON\n"
    "  --estimate-td    estimate the camera-IMU time offset online\n"
    "  --threads N      solver threads (default 1)\n"
    "  --options FILE   estimator options from YAML (name: value, dotted or nested names)\n"
    "  --set NAME=VALUE one estimator option, after --options (repeatable), e.g.\n"
    "                   --set window_size=12 --set tracker.max_features=200\n"
    "  --print-options  print every estimator option with its value and exit\n"
    "  --faults SPEC    inject sensor faults while reading (robustness tests), e.g.\n"
    "                   drop=10:11,depth_outage=5:8,blank=12:14,imu_gap=3:3.3,td_ms=20,\n"
    "                   extrinsic_deg=1.5,depth_scale=0.02,blur_px=6,frame_jitter_ms=2\n"
    "                   (docs/robustness.md lists every key)\n"
    "  --timing-csv F   per-frame log: t, status, stage times, resident memory, t_d\n"
    "  --no-prefetch    decode images on the estimator's thread (default: one frame decoder\n"
    "                   thread runs ahead, so decoding overlaps with estimation)\n"
    "  --max-frames N   stop after N frames\n"
    "  --sim-duration S with sim:, simulate S seconds (built-in trajectories repeat their laps)\n"
    "  --sim-seed N     with sim:, the simulation's seed (default 1)\n"
    "  --quiet          no progress lines\n"
    "  -h, --help       show this help\n"
    "\n"
    "exit codes: 0 success, 2 bad arguments or unreadable input, 3 never initialized\n";

struct Arguments {
  std::string dataset;
  std::string config;
  std::string out;
  std::string csv;
  std::string gt;
  std::string json;
  bool no_gt = false;
  bool quiet = false;
  bool estimate_td = false;
  bool print_options = false;
  std::string options_file;
  std::string faults;
  std::string timing_csv;
  bool prefetch = true;
  std::vector<std::string> option_assignments;
  int threads = 1;
  long max_frames = -1;
  std::string sim_duration;
  std::string sim_seed;
  rgbdvio::EstimatorMode mode = rgbdvio::EstimatorMode::rgbdvio;
};

long parseInt(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || v < 0) {
    throw rgbdvio::ConfigError(flag + ": expected a non-negative integer, got '" + text + "'");
  }
  return v;
}

bool parseArguments(int argc, char** argv, Arguments* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw rgbdvio::ConfigError(s + ": expected a value after it");
      return argv[++i];
    };
    if (s == "-h" || s == "--help") return false;
    if (s == "--config") {
      a->config = value();
    } else if (s == "--out") {
      a->out = value();
    } else if (s == "--csv") {
      a->csv = value();
    } else if (s == "--mode") {
      a->mode = rgbdvio::parseEstimatorMode(value());
    } else if (s == "--gt") {
      a->gt = value();
    } else if (s == "--no-gt") {
      a->no_gt = true;
    } else if (s == "--json") {
      a->json = value();
    } else if (s == "--estimate-td") {
      a->estimate_td = true;
    } else if (s == "--threads") {
      a->threads = static_cast<int>(parseInt(s, value()));
    } else if (s == "--options") {
      a->options_file = value();
    } else if (s == "--set") {
      a->option_assignments.push_back(value());
    } else if (s == "--faults") {
      a->faults = value();
    } else if (s == "--no-prefetch") {
      a->prefetch = false;
    } else if (s == "--timing-csv") {
      a->timing_csv = value();
    } else if (s == "--print-options") {
      a->print_options = true;
    } else if (s == "--max-frames") {
      a->max_frames = parseInt(s, value());
    } else if (s == "--sim-duration") {
      a->sim_duration = value();
    } else if (s == "--sim-seed") {
      a->sim_seed = value();
    } else if (s == "--quiet") {
      a->quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      throw rgbdvio::ConfigError("unknown option '" + s + "' (see --help)");
    } else if (a->dataset.empty()) {
      a->dataset = s;
    } else {
      throw rgbdvio::ConfigError("unexpected argument '" + s + "' (one DATASET only)");
    }
  }
  if (a->dataset.empty()) throw rgbdvio::ConfigError("missing DATASET (see --help)");
  if (a->out.empty() && !a->print_options) throw rgbdvio::ConfigError("missing --out TRAJ.tum (see --help)");
  if (a->threads < 1) throw rgbdvio::ConfigError("--threads must be at least 1");
  const bool sim = a->dataset.rfind("sim:", 0) == 0;
  if (!sim && (!a->sim_duration.empty() || !a->sim_seed.empty())) {
    throw rgbdvio::ConfigError("--sim-duration and --sim-seed need a sim: DATASET (see --help)");
  }
  if (sim && !a->config.empty()) {
    throw rgbdvio::ConfigError("--config does not apply to a sim: DATASET (the simulation gives the calibration)");
  }
  return true;
}

// DATASET "sim:NAME" or "sim:FILE.yaml" with --sim-duration / --sim-seed → the simulator config.
rgbdvio::sim::SimConfig simConfigFor(const Arguments& a) {
  rgbdvio::sim::SimConfig cfg;
  const std::string what = a.dataset.substr(4);
  const auto ends_with = [&](const char* ext) {
    const std::string e(ext);
    return what.size() > e.size() && what.compare(what.size() - e.size(), e.size(), e) == 0;
  };
  if (ends_with(".yaml") || ends_with(".yml")) {
    cfg.loadYaml(what);
  } else if (!what.empty()) {
    cfg.builtin = what;
  }
  if (!a.sim_duration.empty()) {
    char* end = nullptr;
    const double d = std::strtod(a.sim_duration.c_str(), &end);
    if (end != a.sim_duration.c_str() + a.sim_duration.size() || !(d > 0.0) || !std::isfinite(d)) {
      throw rgbdvio::ConfigError("--sim-duration: expected a positive number of seconds, got '" + a.sim_duration + "'");
    }
    cfg.sequence.duration_s = d;
  }
  if (!a.sim_seed.empty()) cfg.seed = static_cast<uint64_t>(parseInt("--sim-seed", a.sim_seed));
  cfg.validate();
  return cfg;
}

// Mean, median and 99th percentile of a list of milliseconds.
struct Percentiles {
  double mean = 0.0, p50 = 0.0, p99 = 0.0, max = 0.0;
  size_t n = 0;
};
Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  p.mean = sum / static_cast<double>(v.size());
  p.p50 = v[v.size() / 2];
  p.p99 = v[std::min(v.size() - 1, static_cast<size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1)];
  p.max = v.back();
  return p;
}

double residentMemoryMb() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  statm >> pages_total >> pages_resident;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double peakMemoryMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

std::string fmt(double v, int digits = 3) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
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
    std::cerr << "rgbdvio_run: " << e.what() << "\n";
    return kExitBadInput;
  }
  cv::setNumThreads(1);  // deterministic and single-core by default, as measured
  // OpenCV's corner detector allocates large temporaries every frame; without this glibc returns
  // them to the kernel each time and the page faults cost more than the detection
  // (docs/frontend.md, bench_frontend --no-malloc-tuning).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);

  try {
    rgbdvio::DatasetOpenOptions open;
    open.calibration_path = args.config;
    std::unique_ptr<rgbdvio::DatasetReader> reader;
    if (args.dataset.rfind("sim:", 0) == 0) {
      // The renderer is the slow half here: prefetching runs it on a second thread.
      reader = std::make_unique<rgbdvio::sim::SimulatedDataset>(simConfigFor(args), args.quiet ? nullptr : &std::cerr);
    } else {
      reader = rgbdvio::openDataset(args.dataset, open);
    }
    if (args.prefetch) reader = std::make_unique<rgbdvio::PrefetchingReader>(std::move(reader));
    rgbdvio::FaultInjectingReader* faulty = nullptr;
    if (!args.faults.empty()) {
      auto wrapped =
          std::make_unique<rgbdvio::FaultInjectingReader>(std::move(reader), rgbdvio::parseFaultPlan(args.faults));
      faulty = wrapped.get();
      reader = std::move(wrapped);
    }
    const rgbdvio::SensorCalibration* cal = reader->calibration();
    if (cal == nullptr) {
      throw rgbdvio::ConfigError(args.dataset + ": the dataset carries no calibration; give one with --config FILE");
    }
    rgbdvio::EstimatorOptions options;
    options.mode = args.mode;
    options.imu_noise = cal->imu_noise;
    options.g_norm = cal->g_norm;
    options.td_s = cal->td_s;
    options.estimate_td = args.estimate_td;
    options.min_depth_m = cal->depth.min_depth_m;
    options.max_depth_m = cal->depth.max_depth_m;
    options.near_depth_m = cal->depth.near_depth_m;
    options.tracker.depth.min_depth_m = cal->depth.min_depth_m;
    options.tracker.depth.max_depth_m = cal->depth.max_depth_m;
    options.num_threads = args.threads;
    if (!args.options_file.empty()) rgbdvio::loadEstimatorOptions(args.options_file, &options);
    for (const std::string& a : args.option_assignments) rgbdvio::setEstimatorOptionAssignment(&options, a);
    options.validate();
    if (args.print_options) {
      for (const std::string& line : rgbdvio::describeEstimatorOptions(options)) std::cout << line << "\n";
      return 0;
    }
    rgbdvio::Estimator estimator(cal->camera, cal->T_b_c, options);

    if (!args.quiet) {
      std::cerr << "rgbdvio_run: " << reader->description() << "\n"
                << "rgbdvio_run: mode " << rgbdvio::toString(args.mode) << ", calibration " << cal->source << "\n";
    }
    rgbdvio::Trajectory trajectory;
    std::map<std::string, long> status_counts;
    std::vector<double> frame_ms, frontend_ms, kf_opt_ms, marg_ms, refine_ms;
    int64_t first_frame_t = -1;
    int64_t last_frame_t = -1;
    long frames = 0;
    std::string last_message;
    std::string last_status = "none";
    std::ofstream timing_log;
    if (!args.timing_csv.empty()) {
      timing_log.open(args.timing_csv);
      if (!timing_log) throw rgbdvio::DataError(args.timing_csv + ": cannot write");
      timing_log << "t_s,status,keyframe,total_ms,frontend_ms,optimization_ms,marginalization_ms,refinement_ms,"
                    "features,features_with_depth,resident_mb,td_ms\n";
    }
    // Time without a pose after the first initialization (re-initializations after a loss).
    double lost_s = 0.0;
    int64_t prev_frame_t = -1;
    bool was_initialized = false;
    const auto wall0 = std::chrono::steady_clock::now();
    rgbdvio::SensorEvent ev;
    while (reader->next(&ev)) {
      if (ev.kind == rgbdvio::SensorEvent::Kind::imu) {
        estimator.addImu(ev.imu);
        continue;
      }
      if (args.max_frames >= 0 && frames >= args.max_frames) break;
      const rgbdvio::EstimatorResult r = estimator.addFrame(ev.frame);
      ++frames;
      if (first_frame_t < 0) first_frame_t = ev.frame.t_ns;
      last_frame_t = ev.frame.t_ns;
      ++status_counts[rgbdvio::toString(r.status)];
      if (was_initialized && !r.has_pose && prev_frame_t >= 0) {
        lost_s += 1e-9 * static_cast<double>(ev.frame.t_ns - prev_frame_t);
      }
      was_initialized = was_initialized || r.has_pose;
      prev_frame_t = ev.frame.t_ns;
      if (timing_log.is_open()) {
        timing_log << fmt(1e-9 * static_cast<double>(ev.frame.t_ns - first_frame_t), 4) << ","
                   << rgbdvio::toString(r.status) << "," << (r.is_keyframe ? 1 : 0) << "," << fmt(r.timing.total_ms)
                   << "," << fmt(r.timing.frontend_ms) << "," << fmt(r.timing.optimization_ms) << ","
                   << fmt(r.timing.marginalization_ms) << "," << fmt(r.timing.refinement_ms) << "," << r.num_features
                   << "," << r.num_features_with_depth << "," << fmt(residentMemoryMb(), 1) << ","
                   << fmt(1e3 * r.td_s) << "\n";
      }
      frame_ms.push_back(r.timing.total_ms);
      frontend_ms.push_back(r.timing.frontend_ms);
      if (r.is_keyframe && r.has_pose) kf_opt_ms.push_back(r.timing.optimization_ms);
      if (r.timing.marginalization_ms > 0.0) marg_ms.push_back(r.timing.marginalization_ms);
      if (r.timing.refinement_ms > 0.0) refine_ms.push_back(r.timing.refinement_ms);
      if (r.has_pose) {
        rgbdvio::StampedPose p;
        p.t_ns = r.state.t_ns;
        p.T_w_b = r.state.T_w_b();
        p.v_w_b = r.state.v_w_b;
        if (trajectory.empty() || p.t_ns > trajectory.back().t_ns) trajectory.push_back(p);
      }
      if (!r.message.empty() && r.message.find("reset") != std::string::npos && !args.quiet) {
        std::cerr << "rgbdvio_run: t=" << fmt(1e-9 * static_cast<double>(r.t_ns)) << " s: " << r.message << "\n";
      }
      last_message = r.message;
      last_status = rgbdvio::toString(r.status);
      if (!args.quiet && frames % 300 == 0) {
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        std::cerr << "rgbdvio_run: frame " << frames << "/" << reader->frameCount() << "  "
                  << rgbdvio::toString(r.status) << "  " << fmt(frames / std::max(wall, 1e-9), 1) << " frames/s\n";
      }
    }
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    rgbdvio::writeTumTrajectory(args.out, trajectory);
    if (!args.csv.empty()) rgbdvio::writeVinsCsvTrajectory(args.csv, trajectory);

    const rgbdvio::EstimatorStats& st = estimator.stats();
    const double seq_s = first_frame_t >= 0 ? 1e-9 * static_cast<double>(last_frame_t - first_frame_t) : 0.0;
    const double sum_frame_ms = [&] {
      double s = 0.0;
      for (double x : frame_ms) s += x;
      return s;
    }();
    const double rtf = sum_frame_ms > 0.0 ? seq_s / (1e-3 * sum_frame_ms) : 0.0;
    const Percentiles pf = percentiles(frame_ms), pfe = percentiles(frontend_ms), pko = percentiles(kf_opt_ms),
                      pm = percentiles(marg_ms), pr = percentiles(refine_ms);
    const double init_s =
        st.first_pose_t_ns >= 0 ? 1e-9 * static_cast<double>(st.first_pose_t_ns - first_frame_t) : -1.0;

    std::ostringstream summary;
    summary << "frames " << frames << ", keyframes " << st.keyframes << ", poses written " << trajectory.size()
            << ", resets " << st.resets << "\n";
    summary << "time to initialize " << (init_s >= 0 ? fmt(init_s, 2) + " s" : std::string("never")) << " ("
            << st.init_attempts << " attempts)\n";
    // The run's peak, before the evaluation loads the ground truth (360 000 poses for 30 min).
    const double run_peak_mb = peakMemoryMb();
    summary << "status:";
    for (const auto& [name, count] : status_counts) summary << " " << name << " " << count;
    summary << "\n";
    summary << "time per frame [ms]: mean " << fmt(pf.mean, 2) << ", p50 " << fmt(pf.p50, 2) << ", p99 "
            << fmt(pf.p99, 2) << " (front end mean " << fmt(pfe.mean, 2) << ", p99 " << fmt(pfe.p99, 2) << ")\n";
    summary << "keyframe optimization [ms]: mean " << fmt(pko.mean, 2) << ", p99 " << fmt(pko.p99, 2)
            << "; marginalization mean " << fmt(pm.mean, 2) << "; non-keyframe refinement mean " << fmt(pr.mean, 2)
            << "\n";
    summary << "sequence " << fmt(seq_s, 2) << " s processed in " << fmt(1e-3 * sum_frame_ms, 2)
            << " s of estimator time (real-time factor " << fmt(rtf, 1) << "x; wall " << fmt(wall_s, 2)
            << " s with I/O), peak memory " << fmt(run_peak_mb, 1) << " MB\n";
    summary << "IMU samples refused " << st.imu_rejected << ", late " << st.imu_late << "; frames refused "
            << st.frames_rejected << "\n";
    std::cout << summary.str();

    std::string eval_json;
    std::optional<rgbdvio::Trajectory> gt;
    rgbdvio::TrajectoryFormat gt_format = rgbdvio::TrajectoryFormat::tum;
    if (!args.no_gt) {
      if (!args.gt.empty()) {
        gt = rgbdvio::readTrajectory(args.gt, &gt_format);
      } else {
        gt = reader->groundTruth();
      }
    }
    double ate = -1.0;
    if (gt && trajectory.size() >= 3) {
      try {
        const rgbdvio::EvaluationResult ev_res = rgbdvio::evaluateTrajectory(*gt, trajectory);
        rgbdvio::EvaluationInfo info;
        info.gt_path = args.gt.empty() ? args.dataset + " (ground truth)" : args.gt;
        info.est_path = args.out;
        info.gt_format = gt_format == rgbdvio::TrajectoryFormat::tum ? "tum" : "vins_csv";
        info.est_format = "tum";
        info.gt_poses = gt->size();
        info.est_poses = trajectory.size();
        std::cout << rgbdvio::evaluationText(ev_res, info);
        eval_json = rgbdvio::evaluationJson(ev_res, info);
        ate = ev_res.ate.position_m.rmse;
      } catch (const rgbdvio::Error& e) {
        std::cout << "evaluation failed: " << e.what() << "\n";
      }
    }
    if (!args.json.empty()) {
      std::ofstream js(args.json);
      js << "{\n  \"dataset\": \"" << args.dataset << "\",\n  \"mode\": \"" << rgbdvio::toString(args.mode)
         << "\",\n  \"frames\": " << frames << ",\n  \"keyframes\": " << st.keyframes
         << ",\n  \"resets\": " << st.resets << ",\n  \"init_attempts\": " << st.init_attempts
         << ",\n  \"time_to_init_s\": " << init_s << ",\n  \"sequence_s\": " << seq_s
         << ",\n  \"real_time_factor\": " << rtf << ",\n  \"mean_ms_per_frame\": " << pf.mean
         << ",\n  \"p50_ms_per_frame\": " << pf.p50 << ",\n  \"p99_ms_per_frame\": " << pf.p99
         << ",\n  \"mean_frontend_ms\": " << pfe.mean << ",\n  \"p99_frontend_ms\": " << pfe.p99
         << ",\n  \"mean_keyframe_optimization_ms\": " << pko.mean
         << ",\n  \"p99_keyframe_optimization_ms\": " << pko.p99 << ",\n  \"peak_memory_mb\": " << run_peak_mb
         << ",\n  \"peak_memory_with_evaluation_mb\": " << peakMemoryMb()
         << ",\n  \"mean_marginalization_ms\": " << pm.mean << ",\n  \"mean_refinement_ms\": " << pr.mean
         << ",\n  \"estimator_s\": " << 1e-3 * sum_frame_ms << ",\n  \"wall_s\": " << wall_s
         << ",\n  \"lost_s\": " << lost_s << ",\n  \"final_status\": \"" << last_status << "\""
         << ",\n  \"poses\": " << trajectory.size();
      if (faulty != nullptr) {
        const rgbdvio::FaultCounts& fc = faulty->counts();
        js << ",\n  \"faults\": \"" << faulty->plan().describe()
           << "\",\n  \"faults_injected\": {\"frames_dropped\": " << fc.frames_dropped
           << ", \"depth_removed\": " << fc.depth_removed << ", \"images_blanked\": " << fc.images_blanked
           << ", \"imu_dropped\": " << fc.imu_dropped << ", \"frames_blurred\": " << fc.frames_blurred << "}";
      }
      for (const auto& [name, count] : status_counts) js << ",\n  \"status_" << name << "\": " << count;
      if (ate >= 0.0) js << ",\n  \"ate_rmse_m\": " << ate;
      if (!eval_json.empty()) js << ",\n  \"evaluation\": " << eval_json;
      js << "\n}\n";
      if (!js.good()) throw rgbdvio::DataError(args.json + ": write failed");
    }
    if (trajectory.empty()) {
      std::cerr << "rgbdvio_run: the estimator never initialized" << (last_message.empty() ? "" : ": ") << last_message
                << "\n";
      return kExitNoInit;
    }
    return 0;
  } catch (const rgbdvio::Error& e) {
    std::cerr << "rgbdvio_run: " << e.what() << "\n";
    return kExitBadInput;
  }
}
