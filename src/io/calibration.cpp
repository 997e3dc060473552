#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/yaml_file.h>

#include <opencv2/core.hpp>

#include <Eigen/LU>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <vector>

namespace rgbdvio {
namespace {

cv::FileStorage openYaml(const std::string& path) {
  return openYamlFile(path);
}

// A field as a finite real number, or ConfigError naming it.
double readReal(const cv::FileNode& parent, const std::string& key, const std::string& where) {
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) throw ConfigError(where + ": missing field '" + key + "'");
  if (!n.isReal() && !n.isInt()) throw ConfigError(where + ": field '" + key + "' must be a number");
  const double v = static_cast<double>(n);
  if (!std::isfinite(v)) throw ConfigError(where + ": field '" + key + "' is not finite");
  return v;
}

double readRealOr(const cv::FileNode& parent, const std::string& key, double fallback, const std::string& where) {
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) return fallback;
  return readReal(parent, key, where);
}

int readPositiveInt(const cv::FileNode& parent, const std::string& key, const std::string& where) {
  const double v = readReal(parent, key, where);
  if (v <= 0.0 || v != std::floor(v) || v > std::numeric_limits<int>::max()) {
    throw ConfigError(where + ": field '" + key + "' must be a positive integer, got " + std::to_string(v));
  }
  return static_cast<int>(v);
}

// A numeric sequence of exactly `count` values, either a YAML list or an OpenCV matrix/map
// with rows, cols and data (EuRoC writes T_BS as such a map without the opencv-matrix tag).
std::vector<double> readNumbers(const cv::FileNode& parent, const std::string& key, size_t count,
                                const std::string& where) {
  cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) throw ConfigError(where + ": missing field '" + key + "'");
  std::vector<double> out;
  try {
    if (n.isMap()) {
      if (!n["data"].isSeq()) throw ConfigError(where + ": field '" + key + "' has no 'data' list");
      n = n["data"];
    }
    if (!n.isSeq()) throw ConfigError(where + ": field '" + key + "' must be a list of numbers");
    for (const auto& item : n) {
      if (!item.isReal() && !item.isInt()) {
        throw ConfigError(where + ": field '" + key + "' holds a value that is not a number");
      }
      out.push_back(static_cast<double>(item));
    }
  } catch (const cv::Exception& e) {
    throw ConfigError(where + ": field '" + key + "' is malformed: " + e.what());
  }
  if (out.size() != count) {
    throw ConfigError(where + ": field '" + key + "' must hold " + std::to_string(count) + " numbers, has " +
                      std::to_string(out.size()));
  }
  for (double v : out) {
    if (!std::isfinite(v)) throw ConfigError(where + ": field '" + key + "' holds a non-finite number");
  }
  return out;
}

Eigen::Matrix3d checkedRotation(const std::vector<double>& d, const std::string& where, const std::string& key) {
  Eigen::Matrix3d R;
  R << d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8];
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-3 || R.determinant() < 0.0) {
    throw ConfigError(where + ": field '" + key + "' is not a rotation (|RᵀR − I| = " + std::to_string(orth) +
                      ", det = " + std::to_string(R.determinant()) + ")");
  }
  return R;
}

