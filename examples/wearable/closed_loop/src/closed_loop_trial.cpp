#include <wroma/byte_transport.h>
#include <wroma/closed_loop_trial.h>
#include <wroma/haptic_link.h>
#include <wroma/haptic_protocol.h>
#include <wroma/nanodet_detector.h>
#include <wroma/speech.h>

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/imu_csv.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/imu_synthesizer.h>
#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/se3_spline.h>
#include <rgbdvio/sim/sequence_writer.h>
#include <rgbdvio/sim/sim_config.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <optional>
#include <ostream>
#include <random>
#include <sstream>

namespace wroma {

namespace {

constexpr double kDeg = M_PI / 180.0;

/// CPU time of the calling thread in milliseconds: the cost figures do not depend on the
/// machine's load, nor on other trials running in other threads (wroma_trial --jobs). Work that
/// OpenCV spreads over its own threads is not counted: wroma_trial runs OpenCV on one thread.
double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double msSince(double t0) {
  return cpuMs() - t0;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw rgbdvio::ConfigError(what);
}

double wrapAngle(double a) {
  return std::atan2(std::sin(a), std::cos(a));
}

/// How long the device takes to say a sentence (words at its speech rate).
double speakingSeconds(const std::string& text) {
  std::istringstream is(text);
  int words = 0;
  for (std::string w; is >> w;) ++words;
  return words * 60.0 / EspeakOptions().rate_wpm;
}

std::string hex(const HapticFrameBytes& b) {
  std::ostringstream os;
  for (size_t i = 0; i < b.size(); ++i) {
    os << (i ? " " : "") << std::hex << std::setw(2) << std::setfill('0') << static_cast<int>(b[i]);
  }
  return os.str();
}

/// Yaw and pitch of the direction from `from` to `to`.
void lookAt(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double* yaw, double* pitch) {
  const Eigen::Vector3d d = to - from;
  *yaw = std::atan2(d.y(), d.x());
  *pitch = std::atan2(d.z(), d.head<2>().norm());
}

/// The scripted part before the search (paper VI.B): standing in front of the bowl moving the
/// device slowly, then escorted to the start point and turned away from the bowl.
class Prelude {
 public:
  Prelude(const ClosedLoopOptions& o, const Eigen::Vector3d& bowl, const Eigen::Vector3d& show_p,
          const Eigen::Vector3d& start_p, double start_yaw)
      : o_(o), bowl_(bowl), show_p_(show_p), start_p_(start_p), start_yaw_(start_yaw) {
    const Eigen::Vector2d a = show_p.head<2>(), b = start_p.head<2>();
    const double L = (b - a).norm();
    const Eigen::Vector2d n = Eigen::Vector2d(-(b - a).y(), (b - a).x()).normalized();
    // A detour through one waypoint makes the path escort_path_factor times the straight line.
    const double h = 0.5 * L * std::sqrt(std::max(0.0, o.escort_path_factor * o.escort_path_factor - 1.0));
    way_ = 0.5 * (a + b) + h * n;
    leg1_ = (way_ - a).norm();
    leg2_ = (b - way_).norm();
  }
  /// Escort duration (walking with a smooth start and stop, then turning on the spot).
  double escortDuration() const { return (leg1_ + leg2_) / o_.escort_speed_m_s + 1.0 + turnDuration(); }
  double turnDuration() const { return 0.5 + std::abs(turnAngle()) / (60.0 * kDeg); }

  /// The hand at time t since the escort began (t < 0: still showing the bowl).
  HandState at(double t_show, double t_escort) const {
    HandState h;
    if (t_escort < 0.0) {
      // Moving the device slowly: ±8° of yaw, ±4° of pitch and ±4 cm sideways at 0.3–0.5 Hz.
      double yaw, pitch;
      lookAt(show_p_, bowl_, &yaw, &pitch);
      const double w = 2.0 * M_PI;
      const Eigen::Vector3d side(std::sin(yaw), -std::cos(yaw), 0.0);
      h.p =
          show_p_ + 0.04 * std::sin(0.4 * w * t_show) * side + Eigen::Vector3d(0, 0, 0.02 * std::sin(0.5 * w * t_show));
      h.yaw = yaw + 8.0 * kDeg * std::sin(0.3 * w * t_show);
      h.pitch = pitch + 4.0 * kDeg * std::sin(0.5 * w * t_show);
      h.body_xy = show_p_.head<2>();
      return h;
    }
    const double walk_T = (leg1_ + leg2_) / o_.escort_speed_m_s + 1.0;
    double yaw0, pitch0;
    lookAt(show_p_, bowl_, &yaw0, &pitch0);
    if (t_escort < walk_T) {
      // Distance along the path: minimum jerk over the whole walk (peak 1.875× the mean speed
      // would be fast; the +1 s above lowers it to about 1.5× for these lengths).
      const double s = (leg1_ + leg2_) * minimumJerk(t_escort / walk_T);
      const Eigen::Vector2d a = show_p_.head<2>();
      Eigen::Vector2d xy, dir;
      if (s < leg1_) {
        dir = (way_ - a).normalized();
        xy = a + s * dir;
      } else {
        dir = (start_p_.head<2>() - way_).normalized();
        xy = way_ + (s - leg1_) * dir;
      }
      const double heading = std::atan2(dir.y(), dir.x());
      // Face the walking direction within the first second, the device level.
      const double f = minimumJerk(std::min(1.0, t_escort / 1.0));
      h.yaw = wrapAngle(yaw0 + f * wrapAngle(heading - yaw0));
      h.pitch = (1.0 - f) * pitch0;
      h.p = Eigen::Vector3d(xy.x(), xy.y(), show_p_.z());
      h.body_xy = xy;
      if (s >= leg1_ - 0.3 && s < leg1_ + 0.3) {
        // Round the corner: blend the two headings over ±0.3 m.
        const Eigen::Vector2d d1 = (way_ - a).normalized(), d2 = (start_p_.head<2>() - way_).normalized();
        const double u = minimumJerk((s - (leg1_ - 0.3)) / 0.6);
        const double h1 = std::atan2(d1.y(), d1.x()), h2 = std::atan2(d2.y(), d2.x());
        h.yaw = wrapAngle(h1 + u * wrapAngle(h2 - h1));
      }
      return h;
    }
    // Turn on the spot to the start heading.
    const double u = minimumJerk((t_escort - walk_T) / turnDuration());
    const double h0 = finalWalkHeading();
    h.yaw = wrapAngle(h0 + u * turnAngle());
    h.pitch = 0.0;
    h.p = start_p_;
    h.body_xy = start_p_.head<2>();
    return h;
  }

 private:
  double finalWalkHeading() const {
    const Eigen::Vector2d d2 = (start_p_.head<2>() - way_).normalized();
    return std::atan2(d2.y(), d2.x());
  }
  double turnAngle() const { return wrapAngle(start_yaw_ - finalWalkHeading()); }

  const ClosedLoopOptions& o_;
  Eigen::Vector3d bowl_, show_p_, start_p_;
  double start_yaw_;
  Eigen::Vector2d way_;
  double leg1_ = 0.0, leg2_ = 0.0;
};

/// The IMU along the body spline: the synthesizer's noise-free sample plus white noise and
/// bias random walks with the default profile's densities (imu_synthesizer.h's model), drawn
/// sample by sample because the motion is only known up to now.
class OnlineImu {
 public:
  OnlineImu(const rgbdvio::sim::ImuSynthesisOptions& o, uint64_t seed) : o_(o), rng_(seed) {
    std::normal_distribution<double> n;
    bg_ = o.initial_gyro_bias_std_radps * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
    ba_ = o.initial_accel_bias_std_mps2 * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
  }
  rgbdvio::ImuSample measure(const rgbdvio::sim::ImuSynthesizer& synth, int64_t t_ns) {
    std::normal_distribution<double> n;
    const double dt = 1.0 / o_.rate_hz;
    rgbdvio::ImuSample s = synth.trueSample(t_ns * 1e-9);
    s.t_ns = t_ns;
    const auto white = [&](double sigma) { return Eigen::Vector3d(sigma * n(rng_), sigma * n(rng_), sigma * n(rng_)); };
    s.gyro += bg_ + white(o_.noise.gyroNoiseStd(dt));
    s.accel += ba_ + white(o_.noise.accelNoiseStd(dt));
    bg_ += white(o_.noise.gyroBiasStepStd(dt));
    ba_ += white(o_.noise.accelBiasStepStd(dt));
    return s;
  }

