// The estimator frame by frame, a whole run over a dataset, the simulator writing a dataset,
// and the evaluation of a trajectory against a ground truth.
#include "bindings.h"

#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_run.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/eval/report.h>
#include <rgbdvio/eval/trajectory_metrics.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/fault_injection.h>
#include <rgbdvio/io/prefetching_reader.h>
#ifdef RGBDVIO_PYTHON_WITH_SIM
#include <rgbdvio/sim/builtin_trajectories.h>
#include <rgbdvio/sim/simulate.h>
#endif

#include <opencv2/core/utility.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

namespace rgbdvio::python {
namespace {

using namespace pybind11::literals;

// ---- configuration ----

std::string optionValueText(const std::string& name, const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return py::cast<bool>(v) ? "true" : "false";
  if (py::isinstance<py::int_>(v) || py::isinstance<py::str>(v)) return py::cast<std::string>(py::str(v));
  if (py::isinstance<py::float_>(v)) return py::cast<std::string>(py::repr(v));  // shortest round trip
  throw InputError("config: option " + name + ": a " + py::cast<std::string>(py::type::of(v).attr("__name__")) +
                   " is not a number, a boolean or a string");
}

// {"tracker": {"max_features": 200}} and {"tracker.max_features": 200} alike → name=value.
void flattenOptions(const py::dict& d, const std::string& prefix, std::vector<std::string>* out) {
  for (const auto& item : d) {
    if (!py::isinstance<py::str>(item.first)) throw InputError("config: option names must be strings");
    const std::string key = prefix + py::cast<std::string>(item.first);
    if (py::isinstance<py::dict>(item.second)) {
      flattenOptions(py::reinterpret_borrow<py::dict>(item.second), key + ".", out);
    } else {
      out->push_back(key + "=" + optionValueText(key, item.second));
    }
  }
}

void applyConfig(const py::object& config, EstimatorRunSettings* s) {
  if (config.is_none()) return;
  if (isPath(config)) {
    s->options_file = pathArgument(config, "config");
  } else if (py::isinstance<py::dict>(config)) {
    flattenOptions(py::reinterpret_borrow<py::dict>(config), "", &s->option_assignments);
  } else {
    throw InputError("config: expected None, a YAML file of options or a dict of option names, got a " +
                     py::cast<std::string>(py::type::of(config).attr("__name__")));
  }
}

SensorCalibration calibrationArgument(const py::object& value, const std::string& what) {
  if (py::isinstance<SensorCalibration>(value)) return py::cast<SensorCalibration>(value);
  if (isPath(value)) return loadVinsConfig(pathArgument(value, what));
  throw InputError(what + ": expected an rgbdvio.Calibration or a VINS-style YAML path");
}

py::dict optionsDict(const EstimatorOptions& options) {
  py::dict d;
  for (const OptionDescription& row : estimatorOptionTable(options)) d[py::str(row.name)] = row.value;
  return d;
}

py::dict statsDict(const EstimatorStats& s) {
  py::dict d;
  d["frames"] = s.frames;
  d["keyframes"] = s.keyframes;
  d["resets"] = s.resets;
  d["init_attempts"] = s.init_attempts;
  d["imu_rejected"] = s.imu_rejected;
  d["imu_late"] = s.imu_late;
  d["frames_rejected"] = s.frames_rejected;
  d["frames_in_imu_gap"] = s.frames_in_imu_gap;
  d["first_pose_t_ns"] = s.first_pose_t_ns;
  d["window_solves"] = s.window_solves;
  d["window_solves_unconverged"] = s.window_solves_unconverged;
  d["gauge_holds"] = s.gauge_holds;
  d["gauge_hold_shift_m"] = s.gauge_hold_shift_m;
  d["gauge_hold_turn_rad"] = s.gauge_hold_turn_rad;
  d["measured_pixel_sigma_px"] = s.measured_pixel_sigma_px;
  d["pixel_sigma_px"] = s.pixel_sigma_px;
  d["pixel_sigma_per_speed_s"] = s.pixel_sigma_per_speed_s;
  d["map_keyframes"] = s.map_keyframes;
  d["map_points"] = s.map_points;
  d["map_queries"] = s.map_queries;
  d["map_recognitions"] = s.map_recognitions;
  d["map_matches"] = s.map_matches;
  return d;
}

py::dict timingDict(const EstimatorTiming& t) {
  py::dict d;
  d["frontend_ms"] = t.frontend_ms;
  d["init_ms"] = t.init_ms;
  d["optimization_ms"] = t.optimization_ms;
  d["marginalization_ms"] = t.marginalization_ms;
  d["refinement_ms"] = t.refinement_ms;
  d["map_ms"] = t.map_ms;
  d["total_ms"] = t.total_ms;
  return d;
}

// ---- the estimator frame by frame ----

struct PyEstimator {
  std::unique_ptr<Estimator> estimator;
  Trajectory poses;
};

py::object stateOrNone(const std::optional<NavState>& s) {
  return s ? py::cast(*s) : py::none();
}

std::optional<NavState> addImuSamples(Estimator& e, const py::object& t_ns, const py::object& gyro,
                                      const py::object& accel) {
  if (py::isinstance<ImuSample>(t_ns)) {
    if (!gyro.is_none() || !accel.is_none()) throw InputError("add_imu: an ImuSample carries its own gyro and accel");
    return e.addImu(py::cast<const ImuSample&>(t_ns));
  }
  if (gyro.is_none() || accel.is_none()) throw InputError("add_imu: expected (t_ns, gyro, accel) or an ImuSample");
  const auto t = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(t_ns);
  if (!t || t.ndim() > 1) throw InputError("add_imu: t_ns must be an integer or a 1-d array of nanoseconds");
  if (t.ndim() == 0)
    return e.addImu(ImuSample{t.at(), vector3(gyro, "add_imu: gyro"), vector3(accel, "add_imu: accel")});
  const auto g = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(gyro);
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(accel);
  const py::ssize_t n = t.shape(0);
  const auto rows = [&](const py::array_t<double, py::array::c_style | py::array::forcecast>& x) {
    return x && x.ndim() == 2 && x.shape(0) == n && x.shape(1) == 3;
  };
  if (!rows(g) || !rows(a)) {
    throw InputError("add_imu: with " + std::to_string(n) + " stamps, gyro and accel must be of shape (" +
                     std::to_string(n) + ", 3)");
  }
  std::optional<NavState> last;
  for (py::ssize_t i = 0; i < n; ++i) {
    last = e.addImu(ImuSample{t.at(i), {g.at(i, 0), g.at(i, 1), g.at(i, 2)}, {a.at(i, 0), a.at(i, 1), a.at(i, 2)}});
  }
  return last;
}

// ---- a whole run ----

// A reader that reads another one it does not own (a Dataset object's, for run()).
class BorrowedReader : public DatasetReader {
 public:
  explicit BorrowedReader(DatasetReader& inner) : DatasetReader(0), inner_(inner) {}
  bool next(SensorEvent* event) override { return inner_.next(event); }
  const SensorCalibration* calibration() const override { return inner_.calibration(); }
  std::optional<Trajectory> groundTruth() const override { return inner_.groundTruth(); }
  std::string description() const override { return inner_.description(); }
  DatasetContents contents() const override { return inner_.contents(); }
  size_t frameCount() const override { return inner_.frameCount(); }

