// Pinhole camera with optional radial-tangential (plumb-bob, k1 k2 p1 p2) distortion, as
// calibrated for EuRoC; the rectified Structure Core colour stream has no distortion.
#pragma once

#include <rgbdvio/error.h>

#include <Eigen/Core>

#include <cmath>
#include <string>

namespace rgbdvio {

/// Radial-tangential distortion of normalized coordinates (OpenCV's first four coefficients).
struct RadTanDistortion {
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;

  bool isZero() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0; }
};

class PinholeCamera {
 public:
  PinholeCamera() = default;
  /// Throws ConfigError for a non-positive size or focal length or a non-finite value.
  PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                const RadTanDistortion& distortion = {})
      : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), dist_(distortion) {
    validate();
  }

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  /// The mean focal length, the f that converts pixel noise into normalized-plane noise.
  double focalLength() const { return 0.5 * (fx_ + fy_); }
  const RadTanDistortion& distortion() const { return dist_; }
  bool hasDistortion() const { return !dist_.isZero(); }

  void validate() const {
    const auto bad = [](double v) { return !std::isfinite(v); };
    if (width_ <= 0 || height_ <= 0) {
      throw ConfigError("PinholeCamera: image size must be positive, got " + std::to_string(width_) + "x" +
                        std::to_string(height_));
    }
    if (bad(fx_) || bad(fy_) || fx_ <= 0.0 || fy_ <= 0.0) {
      throw ConfigError("PinholeCamera: focal lengths fx, fy must be finite and positive, got " + std::to_string(fx_) +
                        ", " + std::to_string(fy_));
    }
    if (bad(cx_) || bad(cy_) || bad(dist_.k1) || bad(dist_.k2) || bad(dist_.p1) || bad(dist_.p2)) {
      throw ConfigError("PinholeCamera: principal point and distortion must be finite");
    }
  }

  /// Distorts undistorted normalized coordinates; J (optional) is d(distorted)/d(xy).
  Eigen::Vector2d distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* J = nullptr) const {
    const double x = xy.x();
    const double y = xy.y();
    const double x2 = x * x;
    const double y2 = y * y;
    const double xy2 = x * y;
    const double r2 = x2 + y2;
    const double radial = 1.0 + dist_.k1 * r2 + dist_.k2 * r2 * r2;
    const Eigen::Vector2d out(x * radial + 2.0 * dist_.p1 * xy2 + dist_.p2 * (r2 + 2.0 * x2),
                              y * radial + dist_.p1 * (r2 + 2.0 * y2) + 2.0 * dist_.p2 * xy2);
    if (J != nullptr) {
      const double dradial_dr2 = dist_.k1 + 2.0 * dist_.k2 * r2;
      (*J)(0, 0) = radial + 2.0 * x2 * dradial_dr2 + 2.0 * dist_.p1 * y + 6.0 * dist_.p2 * x;
      (*J)(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * dist_.p1 * x + 2.0 * dist_.p2 * y;
      (*J)(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * dist_.p1 * x + 2.0 * dist_.p2 * y;
      (*J)(1, 1) = radial + 2.0 * y2 * dradial_dr2 + 6.0 * dist_.p1 * y + 2.0 * dist_.p2 * x;
    }
    return out;
  }

  /// Inverts distort() by Gauss-Newton (quadratic convergence, unlike the fixed-point
  /// iteration, which stalls on strong barrel distortion such as EuRoC's k1 = −0.28).
  /// `converged` (optional) reports whether the residual fell below 1e-12.
  Eigen::Vector2d undistort(const Eigen::Vector2d& xy_d, bool* converged = nullptr) const {
    if (!hasDistortion()) {
      if (converged != nullptr) *converged = true;
      return xy_d;
    }
    Eigen::Vector2d xy = xy_d;
    bool ok = false;
    for (int it = 0; it < 30; ++it) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d r = distort(xy, &J) - xy_d;
      if (r.squaredNorm() < 1e-24) {
        ok = true;
        break;
      }
      // 2×2 solve in closed form; the Jacobian of radial-tangential distortion is well
      // conditioned inside the image.
      const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
      xy -= Eigen::Vector2d(J(1, 1) * r.x() - J(0, 1) * r.y(), -J(1, 0) * r.x() + J(0, 0) * r.y()) / det;
    }
    if (converged != nullptr) *converged = ok;
    return xy;
  }

  /// Undistorted normalized coordinates → pixel.
  Eigen::Vector2d normalizedToPixel(const Eigen::Vector2d& xy, Eigen::Matrix2d* J = nullptr) const {
    Eigen::Matrix2d Jd;
    const Eigen::Vector2d d = hasDistortion() ? distort(xy, J != nullptr ? &Jd : nullptr) : xy;
    if (J != nullptr) {
      const Eigen::Matrix2d K = Eigen::Vector2d(fx_, fy_).asDiagonal();
      *J = hasDistortion() ? Eigen::Matrix2d(K * Jd) : K;
    }
    return {fx_ * d.x() + cx_, fy_ * d.y() + cy_};
  }

  /// Pixel → undistorted normalized coordinates (x/z, y/z).
  Eigen::Vector2d pixelToNormalized(const Eigen::Vector2d& uv, bool* converged = nullptr) const {
    return undistort(Eigen::Vector2d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_), converged);
  }

  /// Projects a point in the camera frame (z > 0) to a pixel; J (optional) is d(uv)/d(p_c).
  Eigen::Vector2d project(const Eigen::Vector3d& p_c, Eigen::Matrix<double, 2, 3>* J = nullptr) const {
    const double inv_z = 1.0 / p_c.z();
    const Eigen::Vector2d xy(p_c.x() * inv_z, p_c.y() * inv_z);
    if (J == nullptr) return normalizedToPixel(xy);
    Eigen::Matrix2d J_uv_xy;
    const Eigen::Vector2d uv = normalizedToPixel(xy, &J_uv_xy);
    Eigen::Matrix<double, 2, 3> J_xy_p;
    J_xy_p << inv_z, 0.0, -xy.x() * inv_z,  //
        0.0, inv_z, -xy.y() * inv_z;
    *J = J_uv_xy * J_xy_p;
    return uv;
  }

  /// Pixel → the ray (x, y, 1) through it, undistorted.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const {
    const Eigen::Vector2d xy = pixelToNormalized(uv);
    return {xy.x(), xy.y(), 1.0};
  }

  /// Pixel and depth (z, metres) → the point in the camera frame.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv, double depth_m) const { return depth_m * unproject(uv); }

  bool isInImage(const Eigen::Vector2d& uv, double border_px = 0.0) const {
    return uv.x() >= border_px && uv.y() >= border_px && uv.x() <= width_ - 1 - border_px &&
           uv.y() <= height_ - 1 - border_px;
  }

 private:
  int width_ = 1;
  int height_ = 1;
  double fx_ = 1.0;
  double fy_ = 1.0;
  double cx_ = 0.0;
  double cy_ = 0.0;
  RadTanDistortion dist_;
};

}  // namespace rgbdvio
