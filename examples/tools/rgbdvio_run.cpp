// rgbdvio_run: runs the estimator over a dataset (project format, EuRoC, TUM RGB-D, ROS bag when
// built with it) and writes the trajectory; with --gt it evaluates it at once.
// Exit codes: 0 success, 2 bad arguments or input, 3 the estimator never initialized.
#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_run.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/eval/html_viewer.h>
#include <rgbdvio/eval/oracle_tracks.h>
#include <rgbdvio/eval/report.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/dataset_factory.h>
#include <rgbdvio/io/event_fanout.h>
#include <rgbdvio/io/fault_injection.h>
#include <rgbdvio/io/prefetching_reader.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/io/vins_ros_config.h>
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
#include <utility>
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
    "                   default: the calibration the dataset carries. For a .bag, its image_topic,\n"
    "                   depth_topic and imu_topic (VINS-RGBD's fields) name the bag's topics\n"
    "                   (default /cam0/color, /cam0/depth, /imu)\n"
    "  --out FILE       trajectory output, TUM format (required)\n"
    "  --csv FILE       also write the VINS csv output format (t_ns, p, q(w,x,y,z), v)\n"
    "  --mode M         rgbdvio (default) | fixed_depth | no_depth | epnp_init\n"
    "  --gt FILE        ground truth (TUM or VINS csv): print ATE/RPE at the end; default: the\n"
    "                   dataset's own ground truth when it has one\n"
    "  --no-gt          do not evaluate even if the dataset has a ground truth\n"
    "  --json FILE      write the run's summary (and the evaluation) as JSON\n"
    "  --html FILE      write an interactive 3-D viewer: the trajectory (aligned to and coloured\n"
    "                   by its error against the ground truth when there is one), the map points,\n"
    "                   a time slider with the pose, status and tracks of each frame, and the\n"
    "                   ATE/RPE summary, in one page that opens offline (docs/evaluation.md)\n"
    "  --estimate-td    estimate the camera-IMU time offset online (the default; --no-estimate-td\n"
    "                   holds it at the calibration's td)\n"
    "  --oracle-tracks  a diagnostic: replace the front end's tracks by the exact projections of\n"
    "                   the points they follow, from the ground truth (the dataset's, or --gt);\n"
    "                   what is left of the error is the back end's. The summary gives the front\n"
    "                   end's pixel and depth errors by track length (docs/estimator.md)\n"
    "  --estimate-extrinsic  calibrate the whole camera-IMU extrinsic online (near the given one);\n"
    "                   its rotation alone is calibrated by default (--set\n"
    "                   estimate_extrinsic_rotation=false holds it at the calibration)\n"
    "  --estimate-depth-scale  estimate the depth camera's scale online (for a sensor whose depth\n"
    "                   is off by a percent or more; costs accuracy on a right one: docs/estimator.md)\n"
    "  --threads N      solver threads (default 1)\n"
    "  --options FILE   estimator options from YAML (name: value, dotted or nested names)\n"
    "  --set NAME=VALUE one estimator option, after --options (repeatable), e.g.\n"
    "                   --set window_size=12 --set tracker.max_features=200\n"
    "  --print-options  print every estimator option (value, unit, range, doc) and exit\n"
    "  --faults SPEC    inject sensor faults while reading (robustness tests), e.g.\n"
    "                   drop=10:11,depth_outage=5:8,blank=12:14,imu_gap=3:3.3,td_ms=20,\n"
    "                   extrinsic_deg=1.5,depth_scale=0.02,depth_noise=2,blur_px=6,frame_jitter_ms=2\n"
    "                   (docs/robustness.md lists every key)\n"
    "  --timing-csv F   per-frame log: t, status, stage times, resident memory, t_d\n"
    "  --tracks-csv F   every feature of every frame as the estimator receives it (after the\n"
    "                   rolling-shutter correction of xy, before --oracle-tracks): t_ns, id,\n"
    "                   track length, pixel u, v, normalized x, y, depth (0: none)\n"
    "  --frontend-csv F per-frame counts of the front end: tracked, new, lost by KLT, rejected by\n"
    "                   the forward-backward check, the border, the RANSAC, thinned, with depth,\n"
    "                   the gain KLT applied (tracker.klt_gain_compensation; 1: none)\n"
    "  --states FILE    per-frame full state as EuRoC's state ground truth has it (t_ns, p,\n"
    "                   q(w,x,y,z), v, b_g, b_a), then status and keyframe: the biases beside\n"
    "                   a simulated sequence's state_groundtruth_estimate0/data.csv\n"
    "  --no-prefetch    decode images on the estimator's thread (default: one frame decoder\n"
    "                   thread runs ahead, so decoding overlaps with estimation)\n"
    "  --max-frames N   stop after N frames\n"
    "  --start-s S      begin S seconds after the dataset's first colour frame, as if the\n"
    "                   recording began there (the frames and IMU samples before are skipped):\n"
    "                   to try the initialization elsewhere in a sequence\n"
    "  --sim-duration S with sim:, simulate S seconds (built-in trajectories repeat their laps)\n"
    "  --sim-seed N     with sim:, the simulation's seed (default 1)\n"
    "  --batch FILE     several runs over one reading of DATASET (each frame decoded once for\n"
    "                   all): every line of FILE that is not empty or a # comment holds one run's\n"
    "                   options, from --out, --csv, --json, --timing-csv, --states, --mode,\n"
    "                   --estimate-td, --no-estimate-td, --estimate-extrinsic, --estimate-depth-scale,\n"
    "                   --threads, --options,\n"
    "                   --set, --faults, --oracle-tracks, --html;\n"
    "                   --out is then needed per line, not on the command line. The runs take\n"
    "                   turns on one thread (timings are each estimator's own; peak memory is the\n"
    "                   process's)\n"
    "  --verbose        print each new message of the estimator (why an initialization attempt\n"
    "                   failed, what it skipped), not only resets\n"
    "  --quiet          no progress lines\n"
    "  -h, --help       show this help\n"
    "\n"
    "exit codes: 0 success, 2 bad arguments or unreadable input, 3 never initialized (with\n"
    "--batch: 3 if any run never initialized)\n";

