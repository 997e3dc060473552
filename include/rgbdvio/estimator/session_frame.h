// The output frame across resets. Each initialization starts a session with its own world
// frame; the output stays in the first session's frame: the last output state before a loss
// is dead-reckoned with the IMU while re-initializing, and the new session is tied to it by
// position and heading (what the IMU cannot observe). Header-only.
#pragma once

#include <rgbdvio/estimator/keyframe.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/imu_sample.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/propagation.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rgbdvio {

/// The heading change about the vertical that turns attitude `from` into `to`, well defined
/// for every attitude (see closestYawAngle).
inline double headingChange(const Eigen::Quaterniond& to, const Eigen::Quaterniond& from) {
  return closestYawAngle((to * from.conjugate()).toRotationMatrix());
}

class SessionFrame {
 public:
  /// A state of the current session in the output frame.
  NavState toOutput(const NavState& session_state) const {
    NavState out = session_state;
    out.p_w_b = world_from_session_ * session_state.p_w_b;
    out.q_w_b = world_from_session_.rotation() * session_state.q_w_b;
    out.v_w_b = world_from_session_.rotation() * session_state.v_w_b;
    return out;
  }
  const Transform& worldFromSession() const { return world_from_session_; }

  /// The session is lost with `last` (session frame) its last state: dead reckoning starts
  /// from it in the output frame.
  void lose(const NavState& last) {
    anchor_ = toOutput(last);
    dead_reckoned_ = anchor_;
    has_anchor_ = true;
  }
  /// Re-initializing after a loss: the next tie is to the dead-reckoned state.
  bool reinitializing() const { return has_anchor_; }
  /// The last output state before the loss.
  const NavState& lastOutput() const { return anchor_; }
  const NavState& deadReckoned() const { return dead_reckoned_; }

  /// One IMU step of the dead reckoning, from `prev` to `s`; none across a gap longer than
  /// `max_step_s`.
  void propagate(const ImuSample& prev, const ImuSample& s, const Eigen::Vector3d& g, double max_step_s) {
    if (!has_anchor_) return;
    const double dt = midpointStepSeconds(prev, s, dead_reckoned_);
    if (dt > 0.0 && dt <= max_step_s) propagateMidpoint(prev, s, g, &dead_reckoned_);
  }

  /// After a re-initialization: the new session's oldest keyframe `first` takes the position
  /// and heading dead-reckoned to its time from the last output, so the output continues in
  /// one frame.
  void tie(const Keyframe& first) {
    if (!has_anchor_) return;
    const NavState anchor = first.dead_reckoned.value_or(anchor_);
    const NavState s = first.state();
    const double psi = headingChange(anchor.q_w_b, s.q_w_b);
    const Eigen::Quaterniond R(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
    world_from_session_ = Transform(R, anchor.p_w_b - R * s.p_w_b);
    has_anchor_ = false;
  }

 private:
  Transform world_from_session_;
  bool has_anchor_ = false;
  NavState anchor_;         ///< last output state before the loss (output frame)
  NavState dead_reckoned_;  ///< anchor_ propagated with the IMU since the loss
};

}  // namespace rgbdvio