 private:
  rgbdvio::sim::ImuSynthesisOptions o_;
  std::mt19937_64 rng_;
  Eigen::Vector3d bg_, ba_;
};

/// A pattern lasting `amount` at `rate` (an angle at degrees per second, a distance at metres
/// per second), within the policy's bounds (longer with `hold`).
uint16_t proportionalMs(const DevicePolicyOptions& p, double amount, double rate) {
  return static_cast<uint16_t>(std::clamp<double>(std::round(1000.0 * std::abs(amount) / rate), p.proportional_min_ms,
                                                  p.hold ? p.hold_max_ms : p.pattern_ms));
}

/// The angle from the view axis to the target seen from above (gravity along −z), in degrees,
/// positive to the left; nothing when the device points nearly straight up or down or the
/// target is straight above or below.
std::optional<double> horizontalBearingDeg(const Eigen::Matrix3d& R_w_h, const Eigen::Vector3d& p_h) {
  const Eigen::Vector2d heading = R_w_h.col(2).head<2>();
  const Eigen::Vector2d to_target = (R_w_h * p_h).head<2>();
  if (heading.norm() < 0.3 || to_target.norm() < 1e-6) return std::nullopt;
  return std::atan2(heading.x() * to_target.y() - heading.y() * to_target.x(), heading.dot(to_target)) / kDeg;
}

/// The elevation of a world direction above the horizontal (gravity along −z), in degrees.
double elevationDeg(const Eigen::Vector3d& d_w) {
  return std::atan2(d_w.z(), d_w.head<2>().norm()) / kDeg;
}

/// A guided direction (lateral, forward or backward): what the steer and aim policies rewrite.
bool isGuidedDirection(CommandKind kind) {
  return kind == CommandKind::lateral || kind == CommandKind::forward || kind == CommandKind::backward;
}

/// DevicePolicyOptions::steer_by_heading: the command for a far target from its horizontal
/// bearing. Returns whether to send it, or nothing when it does not apply (near, unknown range,
/// not a guided direction, the device pointing nearly straight up or down).
std::optional<bool> steerByHeading(const DevicePolicyOptions& p, const Eigen::Matrix3d& R_w_h, bool walking,
                                   const std::string& label, DeviceCommand* c) {
  GuidanceOutput& g = c->guidance;
  if (!isGuidedDirection(g.kind) || !g.range_known || g.p_h.norm() <= p.heading_beyond_m) return std::nullopt;
  const std::optional<double> bearing = horizontalBearingDeg(R_w_h, g.p_h);
  if (!bearing) return std::nullopt;
  const double bearing_deg = *bearing;
  const double say_m = p.walk_horizontal ? (R_w_h * g.p_h).head<2>().norm() : g.p_h.norm();
  if (std::abs(bearing_deg) <= p.heading_dead_deg) {
    // The forward motor keeps the user walking while it runs: as long as the walk to the aiming
    // distance takes. Each command replaces the running pattern, so the walk goes on without a
    // break and ends with the last one.
    g.kind = CommandKind::forward;
    c->text = g.newly_found ? label + " found, walk forward" : "walk forward";
    const double walk_m = g.p_h.norm() - p.heading_beyond_m;
    if (p.walk_spoken && !walking && walk_m >= p.walk_spoken_min_m) c->text += ", " + metresText(walk_m);
    c->haptic = HapticCommand{motor::kForward, proportionalMs(p, walk_m, p.heading_walk_m_per_s)};
    if (p.pre_tilt) {
      // The tilt the aim would ask for where the walk ends (the height to the target stays).
      const Eigen::Vector3d to_target = R_w_h * g.p_h;
      const double end_horizontal =
          std::sqrt(std::max(1e-6, p.heading_beyond_m * p.heading_beyond_m - to_target.z() * to_target.z()));
      const double tilt_deg = std::atan2(to_target.z(), end_horizontal) / kDeg - elevationDeg(R_w_h.col(2));
      const double walk_s = walk_m / p.heading_walk_m_per_s;
      const double tilt_s = std::abs(tilt_deg) / p.proportional_tilt_deg_per_s;
      if (std::abs(tilt_deg) > p.aim_axes_dead_deg && walk_s <= tilt_s) {
        c->haptic = HapticCommand{static_cast<uint8_t>(motor::kForward | (tilt_deg > 0.0 ? motor::kUp : motor::kDown)),
                                  proportionalMs(p, tilt_deg, p.proportional_tilt_deg_per_s)};
      }
    }
  } else {
    g.kind = CommandKind::lateral;
    g.direction = bearing_deg > 0.0 ? Direction::left : Direction::right;
    g.newly_found = false;
    c->text = guidanceSentence(g, label);
    c->haptic.motors = motorsFor(g.direction);
    c->haptic.duration_ms = p.pattern_ms;
    if (p.proportional) c->haptic.duration_ms = proportionalMs(p, bearing_deg, p.proportional_deg_per_s);
    if (p.combined && std::abs(bearing_deg) <= p.combined_max_deg) {
      c->haptic.motors = static_cast<uint8_t>(c->haptic.motors | motor::kForward);
      c->text += ", walk forward";
    } else if (p.say_distance) {
      c->text += ", " + metresText(say_m);
    }
  }
  c->has_haptic = !(p.speech_for_approach && g.p_h.norm() > p.haptic_within_m);
  return true;
}

/// A distance beyond reach as said (one decimal): rounded up where rounding to the nearest would
/// say a distance within near_m, which the user would take as "within reach" and shift the hand
/// instead of aiming.
std::string beyondReachText(double range_m, double near_m) {
  double said = std::round(range_m * 10.0) / 10.0;
  if (said <= near_m + 1e-9) said = std::floor(near_m * 10.0 + 1e-9) / 10.0 + 0.1;
  return metresText(said);
}

/// DevicePolicyOptions::aim_by_axes: within heading_beyond_m and before a near distance was
/// said, the command that turns, then tilts, then moves along the axis. Returns whether to send
/// it, or nothing when it does not apply.
std::optional<bool> aimByAxes(const DevicePolicyOptions& p, const Eigen::Matrix3d& R_w_h, const PolicyContext& ctx,
                              const std::string& label, DeviceCommand* c) {
  GuidanceOutput& g = c->guidance;
  const double range = g.p_h.norm();
  if (!isGuidedDirection(g.kind) || !g.range_known || ctx.said_near || range > p.heading_beyond_m || range <= 0.0) return std::nullopt;
  const std::optional<double> bearing = horizontalBearingDeg(R_w_h, g.p_h);
  if (!bearing) return std::nullopt;
  const double bearing_deg = *bearing;
  const Eigen::Vector3d axis = R_w_h.col(2), to_target = R_w_h * g.p_h;
  const double elevation_deg = elevationDeg(to_target);
  if (elevation_deg < -p.aim_max_pitch_deg) return std::nullopt;  // straight below: shift instead
  const double tilt_deg = elevation_deg - elevationDeg(axis);
  const bool near = range <= p.near_m;
  g.newly_found = false;
  if (std::abs(bearing_deg) > p.aim_axes_dead_deg || std::abs(tilt_deg) > p.aim_axes_dead_deg) {
    const bool turn = std::abs(bearing_deg) > p.aim_axes_dead_deg;
    g.kind = CommandKind::lateral;
    g.direction = turn ? (bearing_deg > 0.0 ? Direction::left : Direction::right)
                       : (tilt_deg > 0.0 ? Direction::up : Direction::down);
    c->text = guidanceSentence(g, label);
    if (!near && p.say_distance) c->text += ", " + beyondReachText(range, p.near_m);
    c->haptic = HapticCommand{motorsFor(g.direction), turn ? proportionalMs(p, bearing_deg, p.proportional_deg_per_s)
                                                           : proportionalMs(p, tilt_deg, p.proportional_tilt_deg_per_s)};
  } else {
    // Aimed: a reach along the axis, at most the arm's length.
    g.kind = CommandKind::forward;
    g.distance_m = std::min(range, p.near_m);
    c->text = guidanceSentence(g, label);
    c->haptic = HapticCommand{motor::kForward, p.pattern_ms};
  }
  c->has_haptic = true;
  return true;
}

/// The device's policy on top of the scheduler's command (DevicePolicyOptions, PolicyContext).
/// Returns false when the command is not to be sent at all.
bool applyPolicyImpl(const DevicePolicyOptions& p, const Eigen::Matrix3d& R_w_h, const PolicyContext& ctx,
                     const std::string& label, DeviceCommand* c) {
  if (c->paused) {
    // Lost next to the target: pull the hand back (out of the depth's minimum range) rather than
    // hold still where the estimator cannot initialize. Only when the user knows the target is
    // within reach (far away the backward motor means "turn round").
    if (p.lost_pull_back && ctx.said_near && ctx.last_range_m >= 0.0 && ctx.last_range_m <= p.lost_back_within_m) {
      c->has_haptic = true;
      c->haptic = HapticCommand{motor::kBackward, p.pattern_ms};
      c->text = "tracking lost, pull back";
    }
    return true;
  }
  // Nothing new while the first distance within reach is being said: a vibration now would be
  // felt before the sentence is understood.
  if (p.near_spoken_first && ctx.saying_near) return false;
  const bool stalled = p.reached_after_commands > 0 && ctx.commands_within_radius >= p.reached_after_commands;
  if (p.reached_margin && c->guidance.kind == CommandKind::reached && !stalled) {
    GuidanceOutput& g = c->guidance;
    const double allowed = std::max(p.reached_min_m, ctx.reached_distance_m - g.target_sigma_m);
    if (g.p_h.norm() > allowed) {
      // Not close enough for the memory's uncertainty: the point's own command (a short reach
      // along the axis when it is ahead and mostly on it, else the lateral shift towards it).
      if (g.p_h.z() <= 0.0) {
        g.kind = CommandKind::backward;
      } else if (g.lateral_m <= 0.5 * g.p_h.norm()) {
        g.kind = CommandKind::forward;
      } else {
        g.kind = CommandKind::lateral;
        g.direction = sectorFromAngle(g.angle_deg);
      }
      g.newly_found = false;
      c->text = guidanceSentence(g, label);
      const std::optional<HapticCommand> h = hapticFor(g, p.pattern_ms);
      c->has_haptic = h.has_value();
      if (h) c->haptic = *h;
    }
  }
  if (!c->has_haptic || c->haptic.duration_ms == 0) return true;
  if (p.steer_by_heading) {
    if (const std::optional<bool> steered = steerByHeading(p, R_w_h, ctx.walking, label, c)) return *steered;
  }
  if (p.aim_by_axes && ctx.reaching) return false;  // the reach asked for is under way
  if (p.aim_by_axes) {
    if (const std::optional<bool> aimed = aimByAxes(p, R_w_h, ctx, label, c)) return *aimed;
  }
  if (p.behind_as_lateral && c->guidance.kind == CommandKind::backward && c->guidance.range_known &&
      c->guidance.p_h.norm() <= p.behind_lateral_within_m &&
      std::hypot(c->guidance.p_h.x(), c->guidance.p_h.y()) > 0.5 * std::abs(c->guidance.p_h.z())) {
    // Passed over (or beside) a near target: aim or shift towards it instead of "backward",
    // which far away means "turn round".
    GuidanceOutput& gm = c->guidance;
    gm.kind = CommandKind::lateral;
    gm.direction = sectorFromAngle(gm.angle_deg);
    c->text = guidanceSentence(gm, label);
    c->haptic.motors = motorsFor(gm.direction);
  }
  const GuidanceOutput& g = c->guidance;
  if (p.near_spoken_first && !ctx.said_near && g.range_known && g.p_h.norm() <= p.near_m &&
      (g.kind == CommandKind::lateral || g.kind == CommandKind::forward || g.kind == CommandKind::backward)) {
    // Say that the target is within reach before any vibration within reach: the motors stop.
    if (c->text.find(" metres") == std::string::npos) c->text += ", " + metresText(g.p_h.norm());
    c->haptic = HapticCommand{0, 0};
    return true;
  }
  if (p.backward_near_spoken && !ctx.said_near && g.kind == CommandKind::backward && g.range_known &&
      g.p_h.norm() <= p.near_m) {
    // Say that the target is within reach before any backward vibration: spoken only.
    c->has_haptic = false;
    c->text = "move backward, " + metresText(g.p_h.norm());
    return true;
  }
  const double horizontal = (R_w_h * g.p_h).head<2>().norm();
  const bool far_walk = p.walk_horizontal && g.range_known && g.p_h.norm() > p.near_m;
  // A new walking distance while the user still walks the previous one would be walked after
  // it (the sentence takes seconds to say): let the walk finish first.
  const bool hold_walk = p.no_walk_while_walking && ctx.walking && g.p_h.norm() > p.near_m;
  if (hold_walk && (g.kind == CommandKind::forward || g.kind == CommandKind::walk_forward)) return false;
  const double say_m = far_walk ? horizontal : g.distance_m;
  if (far_walk && g.kind == CommandKind::forward) {
    const size_t at = c->text.find("forward, ");
    if (at != std::string::npos) {
      const size_t end = c->text.find(" metres", at);
      c->text.replace(at, end + 7 - at, "forward, " + metresText(say_m));
    }
  }
  const bool aimed = g.p_h.z() > 0.0 && g.p_h.norm() > 0.0;  // a direction to the target
  const double off_deg = aimed ? std::atan2(std::hypot(g.p_h.x(), g.p_h.y()), g.p_h.z()) / kDeg : 90.0;
  const bool near = g.range_known && g.p_h.norm() <= p.near_m;
  // Aim before the reach: within aim_within_m, far off the axis, and no distance within reach
  // said yet, the device is to be turned and tilted (fast), not shifted (0.1 m/s): no distance
  // in the sentence, no forward part, the pattern as long as the turn takes. Not when the
  // target lies steeper below the hand than aim_max_pitch_deg.
  const double off_any_deg = std::atan2(std::hypot(g.p_h.x(), g.p_h.y()), g.p_h.z()) / kDeg;
  const Eigen::Vector3d d_w = R_w_h * g.p_h;
  const double elevation_deg = elevationDeg(d_w);
  const bool aim = p.aim_before_reach && !ctx.said_near && g.kind == CommandKind::lateral && g.range_known &&
                   g.p_h.norm() <= p.aim_within_m && off_any_deg > p.aim_min_deg &&
                   elevation_deg >= -p.aim_max_pitch_deg;
  if (aim) {
    const Eigen::Vector2d v = lateralDirection(c->haptic.motors);
    const double rate = std::hypot(v.x() * p.proportional_deg_per_s, v.y() * p.proportional_tilt_deg_per_s);
    c->haptic.duration_ms = proportionalMs(p, off_any_deg, rate);
    if (p.speech_for_approach && g.p_h.norm() > p.haptic_within_m) c->has_haptic = false;
    return true;
  }
  if (p.proportional && g.kind == CommandKind::lateral && aimed) {
    const double s =
        near ? std::hypot(g.p_h.x(), g.p_h.y()) / p.proportional_m_per_s : off_deg / p.proportional_deg_per_s;
    c->haptic.duration_ms = static_cast<uint16_t>(
        std::clamp<double>(std::round(1000.0 * s), p.proportional_min_ms, p.hold ? p.hold_max_ms : p.pattern_ms));
  }
  if (p.combined && !hold_walk && !(p.combined_far_only && near) && g.kind == CommandKind::lateral && g.range_known &&
      aimed && off_deg <= p.combined_max_deg) {
    c->haptic.motors = static_cast<uint8_t>(c->haptic.motors | motor::kForward);
    c->text += ", forward, " + metresText(say_m);
  } else if (p.say_distance && g.range_known && g.kind != CommandKind::forward && g.kind != CommandKind::reached) {
    c->text += ", " + metresText(g.p_h.norm());
  }
  // The device's own estimate of the distance (unknown range counts as far).
  if (p.speech_for_approach && (!g.range_known || g.p_h.norm() > p.haptic_within_m)) c->has_haptic = false;
  return true;
}

struct Visibility {
  bool visible = false;
  cv::Rect box;
};

/// Where the bowl is in a rendered frame: its primitive's pixels.
Visibility bowlVisibility(const cv::Mat& primitive, int bowl_index, int min_pixels) {
  Visibility v;
  int n = 0, x0 = primitive.cols, y0 = primitive.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < primitive.rows; ++y) {
    const int32_t* row = primitive.ptr<int32_t>(y);
    for (int x = 0; x < primitive.cols; ++x) {
      if (row[x] != bowl_index) continue;
      ++n;
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
  }
  if (n >= min_pixels) {
    v.visible = true;
    v.box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  }
  return v;
}

/// What the device knows of its pose on a frame (the estimator's result, or the truth).
struct DevicePose {
  bool has_pose = false;
  rgbdvio::Transform T_w_b;
  Eigen::Vector3d v_w_b = Eigen::Vector3d::Zero();
  rgbdvio::EstimatorStatus status = rgbdvio::EstimatorStatus::initializing;
};

}  // namespace

const char* toString(PerceptionOracle oracle) {
  switch (oracle) {
    case PerceptionOracle::none:
      return "none";
    case PerceptionOracle::target:
      return "target";
    case PerceptionOracle::all:
      return "all";
  }
  return "?";
}

PerceptionOracle perceptionOracleFromString(const std::string& name) {
  for (const PerceptionOracle o : {PerceptionOracle::none, PerceptionOracle::target, PerceptionOracle::all}) {
    if (name == toString(o)) return o;
  }
  throw rgbdvio::ConfigError("perception oracle \"" + name + "\": expected none, target or all");
}

const char* toString(SearchPhase phase) {
  switch (phase) {
    case SearchPhase::orient:
      return "orient";
    case SearchPhase::walk:
      return "walk";
    case SearchPhase::near:
      return "near";
    case SearchPhase::final:
      return "final";
  }
  return "?";
}

SearchPhaseClock::SearchPhaseClock(const Options& options) : o_(options) {
  require(o_.walked_m > 0.0 && o_.arm_reach_m > o_.near_final_m && o_.near_final_m > 0.0,
          "SearchPhaseClock::Options: expected walked_m > 0 and arm_reach_m > near_final_m > 0");
  require(o_.still_m_s >= 0.0 && o_.still_deg_s >= 0.0, "SearchPhaseClock::Options: expected still_* >= 0");
}

void SearchPhaseClock::update(double t_s, double body_moved_m, double hand_distance_m, double hand_speed_m_s,
                              double hand_rate_deg_s) {
  require(t_s >= t_, "SearchPhaseClock::update: time went backwards");
  const double dt = t_s - t_;
  t_ = t_s;
  const int k = static_cast<int>(phase_);
  seconds_[k] += dt;
  if (hand_speed_m_s < o_.still_m_s && hand_rate_deg_s < o_.still_deg_s) idle_[k] += dt;
  // Milestones are first passages: a phase never returns.
  if (phase_ == SearchPhase::orient && body_moved_m >= o_.walked_m) phase_ = SearchPhase::walk;
  if (phase_ < SearchPhase::near && hand_distance_m <= o_.arm_reach_m) phase_ = SearchPhase::near;
  if (phase_ < SearchPhase::final && hand_distance_m <= o_.near_final_m) phase_ = SearchPhase::final;
}

bool applyDevicePolicy(const DevicePolicyOptions& policy, const Eigen::Matrix3d& R_w_h, bool walking,
                       const std::string& label, DeviceCommand* command, bool said_near) {
  PolicyContext ctx;
  ctx.walking = walking;
  ctx.said_near = said_near;
  return applyPolicyImpl(policy, R_w_h, ctx, label, command);
}

bool applyDevicePolicy(const DevicePolicyOptions& policy, const Eigen::Matrix3d& R_w_h, const PolicyContext& context,
                       const std::string& label, DeviceCommand* command) {
  return applyPolicyImpl(policy, R_w_h, context, label, command);
}

uint8_t lateralPatternOf(const DeviceCommand& c) {
  const bool lateral = !c.paused && c.has_haptic && c.guidance.kind == CommandKind::lateral && c.haptic.motors != 0 &&
                       c.haptic.duration_ms > 0;
  return lateral ? c.haptic.motors : 0;
}

bool repeatsHeldPattern(const DevicePolicyOptions& p, const DeviceCommand& c, uint8_t held_motors, double held_until_s,
                        double t_s) {
  const uint8_t motors = lateralPatternOf(c);
  return p.hold && motors != 0 && motors == held_motors && t_s < held_until_s + p.hold_settle_s;
}

FlowDialogue::FlowDialogue(const DevicePolicyOptions& policy) : p_(policy) {
  p_.validate();
}

void FlowDialogue::turnOrTilt(double t, double angle_deg, bool turn, DeviceCommand* c) {
  GuidanceOutput& g = c->guidance;
  g.kind = CommandKind::lateral;
  g.direction = turn ? (angle_deg > 0.0 ? Direction::left : Direction::right)
                     : (angle_deg > 0.0 ? Direction::up : Direction::down);
  g.newly_found = false;
  // Vibration only: a sentence "move left" understood after a short pattern has ended would be
  // followed again as a spoken direction (ContinuousUser: a direction heard with no vibration
  // felt since the last sentence is followed for 1 s).
  c->text.clear();
  const double rate = turn ? p_.proportional_deg_per_s : p_.proportional_tilt_deg_per_s;
  c->has_haptic = true;
  c->haptic = HapticCommand{motorsFor(g.direction), proportionalMs(p_, angle_deg, rate)};
  // Felt a reaction time after its onset and its end; the movement then settles.
  busy_until_s_ = t + 1e-3 * c->haptic.duration_ms + p_.flow_reaction_s + p_.flow_settle_s;
}

void FlowDialogue::reach(double t, double distance_m, uint8_t lateral, double shift_s, DeviceCommand* c) {
  GuidanceOutput& g = c->guidance;
  const double said = std::clamp(std::round(distance_m * 10.0) / 10.0, 0.1, std::floor(p_.near_m * 10.0 + 1e-9) / 10.0);
  g.kind = CommandKind::forward;
  g.distance_m = said;
  g.newly_found = false;
  c->text = "forward, " + metresText(said);
  // The forward motor would be read as "walk" by a user who does not know the target is near:
  // the reach is spoken only; a lateral shift before it has its motors.
  c->has_haptic = lateral != 0;
  c->haptic = HapticCommand{0, 0};
  if (lateral != 0) {
    c->haptic = HapticCommand{lateral, static_cast<uint16_t>(std::clamp<double>(
                                           std::round(1000.0 * shift_s), p_.proportional_min_ms, p_.hold_max_ms))};
  }
  const double understood = t + speakingSeconds(c->text) + p_.flow_reaction_s;
  const double shifted = t + 1e-3 * c->haptic.duration_ms + p_.flow_reaction_s;
  busy_until_s_ = std::max(understood, shifted) + p_.flow_settle_s;
  still_by_s_ = busy_until_s_ + p_.reach_settle_max_s;
  stage_ = Stage::near;
}

bool FlowDialogue::update(double t, const Eigen::Matrix3d& R_w_h, const PolicyContext& ctx, const std::string& label,
                          DeviceCommand* c) {
  if (c->paused) {
    // Said when the pause begins, and again only once it has been heard and its pattern (the
    // pull back) carried out.
    const bool begins = !paused_;
    paused_ = true;
    if (!begins && t < busy_until_s_) return false;
    const bool send = applyDevicePolicy(p_, R_w_h, ctx, label, c);
    busy_until_s_ = t + speakingSeconds(c->text) + p_.flow_reaction_s +
                    (c->has_haptic ? 1e-3 * c->haptic.duration_ms : 0.0) + p_.flow_settle_s;
    return send;
  }
  if (ctx.walking) walked_ = true;
  GuidanceOutput& g = c->guidance;
  if (paused_) {
    // The user holds still after "tracking lost" until the next sentence: say that guidance goes
    // on before the next vibration-only command.
    paused_ = false;
    c->text = "tracking resumed";
    c->has_haptic = false;
    busy_until_s_ = t + speakingSeconds(c->text) + p_.flow_reaction_s;
    return true;
  }
  if (t < busy_until_s_) return false;
  if (g.kind == CommandKind::reached) {
    // The user feels around the spot: say it once, then give them time.
    busy_until_s_ = t + speakingSeconds(c->text) + 2.0;
    return true;
  }
  const std::optional<double> bearing =
      g.range_known && g.p_h.norm() > 0.0 ? horizontalBearingDeg(R_w_h, g.p_h) : std::nullopt;
  if (!isGuidedDirection(g.kind) || !bearing) {
    // Nothing to guide by (no target, unknown range, the device straight up or down): the
    // scheduler's command, once per sentence and reaction.
    busy_until_s_ = t + std::max(1.0, speakingSeconds(c->text) + p_.flow_reaction_s);
    return true;
  }
  if (t < still_by_s_ && !ctx.still) return false;  // a reach is still under way
  const double b = *bearing;
  const Eigen::Vector3d d = R_w_h * g.p_h;
  const double h = d.head<2>().norm(), range = g.p_h.norm();
  const double pitch = elevationDeg(R_w_h.col(2));
  const double walk_m = h - p_.flow_end_m;
  // A reach along an axis pitched down ends no lower than flow_reach_below_m under the target's
  // centre: an overshoot there goes into the table, inside the depth's minimum range.
  const auto reachable = [&](double distance_m) {
    const double down = std::sin(-pitch * kDeg);
    if (down <= 0.05) return distance_m;
    return std::min(distance_m, std::max(0.0, -d.z() + p_.flow_reach_below_m) / down);
  };
  // A walk is said only when its spoken distance is one (beyond near_m); walked away from the
  // target (a walk stopped by a pause, a reach that fell short): walk again.
  const bool walk_needed = walk_m + p_.flow_stop_short_m > p_.near_m + 0.1;
  if (stage_ != Stage::orient && stage_ != Stage::walk && walk_m > p_.near_m) {
    stage_ = Stage::orient;
    walk_at_s_ = -1.0;
  }
  if (stage_ == Stage::orient) {
    if (!walk_needed) {
      stage_ = Stage::aim;
    } else {
      const std::string walk_text = "forward, " + metresText(walk_m + p_.flow_stop_short_m);
      if (walk_at_s_ < 0.0 && std::abs(b) > p_.flow_walk_dead_deg) {
        // Turn first; the walk is said so that it is understood as the turn ends (the walk
        // follows the rest of the turn).
        turnOrTilt(t, b, true, c);
        walk_at_s_ = std::max(t, busy_until_s_ - p_.flow_settle_s - p_.flow_walk_lead_s - p_.flow_reaction_s -
                                     speakingSeconds(walk_text));
        busy_until_s_ = walk_at_s_;
        return true;
      }
      g.kind = CommandKind::forward;
      g.distance_m = walk_m + p_.flow_stop_short_m;
      g.newly_found = false;
      c->text = walk_text;
      c->has_haptic = false;  // a motor now would replace the turn's pattern
      const double starts = t + speakingSeconds(c->text) + p_.flow_reaction_s;
      // At walking speed v with a start and a stop at flow_walk_accel_m_s2: L / v + v / a.
      walk_ends_s_ = starts + walk_m / p_.heading_walk_m_per_s + p_.heading_walk_m_per_s / p_.flow_walk_accel_m_s2;
      busy_until_s_ = starts + p_.flow_settle_s;
      walked_ = false;
      stage_ = Stage::walk;
      return true;
    }
  }
  if (stage_ == Stage::walk) {
    // Over when the estimator saw the walk and now sees the user stand, no earlier than 1.7 s
    // before its expected end (the 0.7 s of its start and stop and a second more), or 1.5 s after
    // it should have ended.
    const bool over = (walked_ && !ctx.walking && t > walk_ends_s_ - 1.7) || t > walk_ends_s_ + 1.5;
    if (!over) {
      // The walk goes on through the turns; the device's pitch does not change it.
      if (std::abs(b) > p_.flow_walk_dead_deg && h > p_.flow_walk_turn_min_m) {
        turnOrTilt(t, b, true, c);
        return true;
      }
      const double tilt = std::atan2(d.z(), p_.flow_end_m) / kDeg - pitch;
      if (std::abs(tilt) > p_.flow_aim_dead_deg) {
        turnOrTilt(t, tilt, false, c);
        return true;
      }
      if (p_.flow_reach_on_walk) {
        // The reach, said so that it is understood as the walk ends, when the axis will point at
        // the target there: the bearing seen from the end (the offset across stays).
        const double end_m = std::max(p_.flow_end_m, h - std::max(0.0, walk_ends_s_ - t) * p_.heading_walk_m_per_s);
        const double across = h * std::sin(b * kDeg);
        const double b_end = std::asin(std::clamp(across / end_m, -1.0, 1.0)) / kDeg;
        const double end_range = std::hypot(end_m, d.z());
        const double reach_m = reachable(std::min(p_.near_m, end_range * p_.flow_overshoot));
        const std::string text = "forward, " + metresText(reach_m);
        if (std::abs(b_end) <= p_.flow_aim_dead_deg &&
            t + speakingSeconds(text) + p_.flow_reaction_s >= walk_ends_s_) {
          reach(t, reach_m, 0, 0.0, c);
          return true;
        }
      }
      return false;
    }
    stage_ = walk_m > p_.near_m ? Stage::orient : Stage::aim;  // stopped far short: walk again
    walk_at_s_ = -1.0;
    if (stage_ == Stage::orient) return update(t, R_w_h, ctx, label, c);
  }
  if (stage_ == Stage::aim) {
    const double tilt = elevationDeg(d) - pitch;
    if (std::abs(b) > p_.flow_aim_dead_deg) {
      turnOrTilt(t, b, true, c);
      return true;
    }
    if (std::abs(tilt) > p_.flow_aim_dead_deg && elevationDeg(d) >= -p_.aim_max_pitch_deg) {
      turnOrTilt(t, tilt, false, c);
      return true;
    }
    reach(t, reachable(std::min(p_.near_m, range * p_.flow_overshoot)), 0, 0.0, c);
    return true;
  }
  // Within reach (the user knows it): shift the hand in the image plane (precise, 0.1 m/s),
  // reach along the axis, or pull back.
  const double lateral = std::hypot(g.p_h.x(), g.p_h.y());
  const double ahead = g.p_h.z();
  if (lateral > p_.flow_lateral_dead_m) {
    g.kind = CommandKind::lateral;
    g.direction = sectorFromAngle(sectorAngleDeg(g.p_h.x(), g.p_h.y()));
    g.newly_found = false;
    const uint8_t motors = motorsFor(g.direction);
    const Eigen::Vector2d v = lateralDirection(motors);
    const double along = std::max(0.0, v.x() * g.p_h.x() - v.y() * g.p_h.y());
    const double shift_s = along / p_.proportional_m_per_s;
    if (ahead > p_.flow_lateral_dead_m + 0.05) {
      reach(t, reachable(ahead * p_.flow_overshoot), motors, shift_s, c);
      return true;
    }
    c->text.clear();  // vibration only, as turnOrTilt
    c->has_haptic = true;
    c->haptic = HapticCommand{motors, static_cast<uint16_t>(std::clamp<double>(
                                          std::round(1000.0 * shift_s), p_.proportional_min_ms, p_.hold_max_ms))};
    busy_until_s_ = t + 1e-3 * c->haptic.duration_ms + p_.flow_reaction_s + p_.flow_settle_s;
    return true;
  }
  if (ahead > p_.reached_min_m) {
    reach(t, reachable(ahead * p_.flow_overshoot), 0, 0.0, c);
    return true;
  }
  if (ahead < -p_.reached_min_m) {
    // Past it: the backward motor pulls the hand back (a user who knows the target is near).
    g.kind = CommandKind::backward;
    g.newly_found = false;
    c->text.clear();
    c->has_haptic = true;
    c->haptic = HapticCommand{motor::kBackward, p_.proportional_min_ms};
    busy_until_s_ = t + p_.flow_reaction_s + p_.flow_settle_s;
    still_by_s_ = busy_until_s_ + p_.reach_settle_max_s;
    return true;
  }
  return false;
}

void DevicePolicyOptions::validate() const {
  require(period_s > 0.0 && std::isfinite(period_s), "DevicePolicyOptions.period_s: expected > 0 seconds");
  require(pattern_ms > 0, "DevicePolicyOptions.pattern_ms: expected > 0");
  require(proportional_deg_per_s > 0.0 && proportional_m_per_s > 0.0 && proportional_min_ms > 0 &&
              proportional_min_ms <= pattern_ms,
          "DevicePolicyOptions.proportional_*: expected rates > 0 and 0 < min_ms <= pattern_ms");
  require(near_m > 0.0, "DevicePolicyOptions.near_m: expected > 0");
  require(combined_max_deg > 0.0, "DevicePolicyOptions.combined_max_deg: expected > 0");
  require(haptic_within_m > 0.0, "DevicePolicyOptions.haptic_within_m: expected > 0");
  require(behind_lateral_within_m > 0.0, "DevicePolicyOptions.behind_lateral_within_m: expected > 0");
  require(walking_speed_m_s > 0.0, "DevicePolicyOptions.walking_speed_m_s: expected > 0");
  require(aim_within_m > 0.0 && aim_min_deg > 0.0 && aim_min_deg < 180.0 && proportional_tilt_deg_per_s > 0.0,
          "DevicePolicyOptions.aim_*: expected aim_within_m > 0, 0 < aim_min_deg < 180, tilt rate > 0");
  require(hold_max_ms >= proportional_min_ms && hold_max_ms <= 10000,
          "DevicePolicyOptions.hold_max_ms: expected proportional_min_ms..10000");
  require(hold_settle_s >= 0.0 && hold_settle_s <= 5.0, "DevicePolicyOptions.hold_settle_s: expected 0..5 s");
  require(aim_max_pitch_deg > 0.0 && aim_max_pitch_deg <= 90.0,
          "DevicePolicyOptions.aim_max_pitch_deg: expected (0, 90]");
  require(lost_back_within_m > 0.0 && lost_back_step_m > 0.0,
          "DevicePolicyOptions.lost_back_*: expected lost_back_within_m > 0 and lost_back_step_m > 0");
  require(reached_min_m > 0.0, "DevicePolicyOptions.reached_min_m: expected > 0");
  require(reset_sigma_m >= 0.0, "DevicePolicyOptions.reset_sigma_m: expected >= 0");
  require(walk_spoken_min_m > 0.0, "DevicePolicyOptions.walk_spoken_min_m: expected > 0");
  require(reached_after_commands >= 0, "DevicePolicyOptions.reached_after_commands: expected >= 0");
  require(reach_settle_s >= 0.0 && reach_settle_max_s >= reach_settle_s,
          "DevicePolicyOptions.reach_settle_*: expected 0 <= reach_settle_s <= reach_settle_max_s");
  require(aim_axes_dead_deg > 0.0 && aim_axes_dead_deg < 90.0, "DevicePolicyOptions.aim_axes_dead_deg: expected (0, 90)");
  require(flow_end_m > 0.0 && flow_stop_short_m >= 0.0 && flow_walk_dead_deg > 0.0 && flow_walk_turn_min_m >= 0.0 &&
              flow_aim_dead_deg > 0.0 && flow_overshoot >= 1.0 && flow_reaction_s >= 0.0 && flow_settle_s >= 0.0 &&
              flow_lateral_dead_m > 0.0 && flow_still_m_s > 0.0 && flow_walk_lead_s >= 0.0 && flow_walk_accel_m_s2 > 0.0 &&
              flow_reach_below_m >= 0.0,
          "DevicePolicyOptions.flow_*: expected end > 0, stop short >= 0, dead zones > 0, overshoot >= 1, "
          "reaction, settle and walk lead >= 0, lateral dead zone, still speed and walk acceleration > 0");
  require(heading_beyond_m > 0.0 && heading_dead_deg > 0.0 && heading_dead_deg < 90.0 && heading_walk_m_per_s > 0.0,
          "DevicePolicyOptions.heading_*: expected heading_beyond_m > 0, 0 < heading_dead_deg < 90, walk speed > 0");
}

void applyPolicyPreset(const std::string& v, ClosedLoopOptions* o) {
  DevicePolicyOptions& p = o->policy;
  if (v == "paper") {
    p = DevicePolicyOptions();
    o->guidance.confirm_window = 0;
  } else if (v == "better" || v == "reach" || v == "aim" || v == "near" || v == "steer") {
    p = DevicePolicyOptions();
    p.period_s = 1.0;
    p.proportional = p.combined = p.say_distance = p.walk_horizontal = true;
    if (v == "reach" || v == "aim" || v == "near" || v == "steer") {
      p.hold = p.behind_as_lateral = p.no_walk_while_walking = true;
      o->guidance.confirm_window = 6;
    }
    if (v == "aim") p.aim_before_reach = true;
    if (v == "near" || v == "steer") {
      p.combined_far_only = p.backward_near_spoken = true;
      p.lost_pull_back = p.reached_margin = true;
    }
    if (v == "steer") {
      p.steer_by_heading = p.aim_by_axes = true;
      p.aim_max_pitch_deg = 55.0;
      p.reached_after_commands = 3;
      p.hold_settle_s = 0.5;
    }
  } else if (v == "flow") {
    // The flow dialogue; the scheduler offers a command on every guidance frame and the
    // dialogue decides when the user is ready for the next one.
    p = DevicePolicyOptions();
    p.period_s = 0.1;
    p.flow = p.hold = p.lost_pull_back = p.keep_target_across_reset = true;
    p.aim_max_pitch_deg = 55.0;
    o->guidance.confirm_window = 6;
  } else {
    throw rgbdvio::ConfigError("policy preset \"" + v + "\": expected paper, better, reach, aim, near, steer or flow");
  }
}

void ClosedLoopOptions::validate() const {
  require(time_limit_s > 0.0, "ClosedLoopOptions.time_limit_s: expected > 0");
  require(show_distance_m >= 0.9 && show_distance_m <= 2.0, "ClosedLoopOptions.show_distance_m: expected 0.9..2 m");
  require(show_duration_s > 0.0, "ClosedLoopOptions.show_duration_s: expected > 0");
  require(start_distance_min_m > 1.0 && start_distance_max_m >= start_distance_min_m,
          "ClosedLoopOptions.start_distance_*: expected 1 < min <= max");
  require(start_min_off_axis_deg >= 0.0 && start_min_off_axis_deg < 180.0,
          "ClosedLoopOptions.start_min_off_axis_deg: expected [0, 180)");
  require(escort_path_factor >= 1.0 && escort_speed_m_s > 0.0,
          "ClosedLoopOptions.escort_*: expected path factor >= 1, speed > 0");
  require(knot_interval_s >= 0.005 && knot_interval_s <= 0.05, "ClosedLoopOptions.knot_interval_s: expected 5..50 ms");
  require(detect_every >= 1, "ClosedLoopOptions.detect_every: expected >= 1");
  guidance.validate();
  safety.validate();
  policy.validate();
  user.validate();
}

ClosedLoopResult runClosedLoopTrial(const ClosedLoopOptions& o, uint64_t seed, const std::string& record_dir,
                                    std::vector<ClosedLoopCommand>* commands_out, std::ostream* log) {
  o.validate();
  namespace sim = rgbdvio::sim;
  ClosedLoopResult result;
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 4242);
  const auto uni = [&] { return std::uniform_real_distribution<double>()(rng); };