template <typename Fn>
auto guarded(const std::string& path, Fn&& fn) {
  try {
    return fn();
  } catch (const cv::Exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

}  // namespace

void DepthSensorParams::validate() const {
  if (!(depth_scale > 0.0) || !std::isfinite(depth_scale)) {
    throw ConfigError("DepthSensorParams: depth_scale must be positive, got " + std::to_string(depth_scale));
  }
  if (!(min_depth_m >= 0.0) || !(max_depth_m > min_depth_m) || !std::isfinite(max_depth_m)) {
    throw ConfigError("DepthSensorParams: need 0 <= min_depth_m < max_depth_m, got " + std::to_string(min_depth_m) +
                      ", " + std::to_string(max_depth_m));
  }
  if (!(near_depth_m > 0.0) || !std::isfinite(near_depth_m)) {
    throw ConfigError("DepthSensorParams: near_depth_m must be positive, got " + std::to_string(near_depth_m));
  }
}

SensorCalibration loadVinsConfig(const std::string& path) {
  return guarded(path, [&] {
    cv::FileStorage fs = openYaml(path);
    const cv::FileNode root = fs.root();
    SensorCalibration cal;
    cal.source = path;

    const std::string model = root["model_type"].isString() ? static_cast<std::string>(root["model_type"]) : "PINHOLE";
    if (model != "PINHOLE") {
      throw ConfigError(path + ": field 'model_type' is '" + model + "', only PINHOLE is supported");
    }
    const int width = readPositiveInt(root, "image_width", path);
    const int height = readPositiveInt(root, "image_height", path);
    const cv::FileNode proj = root["projection_parameters"];
    if (!proj.isMap()) throw ConfigError(path + ": missing field 'projection_parameters'");
    const std::string pwhere = path + ": projection_parameters";
    RadTanDistortion dist;
    const cv::FileNode dn = root["distortion_parameters"];
    if (dn.isMap()) {
      const std::string dwhere = path + ": distortion_parameters";
      dist.k1 = readReal(dn, "k1", dwhere);
      dist.k2 = readReal(dn, "k2", dwhere);
      dist.p1 = readReal(dn, "p1", dwhere);
      dist.p2 = readReal(dn, "p2", dwhere);
    }
    try {
      cal.camera = PinholeCamera(width, height, readReal(proj, "fx", pwhere), readReal(proj, "fy", pwhere),
                                 readReal(proj, "cx", pwhere), readReal(proj, "cy", pwhere), dist);
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": " + e.what());
    }

    const Eigen::Matrix3d R_b_c =
        checkedRotation(readNumbers(root, "extrinsicRotation", 9, path), path, "extrinsicRotation");
    const std::vector<double> t = readNumbers(root, "extrinsicTranslation", 3, path);
    cal.T_b_c = Transform(R_b_c, Eigen::Vector3d(t[0], t[1], t[2]));

    cal.imu_noise.accel_noise_density = readReal(root, "acc_n", path);
    cal.imu_noise.gyro_noise_density = readReal(root, "gyr_n", path);
    cal.imu_noise.accel_random_walk = readReal(root, "acc_w", path);
    cal.imu_noise.gyro_random_walk = readReal(root, "gyr_w", path);
    try {
      cal.imu_noise.validate();
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": " + e.what());
    }

    cal.depth.depth_scale = readRealOr(root, "depth_scale", cal.depth.depth_scale, path);
    cal.depth.min_depth_m = readRealOr(root, "min_depth_range", cal.depth.min_depth_m, path);
    cal.depth.max_depth_m = readRealOr(root, "max_depth_range", cal.depth.max_depth_m, path);
    cal.depth.near_depth_m = readRealOr(root, "valid_depth_range", cal.depth.near_depth_m, path);
    try {
      cal.depth.validate();
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": " + e.what());
    }
    cal.g_norm = readRealOr(root, "g_norm", cal.g_norm, path);
    if (!(cal.g_norm > 0.0)) throw ConfigError(path + ": field 'g_norm' must be positive");
    cal.td_s = readRealOr(root, "td", cal.td_s, path);
    const double tr = readRealOr(root, "rolling_shutter_tr", 0.0, path);
    const double rolling = readRealOr(root, "rolling_shutter", tr != 0.0 ? 1.0 : 0.0, path);
    if (rolling != 0.0 && rolling != 1.0) {
      throw ConfigError(path + ": field 'rolling_shutter' must be 0 or 1, got " + std::to_string(rolling));
    }
    if (!(tr >= 0.0 && tr < 1.0)) {
      throw ConfigError(path + ": field 'rolling_shutter_tr' must be a readout time in [0, 1) s, got " +
                        std::to_string(tr));
    }
    cal.rolling_shutter_tr_s = rolling != 0.0 ? tr : 0.0;
    cal.depth_td_s = readRealOr(root, "depth_td", 0.0, path);
    if (!(std::abs(cal.depth_td_s) < 1.0)) {
      throw ConfigError(path + ": field 'depth_td' must be below 1 s in magnitude, got " +
                        std::to_string(cal.depth_td_s));
    }
    const cv::FileNode unit = root["imu_accel_unit"];
    if (!unit.empty() && !unit.isNone()) {
      const std::string u = unit.isString() ? static_cast<std::string>(unit) : "";
      if (u == "inverted_g") {
        cal.accel_scale = -readRealOr(root, "imu_accel_g_unit", 9.8, path);
      } else if (u != "m/s^2") {
        throw ConfigError(path + ": field 'imu_accel_unit' must be 'm/s^2' or 'inverted_g', got '" + u + "'");
      }
    }
    return cal;
  });
}

