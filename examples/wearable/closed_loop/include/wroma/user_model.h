// The simulated W-ROMA user of the closed-loop trial: a blindfolded person who feels the six
// motors and hears the sentences, and moves continuously. Each vibration onset is felt after a
// reaction time (and sometimes read as a neighbouring motor); while the felt motor runs the
// person turns, tilts, walks or shifts the hand; a spoken distance within arm's reach starts a
// minimum-jerk reach (Flash & Hogan 1985). The sources of the parameters are in docs/wearable.md.
#pragma once

#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>

namespace wroma {

/// Parameters of the continuous user (SI units; angles in degrees where named so). The
/// defaults are the values docs/wearable.md cites; `validate()` throws rgbdvio::ConfigError.
struct ContinuousUserOptions {
  /// Reaction time from a vibration's onset (or end, or the end of a sentence) to the change
  /// of movement: normal, clamped below at reaction_min_s.
  double reaction_mean_s = 0.40;
  double reaction_sd_s = 0.10;
  double reaction_min_s = 0.15;
  /// Walking without sight, and how fast a walk starts and stops.
  double walk_speed_m_s = 0.70;
  double walk_accel_m_s2 = 1.0;
  double walk_heading_sd_deg = 5.0;  ///< heading error of each walking bout
  /// Turning on the spot / aiming the device sideways (yaw) and tilting it (pitch).
  double turn_rate_deg_s = 60.0;
  double tilt_rate_deg_s = 30.0;
  /// Hand shift while a lateral motor runs and the target is within reach.
  double hand_speed_m_s = 0.10;
  /// Time constant of the first-order rise and fall of turning and hand-shift rates.
  double rate_time_constant_s = 0.15;
  /// Minimum-jerk reach duration T = reach_time_base_s + reach_time_per_m·D for distance D.
  double reach_time_base_s = 0.5;
  double reach_time_per_m = 1.0;
  double reach_magnitude_sd = 0.15;  ///< relative error of a reach's length
  /// A felt vibration is taken as the neighbouring motor (a lateral motor 90° away).
  double misread_probability = 0.10;
  double arm_reach_m = 0.70;       ///< spoken distances up to this are reached for; farther ones walked
  double stop_short_m = 0.35;      ///< a walk towards a spoken distance D stops at D − this
  double speech_rate_wpm = 160.0;  ///< the device's speech rate (EspeakOptions::rate_wpm)
  double grasp_radius_m = 0.10;    ///< hand within this of the object's centre: success
  void validate() const;
};

/// Minimum-jerk position profile (Flash & Hogan 1985) for τ = t/T ∈ [0, 1]:
/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (0 → 1, zero velocity and acceleration at both ends).
double minimumJerk(double tau);
/// ds/dτ = 30τ² − 60τ³ + 30τ⁴ (peak 1.875 at τ = ½).
double minimumJerkRate(double tau);

/// What the user perceives from the device at one instant.
struct UserPercept {
  double t_s = 0.0;
  uint8_t motors = 0;  ///< the motors felt (after misreading)
};

/// The true device (hand) pose the user produces: camera at p, looking along yaw (about +z
/// from +x) and pitch (up positive); camera x to the right, y down.
struct HandState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  double pitch = 0.0;
  Eigen::Vector2d body_xy = Eigen::Vector2d::Zero();  ///< where the person stands
};
/// The camera pose T_w_c of a hand state.
rgbdvio::Transform cameraPoseOf(const HandState& hand);

class ContinuousUser {
 public:
  ContinuousUser(const ContinuousUserOptions& options, const HandState& start, uint64_t seed);

  /// A vibration pattern started at `t_on_s` with `motors` for `duration_s` (0 = stop). It
  /// replaces the pattern running at t_on_s, as the motor unit does: that one never ends on its
  /// own, so with the same motors the vibration is felt as one.
  void feel(double t_on_s, uint8_t motors, double duration_s);
  /// A sentence that started at `t_s`.
  void hear(double t_s, const std::string& sentence);
  /// Moves the person from the current time to t_s (steps of at most 5 ms).
  void advanceTo(double t_s);

  const HandState& hand() const { return hand_; }
  double time() const { return t_; }
  /// Reaction times drawn so far (for tests of their distribution).
  const std::deque<double>& reactionTimes() const { return reaction_log_; }
  int misreadings() const { return misreadings_; }
  int reachesStarted() const { return reaches_; }

  /// The distance in metres a sentence names ("forward, 1.2 metres"), if any.
  static std::optional<double> spokenDistance(const std::string& sentence);
  /// The motors of a spoken direction ("move up left" → up+left), 0 when none.
  static uint8_t spokenMotors(const std::string& sentence);

 private:
  struct Stimulus {
    double t_s;  ///< when it takes effect (after the reaction time)
    int kind;    ///< 0 motors, 1 sentence, 2 the end of a vibration
    uint8_t motors;
    std::string sentence;
    double stops_s = 0.0;  ///< kind 2: when the vibration stops at the motors
  };
  void step(double dt);
  void apply(const Stimulus& s);
  double reactionTime();
  uint8_t misread(uint8_t motors);
  void startWalk(double distance_m);
  void startReach(const Eigen::Vector3d& displacement);

  ContinuousUserOptions o_;
  HandState hand_;
  double t_ = 0.0;
  std::mt19937_64 rng_;
  std::deque<Stimulus> pending_;  ///< sorted by t_s
  std::deque<double> reaction_log_;
  int misreadings_ = 0;
  int reaches_ = 0;

  // What the person is doing.
  uint8_t felt_motors_ = 0;
  uint8_t spoken_motors_ = 0;  ///< a spoken direction, followed until spoken_until_s_
  double spoken_until_s_ = -1.0;
  double last_felt_s_ = -1e9;      ///< the last vibration onset felt
  double last_sentence_s_ = -1e9;  ///< the last sentence understood
  bool hold_still_ = false;        ///< "tracking lost": wait
  bool scanning_ = false;          ///< "searching, scan slowly"
  bool near_ = false;              ///< the last spoken distance was within reach
  bool groping_ = false;           ///< "reached": feel around the spot
  std::optional<double> last_distance_m_;
  double yaw_rate_ = 0.0, pitch_rate_ = 0.0;                 ///< rad/s, smoothed
  Eigen::Vector3d hand_velocity_ = Eigen::Vector3d::Zero();  ///< lateral hand shift, smoothed
  // Walking: remaining distance, current speed, heading.
  double walk_left_m_ = 0.0;
  double walk_speed_ = 0.0;
  double walk_heading_ = 0.0;
  bool walk_while_felt_ = false;  ///< walk as long as the forward motor is felt
  // A reach in progress (minimum jerk).
  bool reaching_ = false;
  double reach_t0_ = 0.0, reach_T_ = 1.0;
  Eigen::Vector3d reach_from_ = Eigen::Vector3d::Zero(), reach_to_ = Eigen::Vector3d::Zero();
  double turn_left_rad_ = 0.0;  ///< a turn round ("backward" far away) still to make
};

}  // namespace wroma