  // ---- the trial's layout: bowl planned at the origin on a table ----
  sim::SimConfig cfg;  // the default simulator profile: Structure Core rig, BMI055 IMU, renderer
  cfg.seed = sim::mixSeed(seed, 0x57a1);
  const double table_h = cfg.scene.table_height_m;
  const Eigen::Vector3d planned_bowl(0.0, 0.0, table_h + 0.4 * cfg.scene.bowl_radius_m);
  const double start_bearing = 2.0 * M_PI * uni();
  const double start_dist = o.start_distance_min_m + (o.start_distance_max_m - o.start_distance_min_m) * uni();
  const double show_bearing = start_bearing + (uni() - 0.5) * 60.0 * kDeg;
  const Eigen::Vector3d show_p(o.show_distance_m * std::cos(show_bearing), o.show_distance_m * std::sin(show_bearing),
                               o.hand_height_m);
  const Eigen::Vector3d start_p(start_dist * std::cos(start_bearing), start_dist * std::sin(start_bearing),
                                o.hand_height_m);
  const double to_target = std::atan2(-start_p.y(), -start_p.x());
  const double off = (o.start_min_off_axis_deg + (180.0 - o.start_min_off_axis_deg) * uni()) * kDeg;
  const double start_yaw = wrapAngle(to_target + (uni() < 0.5 ? off : -off));

