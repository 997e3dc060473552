#include <rgbdvio/sim/recording_converter.h>

#include "dataset_files.h"

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/io/imu_csv.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/io/tum_rgbd_dataset.h>
#include <rgbdvio/sim/png_encoder.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <regex>

namespace rgbdvio::sim {
namespace {

namespace fs = std::filesystem;
using detail::makeDir;
using detail::openOut;

RecordingCamera tumCamera(const std::string& name, double fx, double fy, double cx, double cy,
                          std::array<double, 5> d) {
  RecordingCamera c;
  c.name = name;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  c.distortion = d;
  return c;
}

cv::Mat cvMatrix(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The stamps' period (the median of ten-frame spans, which no stamp pattern or dropped frame
// tilts: TUM's Kinect stamps alternate 32, 32, 36 ms) and their jitter, σ of white noise on
// each stamp from the second differences (variance 6σ²), which a drifting clock does not bias.
void stampTiming(const std::vector<int64_t>& t_ns, double* period_s, double* jitter_rms_s) {
  *period_s = 0.0;
  *jitter_rms_s = 0.0;
  if (t_ns.size() < 3) return;
  std::vector<double> spans;
  constexpr size_t kSpan = 10;
  for (size_t k = 0; k + kSpan < t_ns.size(); ++k) spans.push_back(nsToSeconds(t_ns[k + kSpan] - t_ns[k]) / kSpan);
  *period_s =
      spans.empty() ? nsToSeconds(t_ns.back() - t_ns.front()) / static_cast<double>(t_ns.size() - 1) : median(spans);
  double ss = 0.0;
  size_t n = 0;
  for (size_t k = 1; k + 1 < t_ns.size(); ++k) {
    const double d2 = nsToSeconds(t_ns[k + 1] - t_ns[k]) - nsToSeconds(t_ns[k] - t_ns[k - 1]);
    if (std::abs(d2) > 0.5 * *period_s) continue;  // a dropped frame, not jitter
    ss += d2 * d2;
    ++n;
  }
  if (n > 0) *jitter_rms_s = std::sqrt(ss / (6.0 * static_cast<double>(n)));
}

void writeCalibrationYaml(const fs::path& path, const PinholeCamera& cam, const RecordingConversionOptions& o) {
  cv::FileStorage f(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!f.isOpened()) throw DataError(path.string() + ": cannot open for writing");
  f.writeComment(
      "A real recording converted by rgbdvio_sim --from-recording (VINS-style layout: loadVinsConfig reads "
      "it). The images are undistorted; the IMU is synthesized in the colour camera's frame.");
  f << "model_type"
    << "PINHOLE";
  f << "camera_name" << o.camera.name;
  f << "image_width" << cam.width() << "image_height" << cam.height();
  f << "distortion_parameters"
    << "{"
    << "k1" << 0.0 << "k2" << 0.0 << "p1" << 0.0 << "p2" << 0.0 << "}";
  f << "projection_parameters"
    << "{"
    << "fx" << cam.fx() << "fy" << cam.fy() << "cx" << cam.cx() << "cy" << cam.cy() << "}";
  f.writeComment("T_b_c: camera -> IMU body (the synthesized IMU's axes are the camera's)");
  f << "extrinsicRotation" << cvMatrix(Eigen::Matrix3d::Identity());
  f << "extrinsicTranslation" << cv::Mat(cv::Mat::zeros(3, 1, CV_64F));
  f << "depth_scale" << o.camera.depth_scale << "min_depth_range" << o.camera.min_depth_m << "max_depth_range"
    << o.camera.max_depth_m << "valid_depth_range" << std::min(3.0, o.camera.max_depth_m);
  f.writeComment("IMU noise: the continuous-time densities of the synthesis");
  f << "acc_n" << o.imu.noise.accel_noise_density << "gyr_n" << o.imu.noise.gyro_noise_density << "acc_w"
    << o.imu.noise.accel_random_walk << "gyr_w" << o.imu.noise.gyro_random_walk;
  f << "g_norm" << o.imu.g_norm;
  f << "td" << 0.0;
  f << "rolling_shutter" << (o.camera.rolling_shutter_tr_s > 0.0 ? 1 : 0) << "rolling_shutter_tr"
    << o.camera.rolling_shutter_tr_s;
  f << "depth_td" << o.camera.depth_td_s;
  f << "imu_rate_hz" << o.imu.rate_hz;
  f << "imu_accel_unit"
    << "m/s^2";
}

void writeVector(cv::FileStorage& f, const char* name, const Eigen::Vector3d& v) {
  f << name << "[:" << v.x() << v.y() << v.z() << "]";
}

class Progress {
 public:
  Progress(std::ostream* out, size_t total) : out_(out), total_(total) {}
  void update(size_t done, bool final_line = false) {
    if (out_ == nullptr) return;
    const auto now = std::chrono::steady_clock::now();
    if (!final_line && std::chrono::duration<double>(now - last_).count() < 1.0) return;
    last_ = now;
    char line[120];
    std::snprintf(line, sizeof(line), "\rrgbdvio_sim: converted frame %zu/%zu", done, total_);
    *out_ << line << (final_line ? "\n" : "") << std::flush;
  }

 private:
  std::ostream* out_;
  size_t total_;
  std::chrono::steady_clock::time_point last_{};
};

// The accelerometer's observations of the spline with its stamps shifted by `offset_s`.
std::vector<AccelerometerObservation> accelerometerObservations(const std::vector<ImuSample>& accel,
                                                                const Se3Spline& spline, double offset_s) {
  std::vector<AccelerometerObservation> obs;
  for (const ImuSample& s : accel) {
    const double t = nsToSeconds(s.t_ns) + offset_s;
    if (t < spline.startTime() || t > spline.endTime() || !s.accel.allFinite()) continue;
    const SplineState st = spline.evaluate(t);
    obs.push_back({s.accel, st.T_w_b.rotation(), st.a_w});
  }
  return obs;
}

// Gravity, the accelerometer's mounting and bias, and its time offset (t_true = t_stamp +
// offset) by a scan over ±0.3 s: a consumer sensor's accelerometer is filtered and stamped
// late, and a lag turns every rotation into a residual. False when too few samples overlap.
bool fitGravityWithDelay(const std::vector<ImuSample>& accel, const Se3Spline& spline, AccelerometerGravityFit* fit,
                         double* offset_s) {
  std::vector<AccelerometerObservation> obs = accelerometerObservations(accel, spline, 0.0);
  if (obs.size() < 10) return false;
  AccelerometerGravityFit best = fitAccelerometerGravity(obs);
  double best_offset = 0.0;
  constexpr double kMaxOffset = 0.3;
  constexpr double kStep = 0.005;
  for (int direction : {-1, 1}) {
    AccelerometerGravityFit previous = best;
    for (double off = direction * kStep; std::abs(off) <= kMaxOffset + 1e-12; off += direction * kStep) {
      obs = accelerometerObservations(accel, spline, off);
      if (obs.size() < 10) break;
      previous = refineAccelerometerGravity(obs, previous);
      if (previous.rms_residual_mps2 < best.rms_residual_mps2) {
        best = previous;
        best_offset = off;
      }
    }
  }
  *fit = best;
  *offset_s = best_offset;
  return true;
}

}  // namespace

void RecordingCamera::validate() const {
  const auto positive = [&](double v, const char* what) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError("recording camera '" + name + "': " + what + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  if (width <= 0 || height <= 0) throw ConfigError("recording camera '" + name + "': image size must be positive");
  positive(fx, "fx");
  positive(fy, "fy");
  positive(cx, "cx");
  positive(cy, "cy");
  positive(depth_scale, "depth_scale");
  positive(min_depth_m, "min_depth_m");
  positive(max_depth_m, "max_depth_m");
  if (max_depth_m <= min_depth_m)
    throw ConfigError("recording camera '" + name + "': max_depth_m must exceed min_depth_m");
  if (!(rolling_shutter_tr_s >= 0.0 && rolling_shutter_tr_s < 1.0) || !(std::abs(depth_td_s) < 1.0)) {
    throw ConfigError("recording camera '" + name + "': rolling_shutter_tr must be in [0, 1) s, depth_td below 1 s");
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) throw ConfigError("recording camera '" + name + "': a distortion coefficient is not finite");
  }
}

std::vector<std::string> recordingCameraNames() {
  return {"tum_fr1", "tum_fr2", "tum_fr3"};
}

RecordingCamera recordingCameraPreset(const std::string& name) {
  // The TUM RGB-D benchmark's published colour calibrations (its "file formats" page); fr3's
  // images were undistorted by the benchmark, so it has no distortion.
  if (name == "tum_fr1") {
    RecordingCamera c = tumCamera(name, 517.3, 516.5, 318.6, 255.3, {0.2624, -0.9531, -0.0054, 0.0026, 1.1633});
    // Measured on rgbd_dataset_freiburg1_rpy by sweeping the readout (docs/datasets.md).
    c.rolling_shutter_tr_s = 0.03;
    return c;
  }
  if (name == "tum_fr2")
    return tumCamera(name, 520.9, 521.0, 325.1, 249.7, {0.2312, -0.7849, -0.0033, -0.0001, 0.9172});
  if (name == "tum_fr3") return tumCamera(name, 535.4, 539.2, 320.1, 247.6, {0.0, 0.0, 0.0, 0.0, 0.0});
  std::string known;
  for (const auto& n : recordingCameraNames()) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError("unknown camera '" + name + "' (built-in: " + known + "; or a YAML file)");
}

RecordingCamera loadRecordingCamera(const std::string& path) {
  cv::FileStorage f;
  try {
    f.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw ConfigError(path + ": not a readable OpenCV YAML (" + e.msg + ")");
  }
  if (!f.isOpened()) throw ConfigError(path + ": cannot open the camera file");
  RecordingCamera c;
  c.name = fs::path(path).stem().string();
  const auto required = [&](const char* key) {
    const cv::FileNode n = f[key];
    if (n.empty() || (!n.isReal() && !n.isInt())) throw ConfigError(path + ": '" + key + "' (a number) is required");
    return static_cast<double>(n);
  };
  const auto optional = [&](const char* key, double fallback) {
    const cv::FileNode n = f[key];
    if (n.empty()) return fallback;
    if (!n.isReal() && !n.isInt()) throw ConfigError(path + ": '" + key + "' must be a number");
    return static_cast<double>(n);
  };
  c.width = static_cast<int>(required("image_width"));
  c.height = static_cast<int>(required("image_height"));
  c.fx = required("fx");
  c.fy = required("fy");
  c.cx = required("cx");
  c.cy = required("cy");
  const char* keys[5] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i) c.distortion[i] = optional(keys[i], 0.0);
  c.depth_scale = optional("depth_scale", c.depth_scale);
  c.min_depth_m = optional("min_depth_m", c.min_depth_m);
  c.max_depth_m = optional("max_depth_m", c.max_depth_m);
  c.rolling_shutter_tr_s = optional("rolling_shutter_tr", 0.0);
  c.depth_td_s = optional("depth_td", 0.0);
  try {
    c.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
  return c;
}

std::string presetForRecordingFolder(const std::string& dir) {
  // The folder's own name: "rgbd_dataset_freiburg1_rpy", or a short form such as "tum-fr1-rpy".
  const std::string name = fs::path(dir).lexically_normal().filename().string().empty()
                               ? fs::path(dir).lexically_normal().parent_path().filename().string()
                               : fs::path(dir).lexically_normal().filename().string();
  static const std::regex pattern("(^|[^a-z])(freiburg|fr)([123])([^0-9]|$)", std::regex::icase);
  std::smatch m;
  if (std::regex_search(name, m, pattern)) return "tum_fr" + m[3].str();
  return "";
}

void RecordingConversionOptions::validate() const {
  camera.validate();
  imu.validate();
  if (!(depth_association_s >= 0.0) || !std::isfinite(depth_association_s)) {
    throw ConfigError("depth_association_s must be finite and non-negative");
  }
  if (knot_intervals_s.empty()) throw ConfigError("knot_intervals_s must name at least one knot interval");
  for (double k : knot_intervals_s) {
    if (!(k > 0.0) || !std::isfinite(k)) throw ConfigError("knot_intervals_s: every interval must be positive");
  }
  if (!(mocap_position_sigma_m > 0.0) || !(mocap_rotation_sigma_rad > 0.0)) {
    throw ConfigError("mocap_position_sigma_m and mocap_rotation_sigma_rad must be positive");
  }
  if (!gravity_dir_mocap.allFinite() || gravity_dir_mocap.norm() < 1e-9) {
    throw ConfigError("gravity_dir_mocap must be a finite non-zero vector");
  }
  if (!(imu_lead_s >= 0.0) || !(duration_s >= 0.0)) throw ConfigError("imu_lead_s and duration_s must be >= 0");
  if (png_compression < 0 || png_compression > 9) throw ConfigError("png_compression must be 0..9");
}

RecordingConversionReport convertTumRecording(const std::string& dir, const std::string& out_dir,
                                              const RecordingConversionOptions& o, std::ostream* progress) {
  o.validate();
  RecordingConversionReport rep;
  const fs::path in(dir);
  if (!fs::is_directory(in)) throw DataError(dir + ": not a folder");
  const fs::path gt_path = in / "groundtruth.txt";
  if (!fs::is_regular_file(gt_path)) {
    throw DataError(gt_path.string() + ": missing (the converter synthesizes the IMU from the motion capture)");
  }
  const std::vector<TumListEntry> rgb = readTumList(dir, "rgb.txt");
  const std::vector<TumListEntry> depth = readTumList(dir, "depth.txt");
  rep.colour_frames_listed = rgb.size();
  rep.depth_frames_listed = depth.size();
  if (rgb.empty()) throw DataError((in / "rgb.txt").string() + ": lists no image");
  const Trajectory mocap_m = readTrajectory(gt_path.string());
  if (mocap_m.size() < 8) throw DataError(gt_path.string() + ": fewer than 8 poses");

  // ---- the spline of the mocap, its smoothing chosen on held-out poses ----
  Se3SplineFitOptions fit_options;
  fit_options.position_sigma_m = o.mocap_position_sigma_m;
  fit_options.rotation_sigma_rad = o.mocap_rotation_sigma_rad;
  rep.knots = chooseKnotInterval(mocap_m, o.knot_intervals_s, fit_options);
  fit_options.knot_interval_s = rep.knots.knot_interval_s;
  const Se3Spline spline_m = Se3Spline::fit(mocap_m, fit_options, &rep.spline_fit);

  // ---- gravity: from the accelerometer when there is one ----
  const fs::path accel_path = in / "accelerometer.txt";
  Eigen::Vector3d g_dir_m = o.gravity_dir_mocap.normalized();
  if (!o.gravity_given && fs::is_regular_file(accel_path)) {
    const std::vector<ImuSample> accel = readTumAccelerometer(accel_path.string());
    if (fitGravityWithDelay(accel, spline_m, &rep.gravity_fit, &rep.accelerometer_time_offset_s)) {
      rep.gravity_from_accelerometer = true;
      g_dir_m = rep.gravity_fit.gravity_t.normalized();
    }
  }
  rep.gravity_dir_mocap = g_dir_m;
  // W: gravity along −z, the yaw and origin of the mocap frame kept.
  const Transform T_w_m(gravityAlignedRotation(g_dir_m), Eigen::Vector3d::Zero());
  const Se3Spline spline = spline_m.transformed(T_w_m);

  // ---- which frames are written: inside the mocap's support (and the duration) ----
  const int64_t first_ns = rgb.front().t_ns;
  const int64_t t_lo_ns = secondsToNs(spline.startTime());
  const int64_t t_hi_ns = secondsToNs(spline.endTime());
  const int64_t t_stop_ns = o.duration_s > 0.0 ? first_ns + secondsToNs(o.duration_s) : t_hi_ns;
  std::vector<size_t> kept;
  for (size_t i = 0; i < rgb.size(); ++i) {
    if (rgb[i].t_ns > t_stop_ns) break;
    if (rgb[i].t_ns < t_lo_ns || rgb[i].t_ns > t_hi_ns) {
      ++rep.frames_outside_ground_truth;
      continue;
    }
    kept.push_back(i);
  }
  if (kept.empty()) throw DataError(dir + ": no colour frame lies inside the ground truth's time span");
  std::vector<int64_t> rgb_t;
  std::vector<int64_t> depth_t;
  for (const auto& e : rgb) rgb_t.push_back(e.t_ns);
  for (const auto& e : depth) depth_t.push_back(e.t_ns);
  const std::vector<std::ptrdiff_t> partner = pairByNearestStamp(rgb_t, depth_t, secondsToNs(o.depth_association_s));
  {
    std::vector<double> offsets;
    std::vector<int64_t> kept_t;
    for (size_t i : kept) {
      kept_t.push_back(rgb_t[i]);
      if (partner[i] >= 0) offsets.push_back(nsToSeconds(depth_t[static_cast<size_t>(partner[i])] - rgb_t[i]));
    }
    rep.median_depth_stamp_offset_s = median(offsets);
    stampTiming(kept_t, &rep.colour_frame_period_s, &rep.colour_stamp_jitter_rms_s);
  }

  const fs::path root(out_dir);
  for (const char* sub : {"cam0/data", "depth0/data", "imu0", "state_groundtruth_estimate0"}) makeDir(root / sub);

  // ---- IMU and the spline's state at the IMU rate ----
  const int64_t imu_start_ns = std::max(t_lo_ns, rgb_t[kept.front()] - secondsToNs(o.imu_lead_s));
  const int64_t imu_end_ns = std::min(t_hi_ns, rgb_t[kept.back()]);
  const ImuSynthesizer synth(spline, o.imu);
  const SynthesizedImu imu = synth.generate(imu_start_ns, imu_end_ns, o.seed);
  rep.imu_samples = imu.measured.size();
  writeEurocImuCsv((root / "imu0/data.csv").string(), imu.measured);
  detail::writeStateGroundTruth(root / "state_groundtruth_estimate0/data.csv", spline, imu);
  // The evaluation's truth is the capture itself, not the spline through it.
  Trajectory mocap_w;
  for (const StampedPose& sp : mocap_m) {
    if (sp.t_ns < imu_start_ns || sp.t_ns > imu_end_ns) continue;
    StampedPose w = sp;
    w.T_w_b = T_w_m * sp.T_w_b;
    mocap_w.push_back(w);
  }
  writeTumTrajectory((root / "groundtruth.tum").string(), mocap_w);

  // ---- images: undistorted onto the largest rectangle of valid pixels ----
  const RecordingCamera& c = o.camera;
  const cv::Size size(c.width, c.height);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0);
  const cv::Mat D =
      (cv::Mat_<double>(1, 5) << c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]);
  const bool distorted = std::any_of(c.distortion.begin(), c.distortion.end(), [](double d) { return d != 0.0; });
  const cv::Mat K_new = distorted ? cv::getOptimalNewCameraMatrix(K, D, size, 0.0, size) : K.clone();
  rep.undistorted_camera = PinholeCamera(c.width, c.height, K_new.at<double>(0, 0), K_new.at<double>(1, 1),
                                         K_new.at<double>(0, 2), K_new.at<double>(1, 2));
  cv::Mat map_x;
  cv::Mat map_y;
  cv::initUndistortRectifyMap(K, D, cv::Mat(), K_new, size, CV_32FC1, map_x, map_y);
  writeCalibrationYaml(root / "calibration.yaml", rep.undistorted_camera, o);

