// A keyframe of the sliding window: its state as the optimizer's parameter blocks, the IMU
// since the previous keyframe, and what map reuse and re-initialization keep with it.
#pragma once

#include <rgbdvio/estimator/keyframe_map.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/preintegration.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace rgbdvio {

/// Keyframes further apart than this get no IMU factor (only across a long outage: keyframes
/// otherwise come at least every keyframes.max_interval_s): the preintegration's first-order
/// bias correction and its covariance do not hold over so long an interval.
constexpr double kMaxImuFactorInterval_s = 10.0;

/// Its parameter blocks stay at a fixed address for the keyframe's whole life (a
/// marginalization prior refers to them by address), so keyframes are held by pointer.
struct Keyframe {
  uint64_t id = 0;
  int64_t t_ns = 0;  ///< state time, IMU clock
  /// t_d that placed the state: t_ns = camera stamp + td_reference_s (the estimate of the time).
  double td_reference_s = 0.0;
  double pose[kPoseSize] = {0, 0, 0, 0, 0, 0, 1};
  double speed_bias[kSpeedBiasSize] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  /// IMU from the previous keyframe to this one (null for the first of the window).
  std::shared_ptr<Preintegration> preint;
  int num_with_depth = 0;
  /// While re-initializing after a loss: the last output state dead-reckoned with the IMU to
  /// this keyframe's time, output frame. Ties the new session to the old one at the same time.
  std::optional<NavState> dead_reckoned;
  /// Map reuse: this keyframe's features with their descriptors (stored in the map when the
  /// keyframe leaves the window), and the stored landmarks it was matched to.
  std::vector<MapQueryFeature> described;
  struct MapObservation {
    Eigen::Vector3d p_w;  ///< session frame
    Eigen::Vector2d xy;   ///< normalized
  };
  std::vector<MapObservation> map_observations;

  NavState state() const { return unpackState(pose, speed_bias, t_ns); }
  void setState(const NavState& s) { packState(s, pose, speed_bias); }
  Transform T_w_b() const {
    return Transform(Eigen::Quaterniond(poseRotation(pose)), Eigen::Vector3d(posePosition(pose)));
  }
  Transform T_w_c(const Transform& T_b_c) const { return T_w_b() * T_b_c; }
  /// This keyframe's IMU factor to the previous keyframe is used (kMaxImuFactorInterval_s).
  bool hasImuFactor() const { return preint && preint->deltaTime() <= kMaxImuFactorInterval_s; }
};

}  // namespace rgbdvio