 private:
  DatasetReader& inner_;
};

// OpenCV single-threaded for the run, as rgbdvio_run has it; the caller's setting afterwards.
class OpenCvThreadsScope {
 public:
  explicit OpenCvThreadsScope(int n) : previous_(cv::getNumThreads()) { cv::setNumThreads(n); }
  ~OpenCvThreadsScope() { cv::setNumThreads(previous_); }
  OpenCvThreadsScope(const OpenCvThreadsScope&) = delete;
  OpenCvThreadsScope& operator=(const OpenCvThreadsScope&) = delete;

 private:
  int previous_;
};

// Per-frame columns of a run.
struct FrameLog {
  std::vector<int64_t> t_ns;
  std::vector<std::string> status, message;
  std::vector<bool> keyframe, has_pose;
  std::vector<int> features, features_with_depth, landmarks;
  std::vector<double> total_ms, frontend_ms, init_ms, optimization_ms, marginalization_ms, refinement_ms, map_ms;
  std::vector<double> td_s, depth_scale, imu_chi2;
  std::vector<Eigen::Vector3d> p_w_b, v_w_b, accel_bias, gyro_bias;
  std::vector<Eigen::Vector4d> q_w_b;

  void add(const EstimatorResult& r) {
    t_ns.push_back(r.t_ns);
    status.emplace_back(toString(r.status));
    message.push_back(r.message);
    keyframe.push_back(r.is_keyframe);
    has_pose.push_back(r.has_pose);
    features.push_back(r.num_features);
    features_with_depth.push_back(r.num_features_with_depth);
    landmarks.push_back(r.num_landmarks);
    total_ms.push_back(r.timing.total_ms);
    frontend_ms.push_back(r.timing.frontend_ms);
    init_ms.push_back(r.timing.init_ms);
    optimization_ms.push_back(r.timing.optimization_ms);
    marginalization_ms.push_back(r.timing.marginalization_ms);
    refinement_ms.push_back(r.timing.refinement_ms);
    map_ms.push_back(r.timing.map_ms);
    td_s.push_back(r.td_s);
    depth_scale.push_back(r.depth_scale);
    imu_chi2.push_back(r.imu_chi2);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Eigen::Vector3d none3 = Eigen::Vector3d::Constant(nan);
    p_w_b.push_back(r.has_pose ? r.state.p_w_b : none3);
    v_w_b.push_back(r.has_pose ? r.state.v_w_b : none3);
    accel_bias.push_back(r.has_pose ? r.state.accel_bias : none3);
    gyro_bias.push_back(r.has_pose ? r.state.gyro_bias : none3);
    q_w_b.push_back(r.has_pose ? quaternionXyzw(r.state.q_w_b) : Eigen::Vector4d::Constant(nan));
  }