struct Arguments {
  std::string dataset;
  std::string config;
  std::string out;
  std::string csv;
  std::string gt;
  std::string json;
  std::string html;
  bool no_gt = false;
  bool oracle_tracks = false;
  bool quiet = false;
  bool verbose = false;  ///< every new message of the estimator (initialization failures, skips)
  std::optional<bool> estimate_td;  ///< unset: the estimator's default
  std::optional<bool> estimate_extrinsic;
  std::optional<bool> estimate_depth_scale;
  bool print_options = false;
  std::string options_file;
  std::string faults;
  std::string timing_csv;
  std::string tracks_csv;
  std::string frontend_csv;
  std::string states_csv;
  bool prefetch = true;
  std::vector<std::string> option_assignments;
  int threads = 1;
  long max_frames = -1;
  double start_s = 0.0;  ///< --start-s
  std::string sim_duration;
  std::string sim_seed;
  std::string batch;
  std::string batch_name;  ///< in a batch: the run's name in messages (its --out)
  int batch_runs = 1;      ///< runs in the process (1 without --batch)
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

double parseSeconds(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < 0.0) {
    throw rgbdvio::ConfigError(flag + ": expected a non-negative number of seconds, got '" + text + "'");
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
    } else if (s == "--oracle-tracks") {
      a->oracle_tracks = true;
    } else if (s == "--json") {
      a->json = value();
    } else if (s == "--html") {
      a->html = value();
    } else if (s == "--estimate-td") {
      a->estimate_td = true;
    } else if (s == "--no-estimate-td") {
      a->estimate_td = false;
    } else if (s == "--estimate-extrinsic") {
      a->estimate_extrinsic = true;
    } else if (s == "--estimate-depth-scale") {
      a->estimate_depth_scale = true;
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
    } else if (s == "--tracks-csv") {
      a->tracks_csv = value();
    } else if (s == "--frontend-csv") {
      a->frontend_csv = value();
    } else if (s == "--states") {
      a->states_csv = value();
    } else if (s == "--print-options") {
      a->print_options = true;
    } else if (s == "--max-frames") {
      a->max_frames = parseInt(s, value());
    } else if (s == "--start-s") {
      a->start_s = parseSeconds(s, value());
    } else if (s == "--sim-duration") {
      a->sim_duration = value();
    } else if (s == "--sim-seed") {
      a->sim_seed = value();
    } else if (s == "--batch") {
      a->batch = value();
    } else if (s == "--verbose") {
      a->verbose = true;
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
  if (a->out.empty() && !a->print_options && a->batch.empty()) {
    throw rgbdvio::ConfigError("missing --out TRAJ.tum (see --help)");
  }
  if (!a->batch.empty() && !a->out.empty()) {
    throw rgbdvio::ConfigError("--out goes into the lines of the --batch file, one per run");
  }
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
  rgbdvio::sim::SimConfig cfg = rgbdvio::sim::simConfigFromSpec(a.dataset);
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

// The options one line of a --batch file may set; the rest belong to the whole program.
bool isPerRunOption(const std::string& flag) {
  static const char* const kPerRun[] = {"--out",
                                        "--csv",
                                        "--json",
                                        "--timing-csv",
                                        "--tracks-csv",
                                        "--frontend-csv",
                                        "--states",
                                        "--mode",
                                        "--estimate-td",
                                        "--no-estimate-td",
                                        "--estimate-extrinsic",
                                        "--estimate-depth-scale",
                                        "--threads",
                                        "--options",
                                        "--set",
                                        "--faults",
                                        "--oracle-tracks",
                                        "--html"};
  for (const char* f : kPerRun) {
    if (flag == f) return true;
  }
  return false;
}

// The runs of a --batch file: the program's own arguments with each line's options on top.
std::vector<Arguments> readBatch(const Arguments& global) {
  std::ifstream in(global.batch);
  if (!in) throw rgbdvio::DataError(global.batch + ": cannot open the batch file");
  std::vector<Arguments> runs;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = global.batch + ":" + std::to_string(number) + ": ";
    std::istringstream words(line);
    std::vector<std::string> tokens;
    for (std::string w; words >> w;) tokens.push_back(w);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    std::vector<std::string> argv_text = {"rgbdvio_run", global.dataset};
    for (size_t i = 0; i < tokens.size(); ++i) {
      if (!tokens[i].empty() && tokens[i][0] == '-' && !isPerRunOption(tokens[i])) {
        throw rgbdvio::ConfigError(where + "'" + tokens[i] + "' is not an option of one run (see --help, --batch)");
      }
      argv_text.push_back(tokens[i]);
    }
    std::vector<char*> argv;
    for (std::string& t : argv_text) argv.push_back(t.data());
    Arguments run;
    try {
      parseArguments(static_cast<int>(argv.size()), argv.data(), &run);
    } catch (const rgbdvio::Error& e) {
      throw rgbdvio::ConfigError(where + e.what());
    }
    // Everything the line cannot set comes from the command line.
    Arguments merged = global;
    merged.batch.clear();
    merged.out = run.out;
    merged.csv = run.csv;
    merged.json = run.json;
    merged.html = run.html;
    merged.timing_csv = run.timing_csv;
    merged.tracks_csv = run.tracks_csv;
    merged.frontend_csv = run.frontend_csv;
    merged.states_csv = run.states_csv;
    merged.mode = run.mode;
    merged.estimate_td = run.estimate_td;
    merged.estimate_extrinsic = run.estimate_extrinsic;
    merged.estimate_depth_scale = run.estimate_depth_scale;
    merged.threads = run.threads;
    merged.options_file = run.options_file;
    merged.option_assignments = run.option_assignments;
    merged.faults = run.faults;
    runs.push_back(merged);
  }
  if (runs.empty()) throw rgbdvio::ConfigError(global.batch + ": no run in the batch file");
  return runs;
}

rgbdvio::EstimatorOptions estimatorOptionsFor(const Arguments& args, const rgbdvio::SensorCalibration& cal) {
  rgbdvio::EstimatorRunSettings settings;
  settings.mode = args.mode;
  settings.estimate_td = args.estimate_td;
  settings.estimate_extrinsic = args.estimate_extrinsic;
  settings.estimate_depth_scale = args.estimate_depth_scale;
  settings.num_threads = args.threads;
  settings.options_file = args.options_file;
  settings.option_assignments = args.option_assignments;
  return rgbdvio::estimatorOptionsForRun(cal, settings);
}

// One estimator over one event stream, with everything it writes: the whole program, or one
// line of a --batch file.
class EstimatorRun {
 public:
  /// reader: this run's stream (its faults applied); show_progress: print the progress lines.
  EstimatorRun(const Arguments& args, std::unique_ptr<rgbdvio::DatasetReader> reader,
               rgbdvio::FaultInjectingReader* faulty, bool show_progress)
      : args_(args), reader_(std::move(reader)), faulty_(faulty), show_progress_(show_progress) {
    const rgbdvio::SensorCalibration* cal = reader_->calibration();
    if (cal == nullptr) {
      throw rgbdvio::ConfigError(args.dataset + ": the dataset carries no calibration; give one with --config FILE");
    }
    estimator_ = std::make_unique<rgbdvio::Estimator>(cal->camera, cal->T_b_c, estimatorOptionsFor(args, *cal));
    if (!args.tracks_csv.empty()) {
      tracks_log_.open(args.tracks_csv);
      if (!tracks_log_) throw rgbdvio::DataError(args.tracks_csv + ": cannot write");
      tracks_log_ << "t_ns,id,length,u,v,x,y,depth_m\n";
      tracks_log_.precision(9);
    }
    if (!args.frontend_csv.empty()) {
      frontend_log_.open(args.frontend_csv);
      if (!frontend_log_) throw rgbdvio::DataError(args.frontend_csv + ": cannot write");
      frontend_log_
          << "t_ns,tracked,new,lost_klt,rejected_fb,rejected_border,rejected_ransac,thinned,with_depth,klt_gain\n";
    }
    if (args.oracle_tracks) {
      std::optional<rgbdvio::Trajectory> gt =
          args.gt.empty() ? reader_->groundTruth() : std::optional<rgbdvio::Trajectory>(rgbdvio::readTrajectory(args.gt));
      if (!gt) throw rgbdvio::ConfigError("--oracle-tracks needs a ground truth: the dataset's, or --gt FILE");
      oracle_ = std::make_unique<rgbdvio::OracleTracks>(std::move(*gt), cal->camera, cal->T_b_c);
    }
    if (oracle_ || tracks_log_.is_open() || frontend_log_.is_open()) {
      estimator_->setFeatureHook([this](int64_t t_ns, rgbdvio::FrameFeatures& features) {
        logFeatures(features);
        if (oracle_) oracle_->apply(t_ns, features);
      });
    }
    T_b_c_given_ = cal->T_b_c;
    T_b_c_last_ = cal->T_b_c;
    if (!args_.timing_csv.empty()) {
      timing_log_.open(args_.timing_csv);
      if (!timing_log_) throw rgbdvio::DataError(args_.timing_csv + ": cannot write");
      timing_log_ << "t_s,status,keyframe,total_ms,frontend_ms,optimization_ms,marginalization_ms,refinement_ms,"
                     "features,features_with_depth,resident_mb,td_ms,map_ms,imu_chi2,landmarks_kept,landmarks_kept_free,"
                     "landmarks_rejected,landmarks_rejected_fixed,sigma_tau_px,kappa_ms\n";
    }
    if (!args_.states_csv.empty()) {
      states_log_.open(args_.states_csv);
      if (!states_log_) throw rgbdvio::DataError(args_.states_csv + ": cannot write");
      states_log_ << "#t_ns,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,bg_x,bg_y,bg_z,ba_x,ba_y,ba_z,status,keyframe\n";
      states_log_.precision(9);
    }
    wall0_ = std::chrono::steady_clock::now();
  }

