// Failure detection: the checks after each keyframe's solve that say a window has left the
// truth (a runaway bias, speed or calibration, a jump, a window that rejects its own tracks)
// and must be reset, with the reason. The IMU residuals' χ² per degree of freedom as a
// diagnostic. Needs Ceres (it evaluates the IMU factors).
#pragma once

#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/outlier_rejection.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/factors/imu_factor.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

namespace rgbdvio {

class HealthMonitor {
 public:
  explicit HealthMonitor(const EstimatorOptions& options) : o_(options) {}

  /// A new session started at state time `t_ns` (an initialization).
  void startSession(int64_t t_ns) { session_start_t_ns_ = t_ns; }
  int64_t sessionStart() const { return session_start_t_ns_; }

  /// The solution keeps at least min_tracked_landmarks landmarks seen from two keyframes or
  /// more, and no fewer than it rejects.
  bool agreesWithTracks(const KeptReprojections& kept) const {
    return kept.multi_view_inliers >= o_.min_tracked_landmarks && kept.multi_view_inliers >= kept.rejected;
  }

  /// Records the outlier test of the keyframe at `t_ns`; true once the window has rejected
  /// its tracks for more than max_imu_only_s of this session. A window that rejects the
  /// tracks it is given rests on the IMU alone, whatever the front end tracks: after
  /// max_imu_only_s of that the state has left the images (a wrong gravity, a runaway bias)
  /// and only a new initialization brings it back.
  bool rejectedTracksTooLong(const KeptReprojections& kept, int64_t t_ns) {
    if (agreesWithTracks(kept)) {
      last_agreement_t_ns_ = t_ns;
      return false;
    }
    return 1e-9 * static_cast<double>(t_ns - std::max(last_agreement_t_ns_, session_start_t_ns_)) > o_.max_imu_only_s;
  }

  /// What is wrong with the window's newest state and the online calibration; empty if
  /// nothing. `T_b_c`: the extrinsic in force, `T_b_c_calibration` the one given.
  std::string detectFailure(const SlidingWindow& window, const Transform& T_b_c, const Transform& T_b_c_calibration,
                            double depth_scale, double td_s) const {
    const NavState s = window.back().state();
    std::ostringstream os;
    if (s.accel_bias.norm() > o_.max_accel_bias) os << "accelerometer bias " << s.accel_bias.norm() << " m/s²";
    if (s.gyro_bias.norm() > o_.max_gyro_bias) os << "gyroscope bias " << s.gyro_bias.norm() << " rad/s";
    if (s.v_w_b.norm() > o_.max_speed) os << "speed " << s.v_w_b.norm() << " m/s";
    if (window.size() >= 2) {
      const NavState p = window[window.size() - 2].state();
      const double jump = (s.p_w_b - p.p_w_b).norm();
      const double turn = rotationAngle(s.q_w_b, p.q_w_b) * 180.0 / M_PI;
      if (jump > o_.max_keyframe_jump_m) os << "position jump " << jump << " m";
      if (turn > o_.max_keyframe_jump_deg) os << "rotation jump " << turn << " deg";
    }
    if (!s.p_w_b.allFinite() || !s.q_w_b.coeffs().allFinite()) os << "non-finite state";
    if (o_.extrinsicEstimated()) {
      const double moved_m = (T_b_c.translation() - T_b_c_calibration.translation()).norm();
      const double turned_deg = rotationAngle(T_b_c.rotation(), T_b_c_calibration.rotation()) * 180.0 / M_PI;
      if (moved_m > kRunawaySigmas * o_.extrinsic_sigma_m || turned_deg > kRunawaySigmas * o_.extrinsic_sigma_deg) {
        os << "extrinsic estimate " << 1e3 * moved_m << " mm and " << turned_deg << " deg from the calibration";
      }
    }
    if (o_.estimate_td && o_.td_sigma_s > 0.0 && std::abs(td_s - o_.td_s) > kRunawaySigmas * o_.td_sigma_s) {
      os << "time offset estimate " << 1e3 * td_s << " ms";
    }
    if (o_.depthScaleEstimated() && std::abs(depth_scale - 1.0) > kRunawaySigmas * o_.depth_scale_sigma) {
      os << "depth scale estimate " << depth_scale;
    }
    return os.str();
  }

  /// The window's IMU residuals, whitened, squared and averaged per degree of freedom.
  static double imuChi2PerDof(const SlidingWindow& window, const Eigen::Vector3d& g) {
    double chi2 = 0.0;
    int factors = 0;
    for (size_t k = 1; k < window.size(); ++k) {
      const Keyframe& a = window[k - 1];
      const Keyframe& b = window[k];
      if (!b.hasImuFactor()) continue;
      const ImuFactor factor(b.preint, g);
      const double* blocks[4] = {a.pose, a.speed_bias, b.pose, b.speed_bias};
      Eigen::Matrix<double, 15, 1> r;
      if (!factor.Evaluate(blocks, r.data(), nullptr)) continue;
      chi2 += r.squaredNorm();
      ++factors;
    }
    return factors > 0 ? chi2 / (15.0 * factors) : 0.0;
  }

 private:
  /// An online calibration this many σ of its prior from the given one has run away.
  static constexpr double kRunawaySigmas = 5.0;

  const EstimatorOptions& o_;
  int64_t session_start_t_ns_ = 0;
  int64_t last_agreement_t_ns_ = -1;
};

}  // namespace rgbdvio