  py::dict columns() const {
    const py::module_ np = py::module_::import("numpy");
    const auto vec = [](const auto& v) { return py::array(py::cast(v)); };
    const auto flags = [&](const std::vector<bool>& v) { return np.attr("array")(py::cast(v), "dtype"_a = "bool"); };
    const auto rows = [](const auto& v, int dim) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(static_cast<Eigen::Index>(v.size()),
                                                                               dim);
      for (size_t i = 0; i < v.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
      return py::cast(m);
    };
    py::dict d;
    d["t_ns"] = np.attr("array")(py::cast(t_ns), "dtype"_a = "int64");
    d["status"] = np.attr("array")(py::cast(status), "dtype"_a = "str");
    d["keyframe"] = flags(keyframe);
    d["has_pose"] = flags(has_pose);
    d["features"] = vec(features);
    d["features_with_depth"] = vec(features_with_depth);
    d["landmarks"] = vec(landmarks);
    d["total_ms"] = vec(total_ms);
    d["frontend_ms"] = vec(frontend_ms);
    d["init_ms"] = vec(init_ms);
    d["optimization_ms"] = vec(optimization_ms);
    d["marginalization_ms"] = vec(marginalization_ms);
    d["refinement_ms"] = vec(refinement_ms);
    d["map_ms"] = vec(map_ms);
    d["td_s"] = vec(td_s);
    d["depth_scale"] = vec(depth_scale);
    d["imu_chi2"] = vec(imu_chi2);
    d["p_w_b"] = rows(p_w_b, 3);
    d["q_w_b"] = rows(q_w_b, 4);
    d["v_w_b"] = rows(v_w_b, 3);
    d["accel_bias"] = rows(accel_bias, 3);
    d["gyro_bias"] = rows(gyro_bias, 3);
    d["message"] = py::cast(message);
    return d;
  }
};

struct RunResult {
  py::object trajectory, frames, stats, evaluation, evaluation_error, options, description, mode;
  double wall_s = 0.0;
};

// ---- evaluation ----

py::dict evaluationDict(const Trajectory& gt, const Trajectory& est, const EvaluationOptions& options,
                        const EvaluationInfo& info) {
  const EvaluationResult r = evaluateTrajectory(gt, est, options);
  py::dict d = py::module_::import("json").attr("loads")(evaluationJson(r, info));
  const AteResult& a = r.ate;
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  Rows p_gt(static_cast<Eigen::Index>(a.p_gt.size()), 3), p_est(static_cast<Eigen::Index>(a.p_est_aligned.size()), 3);
  for (size_t i = 0; i < a.p_gt.size(); ++i) p_gt.row(static_cast<Eigen::Index>(i)) = a.p_gt[i].transpose();
  for (size_t i = 0; i < a.p_est_aligned.size(); ++i) {
    p_est.row(static_cast<Eigen::Index>(i)) = a.p_est_aligned[i].transpose();
  }
  const py::module_ np = py::module_::import("numpy");
  d["t_ns"] = np.attr("array")(py::cast(a.t_ns), "dtype"_a = "int64");
  d["errors_m"] = py::array(py::cast(a.errors_m));
  d["p_gt"] = py::cast(p_gt);
  d["p_est_aligned"] = py::cast(p_est);
  return d;
}

EvaluationOptions evaluationOptions(double max_diff, bool sim3, double rpe_delta_m, double rpe_delta_s) {
  EvaluationOptions o;
  o.association.max_diff_s = max_diff;
  o.sim3 = sim3;
  o.rpe_delta_m = rpe_delta_m;
  o.rpe_delta_s = rpe_delta_s;
  o.validate();
  return o;
}

}  // namespace

void bindEstimation(py::module_& m) {
  py::class_<EstimatorResult>(m, "FrameResult", "The estimator's answer for one frame: status, state, timings.")
      .def_readonly("t_ns", &EstimatorResult::t_ns)
      .def_property_readonly("status", [](const EstimatorResult& r) { return std::string(toString(r.status)); })
      .def_readonly("has_pose", &EstimatorResult::has_pose)
      .def_property_readonly("state",
                             [](const EstimatorResult& r) { return r.has_pose ? py::cast(r.state) : py::none(); })
      .def_readonly("is_keyframe", &EstimatorResult::is_keyframe)
      .def_readonly("num_features", &EstimatorResult::num_features)
      .def_readonly("num_features_with_depth", &EstimatorResult::num_features_with_depth)
      .def_readonly("num_landmarks", &EstimatorResult::num_landmarks)
      .def_readonly("td_s", &EstimatorResult::td_s)
      .def_property_readonly("T_b_c", [](const EstimatorResult& r) { return transformMatrix(r.T_b_c); })
      .def_readonly("depth_scale", &EstimatorResult::depth_scale)
      .def_readonly("imu_chi2", &EstimatorResult::imu_chi2)
      .def_readonly("landmarks_kept", &EstimatorResult::landmarks_kept)
      .def_readonly("landmarks_kept_free", &EstimatorResult::landmarks_kept_free)
      .def_readonly("landmarks_rejected", &EstimatorResult::landmarks_rejected)
      .def_readonly("landmarks_rejected_fixed", &EstimatorResult::landmarks_rejected_fixed)
      .def_readonly("sigma_tau_px", &EstimatorResult::sigma_tau_px)
      .def_readonly("kappa_s", &EstimatorResult::kappa_s)
      .def_property_readonly("timing", [](const EstimatorResult& r) { return timingDict(r.timing); })
      .def_readonly("message", &EstimatorResult::message)
      .def("__repr__", [](const EstimatorResult& r) {
        std::ostringstream os;
        os << "FrameResult(t_ns=" << r.t_ns << ", " << toString(r.status) << (r.is_keyframe ? ", keyframe" : "") << ", "
           << r.num_features << " features, " << r.timing.total_ms << " ms)";
        return os.str();
      });

  py::class_<PyEstimator>(m, "Estimator",
                          "The sliding-window RGB-D-inertial estimator: feed IMU samples and frames in time order.")
      .def(py::init([](const py::object& config, const py::object& calibration) {
             if (calibration.is_none()) {
               throw ConfigError(
                   "Estimator: calibration is needed (an rgbdvio.Calibration, e.g. Dataset.calibration, or a "
                   "VINS-style YAML path)");
             }
             const SensorCalibration cal = calibrationArgument(calibration, "Estimator: calibration");
             EstimatorRunSettings settings;
             applyConfig(config, &settings);
             auto e = std::make_unique<PyEstimator>();
             e->estimator = std::make_unique<Estimator>(cal.camera, cal.T_b_c, estimatorOptionsForRun(cal, settings));
             return e;
           }),
           py::arg("config") = py::none(), py::kw_only(), py::arg("calibration") = py::none(),
           "config: None, a YAML file of estimator options, or a dict of option names (nested dicts or dotted "
           "names); calibration: an rgbdvio.Calibration or a VINS-style YAML path.")
      .def(
          "add_imu",
          [](PyEstimator& e, const py::object& t_ns, const py::object& gyro, const py::object& accel) {
            return stateOrNone(addImuSamples(*e.estimator, t_ns, gyro, accel));
          },
          py::arg("t_ns"), py::arg("gyro") = py::none(), py::arg("accel") = py::none(),
          "One sample (an ImuSample, or t_ns with gyro and accel (3,)) or N (t_ns (N,), gyro and accel (N, 3)). "
          "Returns the IMU-rate state of the last one once initialized, else None.")
      .def(
          "add_frame",
          [](PyEstimator& e, const py::object& frame, const py::object& image, const py::object& depth) {
            RgbdFrame f;
            if (py::isinstance<RgbdFrame>(frame)) {
              if (!image.is_none() || !depth.is_none()) throw InputError("add_frame: a Frame carries its own images");
              f = py::cast<const RgbdFrame&>(frame);
            } else {
              if (image.is_none()) throw InputError("add_frame: expected a Frame, or t_ns with an image");
              f.t_ns = py::cast<int64_t>(frame);
              f.image = imageFromArray(image, "add_frame: image");
              if (!depth.is_none()) f.depth = depthFromArray(depth, "add_frame: depth");
            }
            EstimatorResult r;
            {
              py::gil_scoped_release release;
              r = e.estimator->addFrame(f);
            }
            appendPose(&e.poses, r);
            return r;
          },
          py::arg("frame"), py::arg("image") = py::none(), py::arg("depth") = py::none(),
          "A Frame, or t_ns with an image (uint8 (H, W) or (H, W, 3) BGR) and a depth (float32 metres). Returns "
          "the frame's FrameResult.")
      .def(
          "poses",
          [](const PyEstimator& e) {
            PyTrajectory t;
            t.poses = e.poses;
            return t;
          },
          "The trajectory so far: one pose per frame with a pose, stamps strictly increasing (what rgbdvio_run "
          "writes).")
      .def("reset", [](PyEstimator& e) { e.estimator->reset(); })
      .def_property_readonly("stats", [](const PyEstimator& e) { return statsDict(e.estimator->stats()); })
      .def_property_readonly("options", [](const PyEstimator& e) { return optionsDict(e.estimator->options()); });

  m.def(
      "estimator_options",
      [](const py::object& config, const py::object& calibration, const std::string& mode) {
        EstimatorRunSettings settings;
        settings.mode = parseEstimatorMode(mode);
        applyConfig(config, &settings);
        SensorCalibration cal;
        if (!calibration.is_none()) cal = calibrationArgument(calibration, "estimator_options: calibration");
        return optionsDict(estimatorOptionsForRun(cal, settings));
      },
      py::arg("config") = py::none(), py::kw_only(), py::arg("calibration") = py::none(), py::arg("mode") = "rgbdvio",
      "Every estimator option by name with its value (rgbdvio_run --print-options), after the calibration "
      "(default: the library's), the mode and config.");

  py::class_<RunResult>(m, "RunResult", "What run() gives: the trajectory, per-frame columns, counters, evaluation.")
      .def_readonly("trajectory", &RunResult::trajectory)
      .def_readonly("frames", &RunResult::frames)
      .def_readonly("stats", &RunResult::stats)
      .def_readonly("evaluation", &RunResult::evaluation)
      .def_readonly("evaluation_error", &RunResult::evaluation_error)
      .def_readonly("options", &RunResult::options)
      .def_readonly("description", &RunResult::description)
      .def_readonly("mode", &RunResult::mode)
      .def_readonly("wall_s", &RunResult::wall_s)
      .def("__repr__", [](const RunResult& r) {
        return "RunResult(" + py::cast<std::string>(py::repr(r.trajectory)) + ", mode " +
               py::cast<std::string>(r.mode) + ")";
      });

  m.def(
      "run",
      [](const py::object& dataset, const py::object& config, const std::string& mode, const py::object& calibration,
         const py::object& estimate_td, const py::object& estimate_extrinsic, const py::object& estimate_depth_scale,
         int threads, const py::object& faults,
         const py::object& max_frames, const py::object& gt, bool prefetch, const py::object& sim_duration,
         const py::object& sim_seed) {
        EstimatorRunSettings settings;
        settings.mode = parseEstimatorMode(mode);
        // None: the estimator's default; True or False: on or off.
        const auto optionalFlag = [](const py::object& o) {
          return o.is_none() ? std::optional<bool>() : std::optional<bool>(py::cast<bool>(o));
        };
        settings.estimate_td = optionalFlag(estimate_td);
        settings.estimate_extrinsic = optionalFlag(estimate_extrinsic);
        settings.estimate_depth_scale = optionalFlag(estimate_depth_scale);
        if (threads < 1) throw ConfigError("threads must be at least 1");
        settings.num_threads = threads;
        applyConfig(config, &settings);
        const long long max_n = max_frames.is_none() ? -1 : py::cast<long long>(max_frames);
        if (!max_frames.is_none() && max_n < 0) throw ConfigError("max_frames: expected a non-negative integer");

        // The stream: a path opened here (as open_dataset does), or a Dataset object read on.
        std::unique_ptr<DatasetReader> reader;
        std::unique_ptr<PyDataset> opened;
        if (py::isinstance<PyDataset>(dataset)) {
          if (!calibration.is_none() || !sim_duration.is_none() || !sim_seed.is_none()) {
            throw ConfigError(
                "run: calibration, sim_duration and sim_seed apply to a dataset run opens; give them to "
                "open_dataset");
          }
          reader = std::make_unique<BorrowedReader>(py::cast<const PyDataset&>(dataset).get());
        } else {
          std::string name;
          reader = openReader(dataset, calibration, true, sim_duration, sim_seed, &name);
        }
        if (prefetch) reader = std::make_unique<PrefetchingReader>(std::move(reader));
        if (!faults.is_none()) {
          reader =
              std::make_unique<FaultInjectingReader>(std::move(reader), parseFaultPlan(py::cast<std::string>(faults)));
        }
        const SensorCalibration* cal = reader->calibration();
        if (cal == nullptr) {
          throw ConfigError(reader->description() + ": the dataset carries no calibration; give one with calibration=");
        }
        Estimator estimator(cal->camera, cal->T_b_c, estimatorOptionsForRun(*cal, settings));

        RunResult result;
        result.description = py::str(reader->description());
        result.mode = py::str(toString(settings.mode));
        FrameLog log;
        Trajectory trajectory;
        const auto wall0 = std::chrono::steady_clock::now();
        {
          py::gil_scoped_release release;
          OpenCvThreadsScope single_threaded(1);
          long long frames = 0;
          SensorEvent ev;
          while (reader->next(&ev)) {
            if (ev.kind == SensorEvent::Kind::imu) {
              estimator.addImu(ev.imu);
              continue;
            }
            if (max_n >= 0 && frames >= max_n) break;
            const EstimatorResult r = estimator.addFrame(ev.frame);
            ++frames;
            log.add(r);
            appendPose(&trajectory, r);
            ev = SensorEvent();
            if (frames % 16 == 0) {
              py::gil_scoped_acquire acquire;  // Ctrl-C in a notebook stops the run
              if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            }
          }
        }
        result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

        // The evaluation: against gt (a file or a Trajectory), the dataset's own ground truth by
        // default, none with gt=False.
        result.evaluation = py::none();
        result.evaluation_error = py::none();
        std::optional<Trajectory> truth;
        EvaluationInfo info;
        if (gt.is_none()) {
          truth = reader->groundTruth();
          info.gt_path = py::cast<std::string>(result.description) + " (ground truth)";
          info.gt_format = "tum";
        } else if (!(py::isinstance<py::bool_>(gt) && !py::cast<bool>(gt))) {
          truth = trajectoryArgument(gt, "run: gt", &info.gt_path, &info.gt_format);
        }
        if (truth && trajectory.size() >= 3) {
          info.est_format = "tum";
          info.gt_poses = truth->size();
          info.est_poses = trajectory.size();
          try {
            result.evaluation = evaluationDict(*truth, trajectory, EvaluationOptions{}, info);
          } catch (const Error& e) {
            result.evaluation_error = py::str(e.what());
          }
        }
        result.trajectory = py::cast(PyTrajectory{std::move(trajectory)});
        result.frames = log.columns();
        result.stats = statsDict(estimator.stats());
        result.options = optionsDict(estimator.options());
        return result;
      },
      py::arg("dataset"), py::arg("config") = py::none(), py::arg("mode") = "rgbdvio", py::kw_only(),
      py::arg("calibration") = py::none(), py::arg("estimate_td") = py::none(), py::arg("estimate_extrinsic") = py::none(),
      py::arg("estimate_depth_scale") = py::none(), py::arg("threads") = 1, py::arg("faults") = py::none(),
      py::arg("max_frames") = py::none(), py::arg("gt") = py::none(), py::arg("prefetch") = true,
      py::arg("sim_duration") = py::none(), py::arg("sim_seed") = py::none(),
      "A whole run, as rgbdvio_run does it: dataset is a path (or 'sim:NAME') or a Dataset; mode rgbdvio, "
      "fixed_depth, no_depth or epnp_init; config as for Estimator (applied after mode); faults as "
      "rgbdvio_run --faults; estimate_td, estimate_extrinsic, estimate_depth_scale None for the estimator's default. Evaluated against gt (a file or a Trajectory; default the dataset's ground truth; "
      "False: none).");

  m.def(
      "evaluate",
      [](const py::object& gt, const py::object& est, double max_diff, bool sim3, double rpe_delta_m,
         double rpe_delta_s) {
        const EvaluationOptions options = evaluationOptions(max_diff, sim3, rpe_delta_m, rpe_delta_s);
        EvaluationInfo info;
        info.options = options;
        const Trajectory g = trajectoryArgument(gt, "evaluate: gt", &info.gt_path, &info.gt_format);
        const Trajectory e = trajectoryArgument(est, "evaluate: est", &info.est_path, &info.est_format);
        const std::string gt_name = info.gt_path.empty() ? "the ground-truth Trajectory" : info.gt_path;
        const std::string est_name = info.est_path.empty() ? "the estimated Trajectory" : info.est_path;
        if (g.empty()) throw DataError(gt_name + ": no pose in the ground-truth file");
        if (e.empty()) throw DataError(est_name + ": no pose in the estimate file");
        info.gt_poses = g.size();
        info.est_poses = e.size();
        try {
          return evaluationDict(g, e, options, info);
        } catch (const InputError& err) {
          throw InputError("evaluating " + est_name + " against " + gt_name + ": " + err.what());
        }
      },
      py::arg("gt"), py::arg("est"), py::kw_only(), py::arg("max_diff") = 0.02, py::arg("sim3") = false,
      py::arg("rpe_delta_m") = 1.0, py::arg("rpe_delta_s") = 1.0,
      "ATE and RPE of est against gt (files or Trajectory objects), as rgbdvio_eval --json gives them, with the "
      "matched stamps, per-pose errors and aligned positions as arrays.");

#ifdef RGBDVIO_PYTHON_WITH_SIM
  m.def("builtin_trajectories", [] {
    py::dict d;
    for (const std::string& name : sim::builtinTrajectoryNames())
      d[py::str(name)] = sim::builtinTrajectoryDescription(name);
    return d;
  });

  m.def(
      "simulate",
      [](const py::object& out, const py::object& builtin, const py::object& trajectory, const py::object& config,
         const py::object& duration, const py::object& seed, const py::object& gravity, bool quiet) {
        const std::string out_dir = pathArgument(out, "simulate: out");
        if (!builtin.is_none() && !trajectory.is_none()) {
          throw ConfigError("simulate: give either trajectory or builtin, not both");
        }
        sim::SimConfig cfg;
        if (!config.is_none()) cfg.loadYaml(pathArgument(config, "simulate: config"));
        if (!seed.is_none()) {
          const long long s = py::cast<long long>(seed);
          if (s < 0) throw ConfigError("simulate: seed must be a non-negative integer, got " + std::to_string(s));
          cfg.seed = static_cast<uint64_t>(s);
        }
        if (!trajectory.is_none()) cfg.trajectory = pathArgument(trajectory, "simulate: trajectory");
        if (!builtin.is_none()) {
          cfg.trajectory.clear();
          cfg.builtin = py::cast<std::string>(builtin);
        }
        if (!gravity.is_none()) {
          cfg.gravity_dir = vector3(gravity, "simulate: gravity");
          if (cfg.gravity_dir.norm() < 1e-9) throw ConfigError("simulate: gravity must not be the zero vector");
          cfg.gravity_set = true;
        }
        if (!duration.is_none()) {
          const double d = py::cast<double>(duration);
          if (!(d > 0.0) || !std::isfinite(d)) {
            throw ConfigError("simulate: duration must be a positive number, got " +
                              py::cast<std::string>(py::str(duration)));
          }
          cfg.sequence.duration_s = d;
        }
        if (quiet) cfg.sequence.show_progress = false;
        cfg.validate();
        sim::SimulationRun run;
        {
          py::gil_scoped_release release;
          run = sim::simulateSequence(cfg, out_dir, cfg.sequence.show_progress ? &std::cerr : nullptr,
                                      quiet ? nullptr : &std::cerr);
        }
        const sim::SequenceSummary& s = run.summary;
        py::dict d;
        d["out"] = out_dir;
        d["frames_written"] = s.frames_written;
        d["frames_dropped"] = s.frames_dropped;
        d["depth_frames_missing"] = s.depth_frames_missing;
        d["imu_samples"] = s.imu_samples;
        d["t_start_ns"] = s.t_start_ns;
        d["t_end_ns"] = s.t_end_ns;
        d["duration_s"] = nsToSeconds(s.t_end_ns - s.t_start_ns);
        d["render_seconds"] = s.render_seconds;
        d["total_seconds"] = s.total_seconds;
        d["scene"] = run.scene_summary;
        return d;
      },
      py::arg("out"), py::kw_only(), py::arg("builtin") = py::none(), py::arg("trajectory") = py::none(),
      py::arg("config") = py::none(), py::arg("duration") = py::none(), py::arg("seed") = py::none(),
      py::arg("gravity") = py::none(), py::arg("quiet") = true,
      "Simulates a sequence and writes it into out in the project's format, as rgbdvio_sim does: a built-in "
      "trajectory (default handheld_loop) or a trajectory file (TUM or VINS csv), a simulator config YAML, the "
      "first duration seconds, the seed. Returns the writer's summary.");
#endif
}

}  // namespace rgbdvio::python