  const rgbdvio::DatasetReader& reader() const { return *reader_; }

  /// Processes the next event; false when the stream (or --max-frames) has ended.
  bool step() {
    if (done_) return false;
    rgbdvio::SensorEvent ev;
    if (!reader_->next(&ev)) return end();
    if (beforeStart(ev)) return true;
    if (ev.kind == rgbdvio::SensorEvent::Kind::imu) {
      estimator_->addImu(ev.imu);
      return true;
    }
    if (args_.max_frames >= 0 && frames_ >= args_.max_frames) return end();
    processFrame(ev.frame);
    return true;
  }

  /// Writes the trajectory, prints the summary (and the evaluation against gt) and writes the
  /// JSON; returns the exit code of this run.
  int finish(const std::optional<rgbdvio::Trajectory>& gt, rgbdvio::TrajectoryFormat gt_format) {
    if (!done_) end();
    rgbdvio::writeTumTrajectory(args_.out, trajectory_);
    if (states_log_.is_open() && !states_log_.flush()) throw rgbdvio::DataError(args_.states_csv + ": write failed");
    if (!args_.csv.empty()) rgbdvio::writeVinsCsvTrajectory(args_.csv, trajectory_);

    const rgbdvio::EstimatorStats& st = estimator_->stats();
    const double seq_s = first_frame_t_ >= 0 ? 1e-9 * static_cast<double>(last_frame_t_ - first_frame_t_) : 0.0;
    double sum_frame_ms = 0.0;
    for (double x : frame_ms_) sum_frame_ms += x;
    const double rtf = sum_frame_ms > 0.0 ? seq_s / (1e-3 * sum_frame_ms) : 0.0;
    const Percentiles pf = percentiles(frame_ms_), pfe = percentiles(frontend_ms_), pko = percentiles(kf_opt_ms_),
                      pm = percentiles(marg_ms_), pr = percentiles(refine_ms_), pmap = percentiles(map_ms_);
    const double init_s =
        st.first_pose_t_ns >= 0 ? 1e-9 * static_cast<double>(st.first_pose_t_ns - first_frame_t_) : -1.0;

    std::ostringstream summary;
    if (!args_.batch_name.empty()) summary << "run " << args_.batch_name << "\n";
    summary << "frames " << frames_ << ", keyframes " << st.keyframes << ", poses written " << trajectory_.size()
            << ", resets " << st.resets << "\n";
    summary << "time to initialize " << (init_s >= 0 ? fmt(init_s, 2) + " s" : std::string("never")) << " ("
            << st.init_attempts << " attempts)\n";
    summary << "status:";
    for (const auto& [name, count] : status_counts_) summary << " " << name << " " << count;
    summary << "\n";
    summary << "time per frame [ms]: mean " << fmt(pf.mean, 2) << ", p50 " << fmt(pf.p50, 2) << ", p99 "
            << fmt(pf.p99, 2) << " (front end mean " << fmt(pfe.mean, 2) << ", p99 " << fmt(pfe.p99, 2) << ")\n";
    summary << "keyframe optimization [ms]: mean " << fmt(pko.mean, 2) << ", p99 " << fmt(pko.p99, 2)
            << "; marginalization mean " << fmt(pm.mean, 2) << "; non-keyframe refinement mean " << fmt(pr.mean, 2)
            << "\n";
    summary << "sequence " << fmt(seq_s, 2) << " s processed in " << fmt(1e-3 * sum_frame_ms, 2)
            << " s of estimator time (real-time factor " << fmt(rtf, 1) << "x; wall " << fmt(wall_s_, 2)
            << " s with I/O), peak memory " << fmt(peak_mb_, 1) << " MB\n";
    summary << "IMU samples refused " << st.imu_rejected << ", late " << st.imu_late << "; frames refused "
            << st.frames_rejected << "\n";
    summary << "window solves " << st.window_solves << ", stopped before convergence " << st.window_solves_unconverged
            << "\n";
    if (st.gauge_holds > 0) {
      const double n = static_cast<double>(st.gauge_holds);
      summary << "window gauge held after " << st.gauge_holds << " solves: they had moved the oldest keyframe by "
              << fmt(1e3 * st.gauge_hold_shift_m / n, 1) << " mm and turned it by "
              << fmt(st.gauge_hold_turn_rad / n * 180.0 / M_PI, 3) << " deg on average\n";
    }
    summary << "image noise of the tracks " << fmt(st.measured_pixel_sigma_px, 2) << " px (sigma_tau in force "
            << fmt(st.pixel_sigma_px, 2) << " px, floor pixel_sigma_px " << fmt(estimator_->options().pixel_sigma_px, 2)
            << " px)\n";
    if (st.pixel_sigma_per_speed_s > 0.0) {
      summary << "track noise growth along the motion kappa " << fmt(1e3 * st.pixel_sigma_per_speed_s, 2) << " ms ("
              << (estimator_->options().adapt_pixel_sigma_per_speed ? "measured" : "configured") << ")\n";
    }
    if (oracle_) {
      summary << "oracle tracks: the front end's pixels against the true projections they were replaced with\n";
      for (const std::string& line : oracle_->describeTrackErrors()) summary << "  " << line << "\n";
    }
    if (estimator_->options().reuse_map) {
      summary << "map reuse: " << st.map_recognitions << " keyframes tied to the map (" << st.map_matches
              << " map points observed) of " << st.map_queries << " searched; the map holds " << st.map_keyframes
              << " keyframes, " << st.map_points << " points; mean " << fmt(pmap.mean, 2) << " ms, p99 "
              << fmt(pmap.p99, 2) << " ms per keyframe\n";
    }
    const double extrinsic_moved_mm = 1e3 * (T_b_c_last_.translation() - T_b_c_given_.translation()).norm();
    const Eigen::Vector3d rpy = rgbdvio::logQuaternion(T_b_c_given_.rotation().conjugate() * T_b_c_last_.rotation());
    const double extrinsic_turned_deg = rpy.norm() * 180.0 / M_PI;
    if (estimator_->options().extrinsicEstimated()) {
      summary << "extrinsic calibrated online: " << fmt(extrinsic_moved_mm, 1) << " mm and "
              << fmt(extrinsic_turned_deg, 2) << " deg from the given one (rotation vector in the camera frame "
              << fmt(rpy.x() * 180.0 / M_PI, 2) << ", " << fmt(rpy.y() * 180.0 / M_PI, 2) << ", "
              << fmt(rpy.z() * 180.0 / M_PI, 2) << " deg)\n";
    }
    if (estimator_->options().depthScaleEstimated()) {
      summary << "depth scale estimated online: " << fmt(depth_scale_last_, 4)
              << " (readings / true depth; 1 = the sensor is right)\n";
    }
    std::cout << summary.str();

    std::string eval_json;
    double ate = -1.0;
    std::optional<rgbdvio::EvaluationResult> evaluation;
    if (gt && trajectory_.size() >= 3) {
      try {
        const rgbdvio::EvaluationResult ev_res = rgbdvio::evaluateTrajectory(*gt, trajectory_);
        if (!args_.html.empty()) evaluation = ev_res;  // a copy only when asked for (peak memory)
        rgbdvio::EvaluationInfo info;
        info.gt_path = args_.gt.empty() ? args_.dataset + " (ground truth)" : args_.gt;
        info.est_path = args_.out;
        info.gt_format = rgbdvio::trajectoryFormatName(gt_format);
        info.est_format = "tum";
        info.gt_poses = gt->size();
        info.est_poses = trajectory_.size();
        std::cout << rgbdvio::evaluationText(ev_res, info);
        eval_json = rgbdvio::evaluationJson(ev_res, info);
        ate = ev_res.ate.position_m.rmse;
      } catch (const rgbdvio::Error& e) {
        std::cout << "evaluation failed: " << e.what() << "\n";
      }
    }
    if (!args_.json.empty()) {
      std::ofstream js(args_.json);
      js << "{\n  \"dataset\": \"" << args_.dataset << "\",\n  \"mode\": \"" << rgbdvio::toString(args_.mode)
         << "\",\n  \"frames\": " << frames_ << ",\n  \"keyframes\": " << st.keyframes
         << ",\n  \"resets\": " << st.resets << ",\n  \"init_attempts\": " << st.init_attempts
         << ",\n  \"time_to_init_s\": " << init_s << ",\n  \"sequence_s\": " << seq_s
         << ",\n  \"real_time_factor\": " << rtf << ",\n  \"mean_ms_per_frame\": " << pf.mean
         << ",\n  \"p50_ms_per_frame\": " << pf.p50 << ",\n  \"p99_ms_per_frame\": " << pf.p99
         << ",\n  \"mean_frontend_ms\": " << pfe.mean << ",\n  \"p99_frontend_ms\": " << pfe.p99
         << ",\n  \"mean_keyframe_optimization_ms\": " << pko.mean
         << ",\n  \"p99_keyframe_optimization_ms\": " << pko.p99 << ",\n  \"peak_memory_mb\": " << peak_mb_
         << ",\n  \"peak_memory_with_evaluation_mb\": " << peakMemoryMb()
         << ",\n  \"mean_marginalization_ms\": " << pm.mean << ",\n  \"mean_refinement_ms\": " << pr.mean
         << ",\n  \"estimator_s\": " << 1e-3 * sum_frame_ms << ",\n  \"wall_s\": " << wall_s_
         << ",\n  \"lost_s\": " << lost_s_ << ",\n  \"final_status\": \"" << last_status_ << "\""
         << ",\n  \"poses\": " << trajectory_.size() << ",\n  \"batch_runs\": " << args_.batch_runs
         << ",\n  \"window_solves\": " << st.window_solves
         << ",\n  \"window_solves_unconverged\": " << st.window_solves_unconverged
         << ",\n  \"gauge_holds\": " << st.gauge_holds << ",\n  \"gauge_hold_mean_shift_m\": "
         << (st.gauge_holds > 0 ? st.gauge_hold_shift_m / static_cast<double>(st.gauge_holds) : 0.0)
         << ",\n  \"gauge_hold_mean_turn_rad\": "
         << (st.gauge_holds > 0 ? st.gauge_hold_turn_rad / static_cast<double>(st.gauge_holds) : 0.0)
         << ",\n  \"measured_pixel_sigma_px\": " << st.measured_pixel_sigma_px
         << ",\n  \"pixel_sigma_per_speed_s\": " << st.pixel_sigma_per_speed_s
         << ",\n  \"depth_scale_estimated\": " << (estimator_->options().depthScaleEstimated() ? "true" : "false")
         << ",\n  \"depth_scale\": " << depth_scale_last_ << ",\n  \"map_queries\": " << st.map_queries
         << ",\n  \"map_recognitions\": " << st.map_recognitions << ",\n  \"map_matches\": " << st.map_matches
         << ",\n  \"map_keyframes\": " << st.map_keyframes << ",\n  \"map_points\": " << st.map_points
         << ",\n  \"mean_map_ms\": " << pmap.mean
         << ",\n  \"extrinsic_estimated\": " << (estimator_->options().extrinsicEstimated() ? "true" : "false")
         << ",\n  \"extrinsic_change_mm\": " << extrinsic_moved_mm
         << ",\n  \"extrinsic_change_deg\": " << extrinsic_turned_deg;
      if (faulty_ != nullptr) {
        const rgbdvio::FaultCounts& fc = faulty_->counts();
        js << ",\n  \"faults\": \"" << faulty_->plan().describe()
           << "\",\n  \"faults_injected\": {\"frames_dropped\": " << fc.frames_dropped
           << ", \"depth_removed\": " << fc.depth_removed << ", \"images_blanked\": " << fc.images_blanked
           << ", \"imu_dropped\": " << fc.imu_dropped << ", \"imu_tilted\": " << fc.imu_tilted
           << ", \"frames_blurred\": " << fc.frames_blurred
           << ", \"depth_noised\": " << fc.depth_noised << "}";
      }
      for (const auto& [name, count] : status_counts_) js << ",\n  \"status_" << name << "\": " << count;
      if (ate >= 0.0) js << ",\n  \"ate_rmse_m\": " << ate;
      if (!eval_json.empty()) js << ",\n  \"evaluation\": " << eval_json;
      js << "\n}\n";
      if (!js.good()) throw rgbdvio::DataError(args_.json + ": write failed");
    }
    if (!args_.html.empty()) writeViewer(gt, evaluation);
    if (frames_ == 0 && args_.start_s > 0.0) {
      std::cerr << "rgbdvio_run: --start-s " << args_.start_s << " is past the dataset's last frame\n";
      return kExitNoInit;
    }
    if (trajectory_.empty()) {
      std::cerr << "rgbdvio_run: " << (args_.batch_name.empty() ? "" : args_.batch_name + ": ")
                << "the estimator never initialized" << (last_message_.empty() ? "" : ": ") << last_message_ << "\n";
      return kExitNoInit;
    }
    return 0;
  }