  // ---- the room around the planned walk, the bowl where the show pose looks ----
  const sim::CameraRigOptions& rig = cfg.camera;
  const rgbdvio::PinholeCamera camera = rig.camera();
  const rgbdvio::Transform T_b_c = rig.T_b_c();
  std::vector<rgbdvio::Transform> layout;
  {
    HandState show;
    show.p = show_p;
    lookAt(show_p, planned_bowl, &show.yaw, &show.pitch);
    for (int i = 0; i < 40; ++i) layout.push_back(cameraPoseOf(show));
    Prelude plan(o, planned_bowl, show_p, start_p, start_yaw);
    for (double t = 0.0; t <= plan.escortDuration(); t += 0.2) layout.push_back(cameraPoseOf(plan.at(0.0, t)));
    // The direct way back to the bowl, stopping 0.8 m short of it (clear of the table).
    const Eigen::Vector3d to = planned_bowl - start_p;
    const Eigen::Vector2d dir = to.head<2>().normalized();
    for (double s = 0.0; s <= to.head<2>().norm() - 0.8; s += 0.2) {
      HandState h;
      h.p = start_p + Eigen::Vector3d(s * dir.x(), s * dir.y(), 0.0);
      h.yaw = std::atan2(dir.y(), dir.x());
      layout.push_back(cameraPoseOf(h));
    }
  }
  sim::SceneOptions so = cfg.scene;
  so.target_distance_min_m = so.target_distance_max_m = o.show_distance_m;
  so.bowl_finish = o.glazed_bowl ? sim::SceneOptions::BowlFinish::glazed : sim::SceneOptions::BowlFinish::photograph;
  const sim::Scene scene = sim::Scene::buildIndoorRoom(layout, Eigen::Vector3d(0.0, 0.0, -1.0), so, cfg.seed);
  const Eigen::Vector3d bowl = scene.target().center_w;
  int bowl_index = -1;
  for (size_t i = 0; i < scene.primitives().size(); ++i) {
    if (scene.primitives()[i].kind == sim::ScenePrimitive::Kind::bowl) bowl_index = static_cast<int>(i);
  }
  const sim::RgbdRenderer renderer(scene, camera, rig.depth, cfg.render);
  result.start_distance_m = (start_p - bowl).norm();

