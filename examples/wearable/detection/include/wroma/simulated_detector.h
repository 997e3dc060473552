// A detector for simulated sequences and the closed-loop trial: projects a configured target
// object (an axis-aligned 3D box in the world frame) into the image through the ground-truth
// camera pose, then misses it, jitters its box and adds false positives like a real network
// would (seeded, so runs repeat). No image is looked at.
#pragma once

#include <wroma/detector.h>

#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/io/trajectory_io.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace wroma {

struct SimulatedTarget {
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();               ///< centre, world frame
  Eigen::Vector3d size_m = Eigen::Vector3d(0.16, 0.16, 0.07);  ///< extent along x, y, z of W (a bowl)
  int class_id = 45;
  std::string label = "bowl";
};

struct SimulatedDetectorOptions {
  SimulatedTarget target;
  /// Detection probability: hit_probability up to reliable_range_m, falling linearly to
  /// far_hit_probability at max_range_m, zero beyond (small objects vanish with distance).
  double hit_probability = 0.9;
  double far_hit_probability = 0.3;
  double reliable_range_m = 3.0;
  double max_range_m = 8.0;
  double min_range_m = 0.05;  ///< closer than this (camera almost touching it) nothing is seen
  /// Fraction of the projected box that must lie inside the image.
  double min_visible_fraction = 0.5;
  /// Box noise: standard deviation of the centre and of the size, pixels, plus a fraction of
  /// the box size.
  double box_noise_px = 2.0;
  double box_noise_fraction = 0.05;
  float score_mean = 0.8f;
  /// False positives per frame (Poisson-free: at most one per frame), half of them labelled as
  /// the target class.
  double false_positive_rate = 0.02;
  uint64_t seed = 1;
  void validate() const;  ///< throws rgbdvio::ConfigError naming the field
};

class SimulatedDetector : public Detector {
 public:
  /// Body pose T_w_b at a time (nullopt outside the known trajectory).
  using PoseLookup = std::function<std::optional<rgbdvio::Transform>(int64_t t_ns)>;

  SimulatedDetector(const rgbdvio::PinholeCamera& camera, const rgbdvio::Transform& T_b_c,
                    const SimulatedDetectorOptions& options, PoseLookup pose_lookup = {});
  /// Interpolates a ground-truth trajectory (sorted by time).
  static PoseLookup fromTrajectory(rgbdvio::Trajectory ground_truth);

  /// Looks the pose up at `t_ns`; the image is not used.
  std::vector<Detection> detect(const cv::Mat& bgr, int64_t t_ns) override;
  std::string name() const override { return "simulated"; }

  /// The detector model for a known camera pose T_w_c.
  std::vector<Detection> detectFrom(const rgbdvio::Transform& T_w_c);
  /// The exact projected box of the target (clipped to the image) and its visible fraction;
  /// nullopt when behind the camera or outside the view.
  std::optional<cv::Rect2f> projectTarget(const rgbdvio::Transform& T_w_c, double* visible_fraction = nullptr) const;
  /// The probability of a hit at `range_m` (before the visibility test).
  double hitProbability(double range_m) const;

 private:
  rgbdvio::PinholeCamera camera_;
  rgbdvio::Transform T_b_c_;
  SimulatedDetectorOptions options_;
  PoseLookup pose_lookup_;
  std::mt19937_64 rng_;
};

}  // namespace wroma