 private:
  bool end() {
    done_ = true;
    wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
    // The run's peak, before the evaluation loads the ground truth (360 000 poses for 30 min).
    peak_mb_ = peakMemoryMb();
    return false;
  }

  /// --html: the trajectory over the ground truth (when there is one), the landmarks, the frames.
  void writeViewer(const std::optional<rgbdvio::Trajectory>& gt,
                   const std::optional<rgbdvio::EvaluationResult>& evaluation) const {
    rgbdvio::ViewerScene scene;
    scene.title = args_.dataset + " · " + rgbdvio::toString(args_.mode);
    if (gt) scene.ground_truth = *gt;
    rgbdvio::ViewerEstimate estimate;
    estimate.label = rgbdvio::toString(args_.mode);
    estimate.trajectory = trajectory_;
    estimate.scored = evaluation.has_value();
    if (evaluation) estimate.evaluation = *evaluation;
    if (!gt) estimate.error = "no ground truth";
    if (gt && !evaluation) estimate.error = "the evaluation failed";
    scene.estimates.push_back(std::move(estimate));
    for (const auto& [key, p_w] : viewer_map_) scene.map_points.push_back(p_w);
    scene.frames = viewer_frames_;
    rgbdvio::writeViewerHtml(args_.html, scene);
  }