  // ---- the device ----
  rgbdvio::SensorCalibration cal;
  cal.camera = camera;
  cal.T_b_c = T_b_c;
  cal.imu_noise = cfg.imu.noise;
  cal.depth = rig.depth;
  cal.g_norm = cfg.imu.g_norm;
  cal.accel_scale = 1.0;
  rgbdvio::EstimatorOptions estimator_options = rgbdvio::EstimatorOptions::fromCalibration(cal);
  for (const std::string& setting : o.estimator_settings) {
    rgbdvio::setEstimatorOptionAssignment(&estimator_options, setting);
  }
  rgbdvio::Estimator estimator(camera, T_b_c, estimator_options);
  NanoDetOptions no;
  no.model_path = o.model_path;
  no.class_filter = {o.target_class_id};
  no.score_threshold = o.detector_score;
  // The oracle's trials run without the model.
  std::optional<NanoDetDetector> detector;
  const bool perceive_pose = o.oracle != PerceptionOracle::all;
  const bool perceive_target = o.oracle == PerceptionOracle::none;
  if (perceive_target) detector.emplace(no);
  GuidanceOptions go = o.guidance;
  go.target_class_id = o.target_class_id;
  go.target_label = o.target_label;
  go.min_depth_m = rig.depth.min_depth_m;
  go.max_depth_m = rig.depth.max_depth_m;
  Guidance guidance(camera, T_b_c, go);
  SafetyMonitor safety(o.safety);
  PoseUncertaintyModel pose_sigma;
  SchedulerOptions sched_o;
  sched_o.period_s = o.policy.period_s;
  sched_o.pattern_ms = o.policy.pattern_ms;
  sched_o.label = o.target_label;
  auto scheduler = std::make_unique<CommandScheduler>(sched_o);
  InProcessLoopback wire;
  VirtualHapticDevice unit(wire);
  HapticLink haptics(wire);

