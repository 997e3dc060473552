// Known-geometry RGB-D views for the front-end tests and benchmark: textured planes rendered
// with cv::warpPerspective (exact homographies), their depth images and ray-cast ground truth.
#pragma once

#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/rgbd_frame.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rgbdvio::test {

/// A seeded, corner-rich grey texture: uniform noise at three scales (fine, blurred by σ = 1.2
/// texels so that bilinear resampling does not alias; 8× and 32× coarser for large blobs).
inline cv::Mat makeNoiseTexture(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat sum = cv::Mat::zeros(height, width, CV_32F);
  for (const int scale : {1, 8, 32}) {
    cv::Mat small(std::max(2, height / scale), std::max(2, width / scale), CV_32F);
    rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::Mat up;
    if (scale == 1) {
      cv::GaussianBlur(small, up, cv::Size(0, 0), 1.2);
    } else {
      cv::resize(small, up, sum.size(), 0, 0, cv::INTER_CUBIC);
    }
    sum += up;
  }
  cv::Mat out;
  cv::normalize(sum, sum, 10.0, 245.0, cv::NORM_MINMAX);
  sum.convertTo(out, CV_8U);
  return out;
}

/// A real photograph from /usr/local/share/rgbdvio/textures/*.png when one is installed (more
/// natural corners), else the seeded noise texture; always width × height grey.
inline cv::Mat makeTexture(int width, int height, uint64_t seed) {
  const std::filesystem::path dir("/usr/local/share/rgbdvio/textures");
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) {
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
      if (e.path().extension() == ".png") files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    if (!files.empty()) {
      const cv::Mat photo = cv::imread(files[seed % files.size()], cv::IMREAD_GRAYSCALE);
      if (!photo.empty()) {
        cv::Mat out;
        cv::resize(photo, out, cv::Size(width, height), 0, 0, cv::INTER_AREA);
        return out;
      }
    }
  }
  return makeNoiseTexture(width, height, seed);
}

/// A rectangular textured card: texel (s, t) sits at origin_w + s·m·axis_u_w + t·m·axis_v_w.
struct TexturedPlane {
  cv::Mat texture;  ///< CV_8UC1
  Eigen::Vector3d origin_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u_w = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_v_w = Eigen::Vector3d::UnitY();
  double metres_per_texel = 0.005;

  /// A card facing the camera of the world frame, centred at `centre_w`.
  static TexturedPlane frontoParallel(const cv::Mat& texture, const Eigen::Vector3d& centre_w, double m) {
    TexturedPlane p;
    p.texture = texture;
    p.metres_per_texel = m;
    p.origin_w = centre_w - 0.5 * m * Eigen::Vector3d(texture.cols - 1, texture.rows - 1, 0.0);
    return p;
  }
  Eigen::Vector3d normal_w() const { return axis_u_w.cross(axis_v_w).normalized(); }
};

/// Planes painted in list order (list them far to near); an undistorted pinhole camera.
struct PlaneScene {
  PinholeCamera camera{640, 480, 500.0, 500.0, 319.5, 239.5};
  std::vector<TexturedPlane> planes;

  Eigen::Matrix3d K() const {
    Eigen::Matrix3d K;
    K << camera.fx(), 0.0, camera.cx(), 0.0, camera.fy(), camera.cy(), 0.0, 0.0, 1.0;
    return K;
  }

  /// Homography texel (s, t, 1) → pixel for the camera at T_w_c.
  cv::Mat homography(const TexturedPlane& p, const Transform& T_w_c) const {
    const Transform T_c_w = T_w_c.inverse();
    const Eigen::Matrix3d R_c_w = T_c_w.rotationMatrix();
    Eigen::Matrix3d M;
    M.col(0) = R_c_w * (p.metres_per_texel * p.axis_u_w);
    M.col(1) = R_c_w * (p.metres_per_texel * p.axis_v_w);
    M.col(2) = T_c_w * p.origin_w;
    const Eigen::Matrix3d H = K() * M;
    cv::Mat h(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) h.at<double>(r, c) = H(r, c);
    return h;
  }