  // --tracks-csv and --frontend-csv: the features as the front end gave them to the estimator.
  void logFeatures(const rgbdvio::FrameFeatures& f) {
    if (tracks_log_.is_open()) {
      for (const rgbdvio::TrackedFeature& p : f.features) {
        tracks_log_ << f.t_ns << "," << p.id << "," << p.track_length << "," << p.uv.x() << "," << p.uv.y() << ","
                    << p.xy.x() << "," << p.xy.y() << "," << p.depth_m << "\n";
      }
    }
    if (frontend_log_.is_open()) {
      frontend_log_ << f.t_ns << "," << f.num_tracked << "," << f.num_new << "," << f.num_lost_klt << ","
                    << f.num_rejected_fb << "," << f.num_rejected_border << "," << f.num_rejected_ransac << ","
                    << f.num_thinned << "," << f.num_with_depth << "," << f.klt_gain << "\n";
    }
  }

  // --start-s: the first colour frame fixes the start; what comes before it is skipped.
  bool beforeStart(const rgbdvio::SensorEvent& ev) {
    if (args_.start_s <= 0.0) return false;
    if (ev.kind == rgbdvio::SensorEvent::Kind::frame && start_t_ns_ < 0) {
      start_t_ns_ = ev.frame.t_ns + static_cast<int64_t>(std::llround(1e9 * args_.start_s));
    }
    const int64_t t = ev.kind == rgbdvio::SensorEvent::Kind::imu ? ev.imu.t_ns : ev.frame.t_ns;
    return start_t_ns_ < 0 || t < start_t_ns_;
  }