  // ---- the motion: B-spline control points every knot_interval_s ----
  const double dk = o.knot_interval_s;
  std::vector<Eigen::Quaterniond> ctrl_q;
  std::vector<Eigen::Vector3d> ctrl_p;
  const auto pushControl = [&](const HandState& h) {
    const rgbdvio::Transform T_w_b = cameraPoseOf(h) * T_b_c.inverse();
    Eigen::Quaterniond q = T_w_b.rotation();
    if (!ctrl_q.empty() && q.dot(ctrl_q.back()) < 0.0) q.coeffs() = -q.coeffs();
    ctrl_q.push_back(q);
    ctrl_p.push_back(T_w_b.translation());
  };
  // Control point j is the pose at s_j = j·dk; the spline (t0 = dk) then passes near it at s_j.
  const auto knotTime = [&](size_t j) { return static_cast<double>(j) * dk; };
  const auto windowSpline = [&](double t_from) {
    const size_t n = ctrl_p.size();
    size_t j0 = static_cast<size_t>(std::max(0.0, std::floor(t_from / dk) - 2.0));
    j0 = std::min(j0, n - 4);
    return sim::Se3Spline((static_cast<double>(j0) + 1.0) * dk, dk,
                          std::vector<Eigen::Quaterniond>(ctrl_q.begin() + j0, ctrl_q.end()),
                          std::vector<Eigen::Vector3d>(ctrl_p.begin() + j0, ctrl_p.end()));
  };

  Prelude prelude(o, bowl, show_p, start_p, start_yaw);
  const double frame_period = 1.0 / rig.rate_hz;
  OnlineImu imu(cfg.imu, sim::mixSeed(cfg.seed, 0xfffffffeULL));
  std::vector<rgbdvio::ImuSample> imu_log;
  rgbdvio::Trajectory estimated;
  const int64_t imu_t0_ns = rgbdvio::secondsToNs(dk);
  int64_t imu_n = 0;  // next IMU sample: t = dk + n / rate
  const auto imuStamp = [&](int64_t n) {
    return imu_t0_ns + static_cast<int64_t>(std::llround(static_cast<double>(n) * 1e9 / cfg.imu.rate_hz));
  };