  /// Ray cast through pixel uv: the last plane (in paint order) the ray meets inside its card.
  /// Returns false on a miss; X_w and depth_m (z in the camera) on a hit.
  bool raycast(const Transform& T_w_c, const Eigen::Vector2d& uv, Eigen::Vector3d* X_w, double* depth_m) const {
    const Eigen::Vector3d ray_c((uv.x() - camera.cx()) / camera.fx(), (uv.y() - camera.cy()) / camera.fy(), 1.0);
    const Eigen::Vector3d d_w = T_w_c.rotation() * ray_c;
    const Eigen::Vector3d& c_w = T_w_c.translation();
    bool hit = false;
    for (const TexturedPlane& p : planes) {
      const Eigen::Vector3d n = p.normal_w();
      const double denom = n.dot(d_w);
      if (std::abs(denom) < 1e-12) continue;
      const double lambda = n.dot(p.origin_w - c_w) / denom;  // z in the camera, since ray_c.z = 1
      if (lambda <= 0.0) continue;
      const Eigen::Vector3d X = c_w + lambda * d_w;
      const double s = (X - p.origin_w).dot(p.axis_u_w) / p.metres_per_texel;
      const double t = (X - p.origin_w).dot(p.axis_v_w) / p.metres_per_texel;
      if (s < 0.0 || t < 0.0 || s > p.texture.cols - 1 || t > p.texture.rows - 1) continue;
      hit = true;
      if (X_w != nullptr) *X_w = X;
      if (depth_m != nullptr) *depth_m = lambda;
    }
    return hit;
  }

  /// Grey image and depth (0 where no plane); depth_noise_m > 0 adds seeded Gaussian noise.
  RgbdFrame render(const Transform& T_w_c, int64_t t_ns, double depth_noise_m = 0.0, uint64_t seed = 1,
                   bool with_depth = true) const {
    RgbdFrame f;
    f.t_ns = t_ns;
    const cv::Size size(camera.width(), camera.height());
    f.image = cv::Mat::zeros(size, CV_8UC1);
    for (const TexturedPlane& p : planes) {
      cv::warpPerspective(p.texture, f.image, homography(p, T_w_c), size, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    }
    if (!with_depth) return f;
    f.depth = cv::Mat::zeros(size, CV_32F);
    for (int v = 0; v < size.height; ++v) {
      float* row = f.depth.ptr<float>(v);
      for (int u = 0; u < size.width; ++u) {
        double z = 0.0;
        if (raycast(T_w_c, Eigen::Vector2d(u, v), nullptr, &z)) row[u] = static_cast<float>(z);
      }
    }
    if (depth_noise_m > 0.0) {
      cv::RNG rng(seed);
      cv::Mat noise(size, CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, depth_noise_m);
      const cv::Mat valid = f.depth > 0.0f;
      cv::add(f.depth, noise, f.depth, valid);
    }
    return f;
  }
};

/// Background card at 4 m and a nearer card at 1.5 m on its left: a non-planar scene, so the
/// fundamental matrix is well defined under translation.
inline PlaneScene twoPlaneScene(uint64_t seed = 7) {
  PlaneScene s;
  s.planes.push_back(TexturedPlane::frontoParallel(makeTexture(1600, 1200, seed), {0.0, 0.0, 4.0}, 0.0045));
  s.planes.push_back(TexturedPlane::frontoParallel(makeTexture(300, 300, seed + 1), {-0.35, 0.05, 1.5}, 0.002));
  return s;
}

/// The cam0 stream of a EuRoC (ASL) folder: calibration, timestamps and image paths in order.
struct EurocCam0 {
  EurocCameraCalibration calibration;
  std::vector<int64_t> t_ns;
  std::vector<std::string> image_paths;
};

/// Reads `<root>/cam0/sensor.yaml` and `<root>/cam0/data.csv` (`t_ns,filename`, '#' header).
inline EurocCam0 readEurocCam0(const std::string& root) {
  EurocCam0 out;
  out.calibration = loadEurocCameraYaml(root + "/cam0/sensor.yaml");
  std::ifstream in(root + "/cam0/data.csv");
  if (!in) throw std::runtime_error("cannot read " + root + "/cam0/data.csv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t comma = line.find(',');
    if (comma == std::string::npos) continue;
    std::string name = line.substr(comma + 1);
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    out.t_ns.push_back(std::stoll(line.substr(0, comma)));
    out.image_paths.push_back(root + "/cam0/data/" + name);
  }
  return out;
}

}  // namespace rgbdvio::test