  void processFrame(const rgbdvio::RgbdFrame& frame) {
    const rgbdvio::EstimatorResult r = estimator_->addFrame(frame);
    ++frames_;
    if (first_frame_t_ < 0) first_frame_t_ = frame.t_ns;
    last_frame_t_ = frame.t_ns;
    ++status_counts_[rgbdvio::toString(r.status)];
    // Time without a pose after the first initialization (re-initializations after a loss).
    if (was_initialized_ && !r.has_pose && prev_frame_t_ >= 0) {
      lost_s_ += 1e-9 * static_cast<double>(frame.t_ns - prev_frame_t_);
    }
    was_initialized_ = was_initialized_ || r.has_pose;
    prev_frame_t_ = frame.t_ns;
    if (timing_log_.is_open()) {
      timing_log_ << fmt(1e-9 * static_cast<double>(frame.t_ns - first_frame_t_), 4) << ","
                  << rgbdvio::toString(r.status) << "," << (r.is_keyframe ? 1 : 0) << "," << fmt(r.timing.total_ms)
                  << "," << fmt(r.timing.frontend_ms) << "," << fmt(r.timing.optimization_ms) << ","
                  << fmt(r.timing.marginalization_ms) << "," << fmt(r.timing.refinement_ms) << "," << r.num_features
                  << "," << r.num_features_with_depth << "," << fmt(residentMemoryMb(), 1) << "," << fmt(1e3 * r.td_s)
                  << "," << fmt(r.timing.map_ms) << "," << fmt(r.imu_chi2) << "," << r.landmarks_kept << ","
                  << r.landmarks_kept_free << "," << r.landmarks_rejected << "," << r.landmarks_rejected_fixed << ","
                  << fmt(r.sigma_tau_px) << "," << fmt(1e3 * r.kappa_s) << "\n";
    }
    if (states_log_.is_open() && r.has_pose) {
      rgbdvio::writeEurocStateRow(states_log_, r.state);
      states_log_ << "," << rgbdvio::toString(r.status) << "," << (r.is_keyframe ? 1 : 0) << "\n";
    }
    if (!args_.html.empty()) {
      viewer_frames_.push_back(
          {frame.t_ns, rgbdvio::toString(r.status), r.num_features, r.num_features_with_depth, r.is_keyframe});
      // Each landmark as last estimated in the window (the track ids start again after a reset).
      if (r.is_keyframe && r.has_pose) {
        for (const rgbdvio::LandmarkEstimate& lm : estimator_->windowLandmarks()) {
          viewer_map_[{estimator_->stats().resets, lm.id}] = lm.p_w;
        }
      }
    }
    frame_ms_.push_back(r.timing.total_ms);
    frontend_ms_.push_back(r.timing.frontend_ms);
    if (r.is_keyframe && r.has_pose) kf_opt_ms_.push_back(r.timing.optimization_ms);
    if (r.timing.marginalization_ms > 0.0) marg_ms_.push_back(r.timing.marginalization_ms);
    if (r.timing.refinement_ms > 0.0) refine_ms_.push_back(r.timing.refinement_ms);
    if (r.timing.map_ms > 0.0) map_ms_.push_back(r.timing.map_ms);
    rgbdvio::appendPose(&trajectory_, r);
    const bool report = args_.verbose ? r.message != last_message_ : r.message.find("reset") != std::string::npos;
    if (!r.message.empty() && report && !args_.quiet) {
      std::cerr << "rgbdvio_run: " << (args_.batch_name.empty() ? "" : args_.batch_name + ": ")
                << "t=" << fmt(1e-9 * static_cast<double>(r.t_ns)) << " s: " << r.message << "\n";
    }
    last_message_ = r.message;
    last_status_ = rgbdvio::toString(r.status);
    T_b_c_last_ = r.T_b_c;
    depth_scale_last_ = r.depth_scale;
    if (show_progress_ && frames_ % 300 == 0) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
      std::cerr << "rgbdvio_run: frame " << frames_ << "/" << reader_->frameCount() << "  "
                << rgbdvio::toString(r.status) << "  " << fmt(frames_ / std::max(wall, 1e-9), 1) << " frames/s\n";
    }
  }