  // Phases on the spline clock: show from dk, escort from t_escort0, search from t_search0.
  double t_escort0 = -1.0, t_search0 = -1.0;
  std::unique_ptr<ContinuousUser> user;
  const double show_max_s = 20.0;
  const auto handAt = [&](double t) -> HandState {
    if (t_escort0 < 0.0) return prelude.at(t, -1.0);
    if (t_search0 < 0.0 || t < t_search0) {
      HandState h = prelude.at(t, t - t_escort0);
      const double w = minimumJerk((t - t_escort0) / 1.0);
      if (w < 1.0) {
        // Leave the show pose smoothly: it was moving when the escort began.
        const HandState a = prelude.at(t_escort0, -1.0);
        h.p = a.p + w * (h.p - a.p);
        h.yaw = wrapAngle(a.yaw + w * wrapAngle(h.yaw - a.yaw));
        h.pitch = a.pitch + w * (h.pitch - a.pitch);
      }
      return h;
    }
    user->advanceTo(t - t_search0);
    HandState h = user->hand();
    return h;
  };

  bool had_pose = false;
  rgbdvio::EstimatorStatus estimator_status = rgbdvio::EstimatorStatus::initializing;
  double last_hand_distance = -1.0;
  std::optional<rgbdvio::Transform> align;  // true T_w_b · estimated T_w_b⁻¹ at the first pose
  rgbdvio::Transform last_est;
  bool have_est = false;
  int last_accepted = 0;
  bool said_near = false;        // the last distance the device said was within near_m
  double near_said_at_s = -1.0;  // near_spoken_first: when the first near distance has been said
  double reach_said_at_s = -1e9;  // aim_by_axes: when the sentence of the last aimed reach ends
  double last_range_m = -1.0;    // the device's last known distance to the target (PolicyContext)
  int commands_within_radius = 0;  // guided commands in a row within the reached radius (PolicyContext)
  uint8_t held_motors = 0;       // DevicePolicyOptions::hold: the running lateral pattern
  double held_until_s = -1.0;
  std::optional<FlowDialogue> flow;  // DevicePolicyOptions::flow: the dialogue's state
  if (o.policy.flow) flow.emplace(o.policy);
  const int min_visible_pixels = 150;
  SearchPhaseClock::Options phase_o;
  phase_o.arm_reach_m = o.user.arm_reach_m;
  SearchPhaseClock phases(phase_o);
  Eigen::Vector2d body_start = Eigen::Vector2d::Zero();