  const PngEncoding png{o.png_compression, PngDeflate::kDefault, PngFilter::kSub};
  std::ofstream cam_csv = openOut(root / "cam0/data.csv");
  std::ofstream depth_csv = openOut(root / "depth0/data.csv");
  cam_csv << "#timestamp [ns],filename\n";
  depth_csv << "#timestamp [ns],filename\n";
  Progress bar(progress, kept.size());
  const uint16_t min_units = static_cast<uint16_t>(std::clamp(std::ceil(c.min_depth_m * c.depth_scale), 0.0, 65535.0));
  const uint16_t max_units = static_cast<uint16_t>(std::clamp(std::floor(c.max_depth_m * c.depth_scale), 0.0, 65535.0));
  for (size_t n = 0; n < kept.size(); ++n) {
    const size_t i = kept[n];
    const cv::Mat colour = cv::imread(rgb[i].path, cv::IMREAD_COLOR);
    if (colour.empty()) throw DataError(rgb[i].where + ": cannot read the image " + rgb[i].path);
    if (colour.size() != size) {
      throw DataError(rgb[i].path + ": image is " + std::to_string(colour.cols) + "x" + std::to_string(colour.rows) +
                      ", the camera '" + c.name + "' is " + std::to_string(c.width) + "x" + std::to_string(c.height));
    }
    cv::Mat colour_u;
    cv::remap(colour, colour_u, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    const std::string name = std::to_string(rgb_t[i]) + ".png";
    writePngFile((root / "cam0/data" / name).string(), colour_u, png);
    cam_csv << rgb_t[i] << ',' << name << '\n';
    if (partner[i] < 0) {
      ++rep.frames_without_depth;
    } else {
      const TumListEntry& d = depth[static_cast<size_t>(partner[i])];
      const cv::Mat raw = cv::imread(d.path, cv::IMREAD_ANYDEPTH);
      if (raw.empty() || raw.type() != CV_16UC1 || raw.size() != size) {
        throw DataError(d.where + ": " + d.path + " is not a 16-bit depth image of the colour image's size");
      }
      // Nearest neighbour: interpolating across an edge would invent depths between surfaces.
      cv::Mat depth_u;
      cv::remap(raw, depth_u, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
      depth_u.forEach<uint16_t>([&](uint16_t& v, const int*) {
        if (v < min_units || v > max_units) v = 0;
      });
      writePngFile((root / "depth0/data" / name).string(), depth_u, png);
      depth_csv << rgb_t[i] << ',' << name << '\n';
    }
    ++rep.frames_written;
    bar.update(n + 1);
  }
  bar.update(kept.size(), true);
  cam_csv.close();
  depth_csv.close();
  if (!cam_csv || !depth_csv) throw DataError(out_dir + ": writing cam0/data.csv or depth0/data.csv failed");

  // ---- metadata: what was estimated, and from what ----
  const fs::path meta_path = root / "metadata.yaml";
  cv::FileStorage meta(meta_path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!meta.isOpened()) throw DataError(meta_path.string() + ": cannot open for writing");
  meta.writeComment("rgbdvio_sim --from-recording: a real recording, its IMU synthesized from the motion capture");
  meta << "format"
       << "rgbdvio-asl-rgbd 1";
  meta << "source" << ("recording " + fs::absolute(in).lexically_normal().string());
  meta << "camera" << c.name;
  meta << "seed" << std::to_string(o.seed);
  meta << "colour_frames_listed" << static_cast<int>(rep.colour_frames_listed) << "depth_frames_listed"
       << static_cast<int>(rep.depth_frames_listed) << "frames_written" << static_cast<int>(rep.frames_written)
       << "frames_outside_ground_truth" << static_cast<int>(rep.frames_outside_ground_truth) << "frames_without_depth"
       << static_cast<int>(rep.frames_without_depth) << "imu_samples" << static_cast<int>(rep.imu_samples);
  meta << "median_depth_stamp_offset_s" << rep.median_depth_stamp_offset_s;
  meta << "colour_frame_period_s" << rep.colour_frame_period_s << "colour_stamp_jitter_rms_s"
       << rep.colour_stamp_jitter_rms_s;
  meta << "gravity"
       << "{"
       << "source" << (rep.gravity_from_accelerometer ? "accelerometer" : "given");
  writeVector(meta, "direction_mocap", rep.gravity_dir_mocap);
  if (rep.gravity_from_accelerometer) {
    const AccelerometerGravityFit& g = rep.gravity_fit;
    writeVector(meta, "fitted_gravity_mocap", g.gravity_t);
    meta << "q_c_a_wxyz"
         << "[:" << g.q_c_a.w() << g.q_c_a.x() << g.q_c_a.y() << g.q_c_a.z() << "]";
    writeVector(meta, "accelerometer_bias", g.accel_bias);
    meta << "accelerometer_time_offset_s" << rep.accelerometer_time_offset_s;
    meta << "samples" << static_cast<int>(g.samples) << "rms_residual_mps2" << g.rms_residual_mps2
         << "attitude_spread_deg" << g.attitude_spread_deg;
  }
  meta << "}";
  meta << "spline_fit"
       << "{"
       << "knot_interval_s" << rep.knots.knot_interval_s << "candidates"
       << "[";
  for (const KnotIntervalCandidate& k : rep.knots.candidates) {
    meta << "{"
         << "knot_interval_s" << k.knot_interval_s << "held_out_position_rms_m" << k.held_out_position_rms_m
         << "held_out_rotation_rms_rad" << k.held_out_rotation_rms_rad << "score" << k.score << "}";
  }
  meta << "]";
  const Se3SplineFitReport& r = rep.spline_fit;
  meta << "samples" << static_cast<int>(r.num_samples) << "rms_position_error_m" << r.rms_position_error_m
       << "max_position_error_m" << r.max_position_error_m << "rms_rotation_error_rad" << r.rms_rotation_error_rad
       << "max_rotation_error_rad" << r.max_rotation_error_rad << "max_gap_s" << r.max_gap_s << "}";
  const Eigen::Vector3d bg0 = imu.gyro_bias.empty() ? Eigen::Vector3d::Zero() : imu.gyro_bias.front();
  const Eigen::Vector3d ba0 = imu.accel_bias.empty() ? Eigen::Vector3d::Zero() : imu.accel_bias.front();
  writeVector(meta, "initial_gyro_bias", bg0);
  writeVector(meta, "initial_accel_bias", ba0);
  meta << "undistorted_camera"
       << "{"
       << "fx" << rep.undistorted_camera.fx() << "fy" << rep.undistorted_camera.fy() << "cx"
       << rep.undistorted_camera.cx() << "cy" << rep.undistorted_camera.cy() << "}";
  meta.release();
  return rep;
}

}  // namespace rgbdvio::sim