  const Arguments args_;
  std::unique_ptr<rgbdvio::DatasetReader> reader_;
  rgbdvio::FaultInjectingReader* faulty_;
  const bool show_progress_;
  std::unique_ptr<rgbdvio::Estimator> estimator_;
  std::unique_ptr<rgbdvio::OracleTracks> oracle_;  ///< --oracle-tracks
  std::ofstream timing_log_;
  std::ofstream tracks_log_;    ///< --tracks-csv
  std::ofstream frontend_log_;  ///< --frontend-csv
  std::ofstream states_log_;
  std::chrono::steady_clock::time_point wall0_;
  bool done_ = false;
  double wall_s_ = 0.0;
  double peak_mb_ = 0.0;
  rgbdvio::Trajectory trajectory_;
  std::map<std::string, long> status_counts_;
  std::vector<rgbdvio::ViewerFrame> viewer_frames_;                     ///< --html
  std::map<std::pair<int64_t, uint64_t>, Eigen::Vector3d> viewer_map_;  ///< --html: (resets, id) → p_w
  std::vector<double> frame_ms_, frontend_ms_, kf_opt_ms_, marg_ms_, refine_ms_, map_ms_;
  int64_t first_frame_t_ = -1;
  int64_t start_t_ns_ = -1;  ///< --start-s: events before this are skipped
  int64_t last_frame_t_ = -1;
  int64_t prev_frame_t_ = -1;
  long frames_ = 0;
  double lost_s_ = 0.0;
  bool was_initialized_ = false;
  std::string last_message_;
  std::string last_status_ = "none";
  rgbdvio::Transform T_b_c_given_;  ///< the calibration the estimator was given
  rgbdvio::Transform T_b_c_last_;   ///< the extrinsic in force at the last frame
  double depth_scale_last_ = 1.0;   ///< the depth scale in force at the last frame
};