  for (size_t k = 0;; ++k) {
    const double t = dk + static_cast<double>(k + 1) * frame_period;
    // Phase changes (decided on the frame clock, before the motion beyond t is generated).
    if (t_escort0 < 0.0 && t >= dk + o.show_duration_s) {
      const bool stored = guidance.memory().has_value() && guidance.memory()->range_known;
      if (stored || t >= dk + show_max_s) {
        t_escort0 = t;
        if (log != nullptr) {
          *log << "closed loop, seed " << seed << ": escort from t = " << t << " s (bowl stored: " << stored
               << ", first pose at " << result.init_time_s << " s)\n";
        }
      }
    }
    if (t_escort0 >= 0.0 && t_search0 < 0.0 && t >= t_escort0 + prelude.escortDuration()) {
      t_search0 = t;
      user = std::make_unique<ContinuousUser>(o.user, prelude.at(0.0, prelude.escortDuration()), seed);
      body_start = user->hand().body_xy;
      scheduler = std::make_unique<CommandScheduler>(sched_o);  // the first search command at once
      // The user felt nothing of the escort's patterns: none of them holds back the first command.
      held_motors = 0;
      held_until_s = -1.0;
      if (flow) flow.emplace(o.policy);  // a new dialogue for the search
      if (log != nullptr) *log << "closed loop, seed " << seed << ": search from t = " << t << " s\n";
    }
    if (log != nullptr && k % 150 == 0) {
      *log << "closed loop, seed " << seed << ": t = " << t << " s, " << rgbdvio::toString(estimator_status)
           << ", hand " << last_hand_distance << " m from the bowl, " << result.commands << " commands\n";
    }
    if (t_search0 >= 0.0 && t - t_search0 > o.time_limit_s) break;

    // The motion up to one knot beyond t (the spline at t needs the next control point).
    const double t_user = cpuMs();
    while (ctrl_p.empty() || knotTime(ctrl_p.size()) <= t + dk + 1e-9) {
      const size_t j = ctrl_p.size();
      const double s = knotTime(j);
      pushControl(handAt(std::max(s, 0.0)));
    }
    const sim::Se3Spline spline = windowSpline(t - frame_period);
    const sim::ImuSynthesizer synth(spline, cfg.imu);
    std::vector<rgbdvio::ImuSample> batch;
    while (imuStamp(imu_n) <= rgbdvio::secondsToNs(t)) {
      batch.push_back(imu.measure(synth, imuStamp(imu_n)));
      ++imu_n;
    }
    result.cost.user_ms += msSince(t_user);

    const double t_render = cpuMs();
    const rgbdvio::Transform T_w_b_true = spline.pose(t);
    const rgbdvio::Transform T_w_c = T_w_b_true * T_b_c;
    const rgbdvio::Transform T_w_c_prev = spline.pose(std::max(dk, t - frame_period)) * T_b_c;
    // With PerceptionOracle::all nothing reads the frames.
    const sim::RenderedFrame img =
        perceive_pose ? renderer.render(T_w_c, T_w_c_prev, sim::mixSeed(cfg.seed, k)) : sim::RenderedFrame();
    if (perceive_pose) result.cost.render_ms += msSince(t_render);

    // ---- the device from here: frame in ... command out ----
    const double t_in = cpuMs();
    for (const auto& s : batch) imu_log.push_back(s);
    const int64_t t_ns = rgbdvio::secondsToNs(t);
    DevicePose r;  // what the device knows of its pose: the estimator's, or the truth
    if (perceive_pose) {
      for (const auto& s : batch) estimator.addImu(s);
      rgbdvio::RgbdFrame frame;
      frame.t_ns = t_ns;
      frame.image = img.color;
      frame.depth = img.depth_m;
      const rgbdvio::EstimatorResult e = estimator.addFrame(frame);
      const double est_ms = msSince(t_in);
      // The estimator's own (wall) timing splits its CPU time into front end and the rest.
      const double front_share =
          e.timing.total_ms > 0.0 ? std::min(1.0, e.timing.frontend_ms / e.timing.total_ms) : 1.0;
      result.cost.frontend_ms += front_share * est_ms;
      result.cost.window_ms += (1.0 - front_share) * est_ms;
      r = {e.has_pose, e.state.T_w_b(), e.state.v_w_b, e.status};
    } else {
      r = {true, T_w_b_true, spline.velocityWorld(t), rgbdvio::EstimatorStatus::ok};
    }
    ++result.cost.frames;
    if (had_pose && !r.has_pose) {
      if (o.policy.keep_target_across_reset) {
        guidance.widenMemory(o.policy.reset_sigma_m);
      } else {
        guidance.forget();
      }
      ++result.estimator_resets;
    }
    had_pose = r.has_pose;
    estimator_status = r.status;
    last_hand_distance = (T_w_c.translation() - bowl).norm();
    if (r.has_pose) {
      if (result.init_time_s < 0.0) result.init_time_s = t - dk;
      if (!align) align = T_w_b_true * r.T_w_b.inverse();
      last_est = r.T_w_b;
      have_est = true;
      estimated.push_back({t_ns, r.T_w_b, r.v_w_b});
    }
    const double sigma = pose_sigma.update(t_ns, r.status);
    const SafetyState s = safety.update(t_ns, r.status, sigma);

    if (k % static_cast<size_t>(o.detect_every) == 0) {
      const double t_det = cpuMs();
      std::vector<Detection> dets;
      if (perceive_target) {
        dets = detector->detect(img.color, t_ns);
        result.cost.detector_ms += msSince(t_det);
        ++result.cost.detector_frames;
      }
      const Visibility vis = perceive_pose ? bowlVisibility(img.primitive, bowl_index, min_visible_pixels) : Visibility();
      if (!perceive_target && r.has_pose && (vis.visible || !perceive_pose)) {
        // A perfect detector and range sensor: the bowl where it is relative to the device, in
        // the device's frame, while it is in view (always with the true pose).
        guidance.remember(t_ns, r.T_w_b * (T_w_b_true.inverse() * bowl));
      }
      bool on_bowl = false;
      for (const auto& d : dets) {
        if (d.class_id != o.target_class_id) continue;
        const cv::Rect2f vb(vis.box);
        const bool hit = vis.visible && (d.box & vb).area() > 0.3f * std::min(d.box.area(), vb.area());
        on_bowl |= hit;
        if (!hit) ++result.detector_false_boxes;
      }
      if (vis.visible && perceive_target) {
        const double range = (T_w_c.translation() - bowl).norm();
        const int bin = range < 1.5 ? 0 : (range < 3.0 ? 1 : 2);
        ++result.detector_frames_bowl_visible;
        ++result.visible_by_range[bin];
        if (on_bowl) {
          ++result.detector_frames_bowl_detected;
          ++result.detected_by_range[bin];
        }
      }

      const double t_guid = cpuMs();
      ++result.cost.guidance_frames;
      GuidanceOutput g;
      g.t_ns = t_ns;
      if (r.has_pose) g = guidance.update(t_ns, r.T_w_b, dets, img.depth_m);
      // A reach can take the hand within the depth's minimum range before the next command goes
      // out: the pull back when tracking is lost there needs the distance of the last pose.
      if (r.has_pose && g.range_known) last_range_m = g.p_h.norm();
      if (t_search0 >= 0.0) ++result.frames_case[static_cast<int>(g.target_case)];
      const double hand_to_bowl = (T_w_c.translation() - bowl).norm();
      std::optional<DeviceCommand> c = scheduler->update(g, s);
      if (c) {
        const Eigen::Matrix3d R_w_h =
            r.has_pose ? Eigen::Matrix3d(r.T_w_b.rotation() * T_b_c.rotation() * go.T_h_c.inverse().rotation())
                       : Eigen::Matrix3d::Identity();
        PolicyContext ctx;
        ctx.walking = r.has_pose && r.v_w_b.head<2>().norm() > o.policy.walking_speed_m_s;
        ctx.said_near = said_near;
        ctx.last_range_m = last_range_m;
        ctx.reached_distance_m = go.reached_distance_m;
        ctx.saying_near = t < near_said_at_s;
        ctx.commands_within_radius = commands_within_radius;
        const bool still = !r.has_pose || r.v_w_b.norm() < o.policy.walking_speed_m_s;
        ctx.reaching = t < reach_said_at_s + o.policy.reach_settle_s ||
                       (!still && t < reach_said_at_s + o.policy.reach_settle_max_s);
        ctx.still = !r.has_pose || r.v_w_b.norm() < o.policy.flow_still_m_s;
        // One pattern per correction: the running lateral pattern is not repeated.
        const bool send = flow ? flow->update(t, R_w_h, ctx, o.target_label, &*c)
                               : applyDevicePolicy(o.policy, R_w_h, ctx, o.target_label, &*c) &&
                                     !repeatsHeldPattern(o.policy, *c, held_motors, held_until_s, t);
        if (send && c->has_haptic) {
          held_motors = lateralPatternOf(*c);
          held_until_s = t + 1e-3 * c->haptic.duration_ms;
        }
        if (!send) c.reset();
      }
      if (c) {
        std::string bytes;
        const uint32_t now_ms = static_cast<uint32_t>(std::llround(t * 1000.0));
        if (c->has_haptic) bytes = hex(haptics.send(c->haptic));
        unit.poll(now_ms);
        result.cost.guidance_ms += msSince(t_guid);
        result.cost.latency_ms.push_back(msSince(t_in));
        if (t_search0 >= 0.0) {
          ++result.commands;
          if (c->paused) ++result.paused_commands;
          // The user feels what the virtual unit decoded, and hears the sentence.
          if (unit.framesAccepted() != last_accepted) {
            user->feel(t - t_search0, unit.patternMotors(), unit.patternDurationMs() * 1e-3);
          }
          if (!c->text.empty()) user->hear(t - t_search0, c->text);  // a command may be vibration only
          // What the device last told about the range (DevicePolicyOptions::aim_before_reach).
          if (const auto d = ContinuousUser::spokenDistance(c->text)) {
            const bool near_now = *d <= o.policy.near_m;
            if (o.policy.aim_by_axes && near_now && !said_near && !c->paused &&
                c->guidance.kind == CommandKind::forward) {
              reach_said_at_s = t + speakingSeconds(c->text);
            }
            if (o.policy.near_spoken_first && near_now && !said_near && !c->paused) {
              near_said_at_s = t + speakingSeconds(c->text);
            }
            said_near = near_now;
          }
          if (c->text.find("far away") != std::string::npos) said_near = false;
          // A pull back moves the hand away by its step (the range of the last pose is kept above).
          if (c->paused && c->has_haptic && (c->haptic.motors & motor::kBackward)) {
            last_range_m += o.policy.lost_back_step_m;
          }
          if (!c->paused) {
            const bool within = c->guidance.range_known && c->guidance.p_h.norm() <= go.reached_distance_m;
            commands_within_radius = within ? commands_within_radius + 1 : 0;
          }
        }
        last_accepted = unit.framesAccepted();
        if (log != nullptr && t_search0 >= 0.0) {
          *log << "closed loop, seed " << seed << ": " << std::fixed << std::setprecision(2) << t - t_search0 << " s \""
               << c->text << "\" " << motorMaskToString(c->has_haptic ? c->haptic.motors : 0) << ' '
               << (c->has_haptic ? c->haptic.duration_ms : 0) << " ms, hand " << hand_to_bowl << " m from the bowl ("
               << T_w_c.translation().z() - bowl.z() << " m above it, pitch "
               << std::asin(std::clamp((T_w_c.rotation() * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)) / kDeg
               << " deg; device: " << c->guidance.p_h.norm() << " m, " << toString(c->guidance.target_case) << ")";
          if (guidance.memory() && align) {
            // The memory's error, split into the horizontal direction from the hand to the bowl
            // (negative: on the hand's side), the horizontal across it and the vertical.
            const Eigen::Vector3d e = (*align) * guidance.memory()->p_w - bowl;
            Eigen::Vector3d u = bowl - T_w_c.translation();
            u.z() = 0.0;
            u = u.norm() > 1e-6 ? Eigen::Vector3d(u.normalized()) : Eigen::Vector3d::UnitX();
            const Eigen::Vector3d across(-u.y(), u.x(), 0.0);
            *log << ", stored bowl " << e.norm() << " m off (along " << e.dot(u) << ", across " << e.dot(across)
                 << ", up " << e.z() << ")";
          }
          *log << '\n' << std::defaultfloat << std::setprecision(6);
        }
        if (commands_out != nullptr) {
          commands_out->push_back({t_search0 >= 0.0 ? t - t_search0 : t - dk - 1000.0, c->text, c->haptic.motors,
                                   c->haptic.duration_ms, bytes, hand_to_bowl,
                                   c->guidance.range_known ? c->guidance.p_h.norm() : -1.0});
        }
      } else {
        result.cost.guidance_ms += msSince(t_guid);
      }
    }

    if (t_search0 >= 0.0) {
      const double d = (T_w_c.translation() - bowl).norm();
      const double ts = t - t_search0;
      if (result.time_within_reach_s < 0.0 && d <= o.user.arm_reach_m) result.time_within_reach_s = ts;
      const double speed = (T_w_c.translation() - T_w_c_prev.translation()).norm() / frame_period;
      const double rate_deg = T_w_c_prev.rotation().angularDistance(T_w_c.rotation()) / kDeg / frame_period;
      phases.update(ts, (user->hand().body_xy - body_start).norm(), d, speed, rate_deg);
      for (int p = 0; p < kSearchPhases; ++p) {
        result.phase_s[p] = phases.seconds()[p];
        result.phase_idle_s[p] = phases.idleSeconds()[p];
      }
      result.final_distance_m = d;
      if (d <= o.user.grasp_radius_m) {
        result.success = true;
        result.time_s = ts;
        break;
      }
    }
    if (have_est && align) {
      result.final_pose_error_m = ((*align) * last_est.translation() - T_w_b_true.translation()).norm();
    }
  }
  if (!result.success) result.time_s = o.time_limit_s;
  if (log != nullptr) {
    *log << "closed loop, seed " << seed << ": " << (result.success ? "reached" : "failed") << " at " << result.time_s
         << " s of search, final distance " << result.final_distance_m << " m\n";
  }
  if (user) result.misreadings = user->misreadings();
  result.haptic_frames_sent = haptics.framesSent();
  result.haptic_frames_accepted = unit.framesAccepted();

  if (!record_dir.empty()) {
    namespace fs = std::filesystem;
    const sim::Se3Spline full(dk, dk, ctrl_q, ctrl_p);
    sim::SimConfig rc = cfg;
    rc.sequence.show_progress = false;
    rc.sequence.render_threads = 1;
    rc.sequence.duration_s = imu_log.empty() ? 0.0 : imu_log.back().t_ns * 1e-9 - dk;
    sim::SequenceSource src;
    src.spline_w_b = &full;
    src.description = "wroma_trial --closed-loop, seed " + std::to_string(seed);
    src.has_target = true;
    src.target = scene.target();
    const sim::SceneFrameRenderer fr(renderer);
    sim::writeSequence(record_dir, rc, src, fr, nullptr);
    // The IMU the estimator saw (the writer draws its own noise), and what the device did.
    rgbdvio::writeEurocImuCsv((fs::path(record_dir) / "imu0/data.csv").string(), imu_log);
    rgbdvio::writeTumTrajectory((fs::path(record_dir) / "estimated.tum").string(), estimated);
    std::ofstream f(fs::path(record_dir) / "trial.csv");
    if (!f) throw rgbdvio::DataError("cannot write " + record_dir + "/trial.csv");
    f << "# seed " << seed << ", bowl centre " << bowl.transpose() << " (world), search from "
      << (t_search0 >= 0.0 ? t_search0 : -1.0) << " s, success " << result.success << ", time " << result.time_s
      << " s\n";
    f << "t_search_s,text,motors,duration_ms,frame,true_distance_m,device_distance_m\n";
    if (commands_out != nullptr) {
      for (const auto& c : *commands_out) {
        f << c.t_s << ",\"" << c.text << "\"," << motorMaskToString(c.motors) << ',' << c.duration_ms << ','
          << c.frame_hex << ',' << c.true_distance_m << ',' << c.device_distance_m << '\n';
      }
    }
    std::ofstream b(fs::path(record_dir) / "bowl.txt");
    b << bowl.x() << ',' << bowl.y() << ',' << bowl.z() << '\n';
  }
  return result;
}

}  // namespace wroma