EurocCameraCalibration loadEurocCameraYaml(const std::string& path) {
  return guarded(path, [&] {
    cv::FileStorage fs = openYaml(path);
    const cv::FileNode root = fs.root();
    EurocCameraCalibration out;
    const std::string model = root["camera_model"].isString() ? static_cast<std::string>(root["camera_model"]) : "";
    if (model != "pinhole") throw ConfigError(path + ": field 'camera_model' must be 'pinhole', got '" + model + "'");
    const std::vector<double> res = readNumbers(root, "resolution", 2, path);
    for (double v : res) {
      if (v <= 0.0 || v != std::floor(v) || v > std::numeric_limits<int>::max()) {
        throw ConfigError(path + ": field 'resolution' must hold two positive integers, got " + std::to_string(v));
      }
    }
    const std::vector<double> k = readNumbers(root, "intrinsics", 4, path);
    RadTanDistortion dist;
    const cv::FileNode dm = root["distortion_model"];
    const std::string dmodel = dm.isString() ? static_cast<std::string>(dm) : "none";
    if (dmodel == "radial-tangential" || dmodel == "radtan") {
      const std::vector<double> d = readNumbers(root, "distortion_coefficients", 4, path);
      dist = RadTanDistortion{d[0], d[1], d[2], d[3]};
    } else if (dmodel != "none") {
      throw ConfigError(path + ": field 'distortion_model' is '" + dmodel + "', expected radial-tangential or none");
    }
    try {
      out.camera = PinholeCamera(static_cast<int>(res[0]), static_cast<int>(res[1]), k[0], k[1], k[2], k[3], dist);
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": " + e.what());
    }
    const std::vector<double> T = readNumbers(root, "T_BS", 16, path);
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = T[static_cast<size_t>(i)];
    checkedRotation({T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]}, path, "T_BS");
    out.T_b_c = Transform(M);
    out.rate_hz = readRealOr(root, "rate_hz", 0.0, path);
    return out;
  });
}

EurocImuCalibration loadEurocImuYaml(const std::string& path) {
  return guarded(path, [&] {
    cv::FileStorage fs = openYaml(path);
    const cv::FileNode root = fs.root();
    EurocImuCalibration out;
    out.noise.gyro_noise_density = readReal(root, "gyroscope_noise_density", path);
    out.noise.gyro_random_walk = readReal(root, "gyroscope_random_walk", path);
    out.noise.accel_noise_density = readReal(root, "accelerometer_noise_density", path);
    out.noise.accel_random_walk = readReal(root, "accelerometer_random_walk", path);
    try {
      out.noise.validate();
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": " + e.what());
    }
    const std::vector<double> T = readNumbers(root, "T_BS", 16, path);
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = T[static_cast<size_t>(i)];
    checkedRotation({T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]}, path, "T_BS");
    out.T_b_s = Transform(M);
    out.rate_hz = readRealOr(root, "rate_hz", 0.0, path);
    return out;
  });
}

}  // namespace rgbdvio
