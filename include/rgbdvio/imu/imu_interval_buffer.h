// The IMU between keyframes: samples wait here until a frame's state time, are preintegrated
// from the last keyframe on, and each frame gets a copy of that preintegration ending exactly
// at its time. Gaps are measured and reported, never integrated silently. Header-only.
#pragma once

#include <rgbdvio/imu/imu_noise.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/imu/propagation.h>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

namespace rgbdvio {

struct ImuIntervalOptions {
  ImuNoise noise;
  double max_gap_s = 5.0;      ///< longer without a sample: the interval is broken
  double gap_step_s = 0.03;    ///< a step longer than this is a gap (PreintegrationOptions)
  double gap_accel_std = 2.0;  ///< the unknown mean acceleration over a gap, m/s²
  double gap_gyro_std = 1.0;   ///< the unknown mean turn rate over a gap, rad/s
};

/// What integrateUpTo found: the frame's preintegration, or why there is none.
struct ImuInterval {
  std::shared_ptr<Preintegration> preint;  ///< last keyframe → the frame; null on a problem
  std::string problem;                     ///< why preint is null
  double gap_s = 0.0;  ///< seconds since the last real sample when that is a gap, else 0

  explicit operator bool() const { return preint != nullptr; }
};

class ImuIntervalBuffer {
 public:
  explicit ImuIntervalBuffer(const ImuIntervalOptions& options) : options_(options) {}

  /// A sample accepted by the caller's checks, after the last frame's state time.
  void push(const ImuSample& s) { pending_.push_back(s); }

  /// The last sample integrated into an interval; none before the first frame.
  const std::optional<ImuSample>& lastIntegratedSample() const { return last_integrated_; }

  /// Adds the pending samples up to `t_state` to the keyframe interval (real samples only)
  /// and returns a copy that ends exactly at t_state, with a held copy of the last sample
  /// there (the next sample has not arrived yet). A new interval starts from the sample
  /// interpolated at the keyframe time (closeInterval), linearized at `bias_source`'s biases.
  /// `continuous_only`: any gap is a problem (before initialization nothing but the IMU places
  /// the frames, so every interval must be measured).
  ImuInterval integrateUpTo(int64_t t_state, const NavState& bias_source, bool continuous_only) {
    ImuInterval out;
    if (!interval_) startInterval(bias_source);
    while (!pending_.empty() && pending_.front().t_ns <= t_state) {
      const ImuSample s = pending_.front();
      pending_.pop_front();
      if (!interval_->empty() && s.t_ns <= interval_->endTimeNs()) continue;  // the boundary sample
      const ImuSampleStatus st = interval_->add(s);
      if (st == ImuSampleStatus::gap_too_large) {
        out.problem = describeImuProblem(st, s, &interval_->samples().back());
        return out;
      }
      last_integrated_ = s;
    }
    if (interval_->empty() || !last_integrated_) {
      out.problem = "no IMU sample before the frame at t_ns=" + std::to_string(t_state);
      return out;
    }
    // The gap is measured from the last real sample: the interval may start at a keyframe
    // inside a gap (a held sample), and keyframes every few frames would otherwise hide any gap.
    const double since_real_s = 1e-9 * static_cast<double>(t_state - last_integrated_->t_ns);
    if (since_real_s > options_.max_gap_s) {
      out.problem = "no IMU sample for " + std::to_string(since_real_s) + " s before the frame at t_ns=" +
                    std::to_string(t_state) + " (imu_max_gap_s " + std::to_string(options_.max_gap_s) + ")";
      return out;
    }
    if (continuous_only && (since_real_s > options_.gap_step_s || interval_->gapTime() > 0.0)) {
      out.problem = "IMU gap before initialization (no sample for " +
                    std::to_string(std::max(since_real_s, interval_->gapTime())) + " s before the frame at t_ns=" +
                    std::to_string(t_state) + ")";
      return out;
    }
    out.gap_s = since_real_s > options_.gap_step_s ? since_real_s : 0.0;
    out.preint = std::make_shared<Preintegration>(*interval_);
    if (out.preint->endTimeNs() < t_state) {
      // The next sample has not arrived: hold the last one up to the frame. Inside an IMU gap
      // this step is longer than gap_step_s and carries the gap's covariance.
      (void)out.preint->add(heldSample(out.preint->samples().back(), t_state));
    }
    return out;
  }

  /// Starts the next keyframe interval at the keyframe time `t_state`.
  void closeInterval(int64_t t_state) {
    interval_.reset();
    boundary_sample_ = last_integrated_;
    boundary_t_ns_ = t_state;
  }

  /// Forgets the open interval and its boundary (a reset): the next interval starts at the
  /// next frame. Pending samples stay.
  void restart() {
    interval_.reset();
    boundary_sample_.reset();
  }

 private:
  void startInterval(const NavState& bias_source) {
    PreintegrationOptions po;
    po.max_gap_s = options_.max_gap_s;
    po.gap_step_s = options_.gap_step_s;
    po.gap_accel_std = options_.gap_accel_std;
    po.gap_gyro_std = options_.gap_gyro_std;
    interval_ = std::make_shared<Preintegration>(bias_source.accel_bias, bias_source.gyro_bias, options_.noise, po);
    if (!boundary_sample_) return;
    ImuSample start = *boundary_sample_;
    start.t_ns = boundary_t_ns_;
    if (!pending_.empty() && pending_.front().t_ns > boundary_t_ns_ && pending_.front().t_ns > boundary_sample_->t_ns) {
      const ImuSample& a = *boundary_sample_;
      const ImuSample& b = pending_.front();
      const double s = static_cast<double>(boundary_t_ns_ - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
      start.gyro = (1.0 - s) * a.gyro + s * b.gyro;
      start.accel = (1.0 - s) * a.accel + s * b.accel;
    }
    (void)interval_->add(start);
  }

  ImuIntervalOptions options_;
  std::deque<ImuSample> pending_;             ///< accepted samples after the last frame's time
  std::optional<ImuSample> last_integrated_;  ///< last real sample integrated
  std::optional<ImuSample> boundary_sample_;  ///< last real sample at the last keyframe
  int64_t boundary_t_ns_ = 0;                 ///< state time of the last keyframe
  std::shared_ptr<Preintegration> interval_;  ///< last keyframe → last frame (real samples)
};

}  // namespace rgbdvio