// The run's stream with its faults, if any, on top of `reader`.
std::unique_ptr<rgbdvio::DatasetReader> withFaults(const Arguments& args, std::unique_ptr<rgbdvio::DatasetReader> reader,
                                                   rgbdvio::FaultInjectingReader** faulty) {
  *faulty = nullptr;
  if (args.faults.empty()) return reader;
  auto wrapped = std::make_unique<rgbdvio::FaultInjectingReader>(std::move(reader), rgbdvio::parseFaultPlan(args.faults));
  *faulty = wrapped.get();
  return wrapped;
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
    std::vector<Arguments> runs_args;
    if (args.batch.empty()) {
      runs_args.push_back(args);
    } else {
      runs_args = readBatch(args);
      for (size_t k = 0; k < runs_args.size(); ++k) {
        runs_args[k].batch_name = runs_args[k].out;
        runs_args[k].batch_runs = static_cast<int>(runs_args.size());
      }
    }
    rgbdvio::DatasetOpenOptions open;
    open.calibration_path = args.config;
    if (!args.config.empty() && rgbdvio::detectDatasetFormat(args.dataset) == rgbdvio::DatasetFormat::rosbag) {
      // A VINS-RGBD YAML names the bag's topics: the same file drives rgbdvio_ros_node.
      const rgbdvio::VinsRosConfig topics = rgbdvio::loadVinsRosConfig(args.config);
      if (!topics.image_topic.empty()) open.bag_color_topic = topics.image_topic;
      if (!topics.depth_topic.empty()) open.bag_depth_topic = topics.depth_topic;
      if (!topics.imu_topic.empty()) open.bag_imu_topic = topics.imu_topic;
    }
    std::unique_ptr<rgbdvio::DatasetReader> source;
    if (args.dataset.rfind("sim:", 0) == 0) {
      // The renderer is the slow half here: prefetching runs it on a second thread.
      source = std::make_unique<rgbdvio::sim::SimulatedDataset>(simConfigFor(args), args.quiet ? nullptr : &std::cerr);
    } else {
      source = rgbdvio::openDataset(args.dataset, open);
    }
    if (args.prefetch) source = std::make_unique<rgbdvio::PrefetchingReader>(std::move(source));

    // One run reads the source itself; several read branches of one fan-out of it.
    std::unique_ptr<rgbdvio::EventFanout> fanout;
    const rgbdvio::DatasetReader* source_view = source.get();
    if (runs_args.size() > 1) {
      fanout = std::make_unique<rgbdvio::EventFanout>(std::move(source));
      source_view = &fanout->source();
    }
    std::vector<std::unique_ptr<EstimatorRun>> runs;
    for (size_t k = 0; k < runs_args.size(); ++k) {
      const Arguments& a = runs_args[k];
      if (a.print_options) {
        const rgbdvio::SensorCalibration* cal = source_view->calibration();
        if (cal == nullptr) throw rgbdvio::ConfigError(args.dataset + ": the dataset carries no calibration");
        for (const std::string& line : rgbdvio::describeEstimatorOptions(estimatorOptionsFor(a, *cal))) {
          std::cout << line << "\n";
        }
        return 0;
      }
      rgbdvio::FaultInjectingReader* faulty = nullptr;
      std::unique_ptr<rgbdvio::DatasetReader> stream = withFaults(a, fanout ? fanout->addBranch() : std::move(source), &faulty);
      runs.push_back(std::make_unique<EstimatorRun>(a, std::move(stream), faulty, !a.quiet && k == 0));
    }
    if (!args.quiet) {
      std::cerr << "rgbdvio_run: " << runs[0]->reader().description() << "\n";
      for (const Arguments& a : runs_args) {
        std::cerr << "rgbdvio_run: " << (a.batch_name.empty() ? "" : a.batch_name + ": ") << "mode "
                  << rgbdvio::toString(a.mode) << (a.faults.empty() ? "" : ", faults " + a.faults) << ", calibration "
                  << source_view->calibration()->source << "\n";
      }
    }
    // The runs take turns, one event each, so the fan-out holds only a few events.
    for (bool any = true; any;) {
      any = false;
      for (auto& run : runs) any = run->step() || any;
    }

    std::optional<rgbdvio::Trajectory> gt;
    rgbdvio::TrajectoryFormat gt_format = rgbdvio::TrajectoryFormat::tum;
    if (!args.no_gt) {
      if (!args.gt.empty()) {
        gt = rgbdvio::readTrajectory(args.gt, &gt_format);
      } else {
        gt = source_view->groundTruth();
      }
    }
    int code = 0;
    for (auto& run : runs) code = std::max(code, run->finish(gt, gt_format));
    return code;
  } catch (const rgbdvio::Error& e) {
    std::cerr << "rgbdvio_run: " << e.what() << "\n";
    return kExitBadInput;
  }
}
