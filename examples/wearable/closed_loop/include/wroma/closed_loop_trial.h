// The paper's Table II trial with the whole device in the loop: the simulated user (user_model.h)
// moves the device; the simulator renders its colour and depth frames at 30 Hz along that motion
// with the IMU synthesized from it; rgbdvio estimates the pose; NanoDet looks for the bowl in
// the renders; guidance, safety gate and scheduler make the commands, which reach six virtual
// motors as framed bytes through the Arduino sketch's C decoder; the user feels them and hears
// the sentences. docs/wearable.md describes the model and gives the figures.
#pragma once

#include <wroma/command_scheduler.h>
#include <wroma/guidance.h>
#include <wroma/safety.h>
#include <wroma/user_model.h>

#include <Eigen/Core>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace wroma {

/// What the device does with the guidance (paper: one command every 2 s, a 1 s pattern, one
/// direction at a time, speech and vibration together). Only the device's side: the user model
/// is the same whatever is chosen here.
struct DevicePolicyOptions {
  double period_s = 2.0;       ///< seconds between commands
  uint16_t pattern_ms = 1000;  ///< vibration length (the longest one when proportional)
  /// Pattern length proportional to the error: beyond arm's reach the angle off the view axis
  /// over proportional_deg_per_s (how fast a person is expected to turn), within it the lateral
  /// offset over proportional_m_per_s; between proportional_min_ms and pattern_ms.
  bool proportional = false;
  double proportional_deg_per_s = 60.0;
  double proportional_m_per_s = 0.10;
  uint16_t proportional_min_ms = 100;
  /// A lateral correction within combined_max_deg of the view axis goes out together with the
  /// forward motor (walk or reach and correct at once) instead of stopping the approach.
  bool combined = false;
  double combined_max_deg = 20.0;
  /// Beyond arm's reach the commands are spoken only (no vibration); haptics start within
  /// haptic_within_m of the target (the reach).
  bool speech_for_approach = false;
  double haptic_within_m = 1.0;
  /// Every sentence with a known range ends with the distance ("move left, 0.6 metres").
  bool say_distance = false;
  double near_m = 0.7;  ///< the device's idea of arm's reach (for proportional and combined)
  /// Beyond near_m a spoken "forward, D metres" gives the horizontal distance (what is to be
  /// walked; the estimator knows gravity) instead of Z_h, which overstates it when the target
  /// is below the hand.
  bool walk_horizontal = false;
  /// One pattern per correction: with `proportional`, a lateral pattern lasts the whole
  /// correction (up to hold_max_ms instead of pattern_ms), and a command that would repeat the
  /// running lateral pattern (same motors) is not sent, neither vibration nor sentence; a
  /// different command replaces it at once. hold_settle_s extends the hold past the pattern's
  /// end: the user stops a reaction time after it, so a pose read at its end still moves, and
  /// the same correction again would overshoot.
  bool hold = false;
  uint16_t hold_max_ms = 4000;
  double hold_settle_s = 0.0;
  /// A target within behind_lateral_within_m behind the device's image plane (Z_h <= 0) but
  /// mostly to the side or below (the hand has passed over it) gets the lateral direction
  /// towards it instead of "backward" (which far away means "turn round").
  bool behind_as_lateral = false;
  double behind_lateral_within_m = 1.0;
  /// No new walking distance ("forward, D metres", or the forward part of a combined command)
  /// while the estimator's horizontal speed is above walking_speed_m_s: the user is still
  /// walking the previous one, and a sentence takes seconds to say.
  bool no_walk_while_walking = false;
  double walking_speed_m_s = 0.2;
  /// Aim before the reach: within aim_within_m of the target and more than aim_min_deg off the
  /// device's axis, as long as the device has not yet said a distance within near_m, a lateral
  /// command has no distance and no forward part (the user, who knows the target is not yet
  /// within reach, turns and tilts the device instead of shifting the hand), and the pattern
  /// lasts the angle over the sector's rate (proportional_deg_per_s sideways,
  /// proportional_tilt_deg_per_s up and down). The reach is then along an axis that points at
  /// the target.
  bool aim_before_reach = false;
  double aim_within_m = 1.3;
  double aim_min_deg = 20.0;
  double proportional_tilt_deg_per_s = 30.0;
  /// With aim_before_reach: no aiming when pointing the device's axis at the target would need
  /// a pitch below −aim_max_pitch_deg (the target nearly straight below the hand, beyond what a
  /// wrist tilts); the hand is shifted then, as without aim_before_reach. 90: no limit.
  double aim_max_pitch_deg = 90.0;
  /// Combined commands only beyond near_m. Within reach the forward part of a combined command
  /// is a reach along the device's axis, up to combined_max_deg off the target, which carries the
  /// hand past it; there the lateral correction goes out alone.
  bool combined_far_only = false;
  /// Within near_m, as long as the device has not said a distance within reach, "backward" is
  /// spoken with its distance and not vibrated: a user who last heard a distance beyond reach
  /// takes the backward motor as "turn round". Once the distance within reach has been said, the
  /// backward motor pulls the hand back.
  bool backward_near_spoken = false;
  /// Within near_m, as long as the device has not said a distance within reach, a guided command
  /// (lateral, forward or backward) stops the motors and says its distance ("move down, 0.6
  /// metres"); the vibrations follow once it has been said. A user who last heard a distance
  /// beyond reach reads a lateral motor as "aim" (tilt), the forward motor as "walk" and the
  /// backward one as "turn round"; the vibration is felt a reaction time after its onset, the
  /// sentence only once said. No guided command goes out while that sentence is being said
  /// (PolicyContext::saying_near). Generalizes backward_near_spoken.
  bool near_spoken_first = false;
  /// Tracking lost with the device's last distance to the target within lost_back_within_m: the
  /// pause also runs the backward motor, so that the user pulls the hand back out of the depth
  /// sensor's minimum range (where the estimator cannot initialize) instead of holding still.
  /// Each pull counts as lost_back_step_m; no more pulls beyond lost_back_within_m.
  bool lost_pull_back = false;
  double lost_back_within_m = 0.4;
  double lost_back_step_m = 0.10;
  /// "reached" only when the device's distance is within reached_distance_m − the target's σ
  /// (GuidanceOutput::target_sigma_m), at least reached_min_m; otherwise the command for the point
  /// (a short reach or a shift), so that an uncertain memory is not called reached at its edge.
  /// With reached_after_commands > 0: once that many guided commands in a row were made within
  /// reached_distance_m, "reached" is said within that radius whatever the margin. The memory
  /// cannot guide more finely than its error; the user then feels around the spot.
  bool reached_margin = false;
  double reached_min_m = 0.04;
  int reached_after_commands = 0;
  /// Beyond heading_beyond_m (the device's distance to a target of known range) the command
  /// steers by the horizontal bearing alone, the direction a walk takes: the device's pitch
  /// does not change where the user walks, so no "up" or "down" goes out there, and a target
  /// behind the hand is turned to ("move left" or "right", the shorter way) instead of "move
  /// backward", which the user reads as a half turn to either side. Within heading_dead_deg of
  /// the heading: "walk forward", the forward motor for as long as the walk to heading_beyond_m
  /// takes at heading_walk_m_per_s (at most pattern_ms, or hold_max_ms with `hold`; each
  /// command replaces the running pattern, so the user walks on without a break). The walk
  /// then ends where the aim begins, not a spoken distance short of the target, which leaves
  /// the hand above it; no distance is said with a forward motor.
  /// Otherwise left or right, with the forward motor as well within combined_max_deg when
  /// `combined`, a pattern of the bearing over proportional_deg_per_s when `proportional`, and
  /// the distance in the sentence when `say_distance`.
  bool steer_by_heading = false;
  double heading_beyond_m = 1.5;
  double heading_dead_deg = 10.0;
  double heading_walk_m_per_s = 0.7;
  /// With steer_by_heading: tilt while walking. Once the rest of the walk to heading_beyond_m
  /// takes no longer than the tilt that the aim would ask for there (the elevation of the target
  /// from heading_beyond_m away, less the device's pitch, over proportional_tilt_deg_per_s, when
  /// beyond aim_axes_dead_deg), "walk forward" goes out with the up or down motor as well, for
  /// as long as that tilt takes: the walk and the tilt end together, and the aim finds the
  /// device tilted.
  bool pre_tilt = false;
  /// With steer_by_heading: "walk forward" says the walk's length ("walk forward, 2.8 metres",
  /// the device's distance less heading_beyond_m) when the user is not walking yet and that
  /// length is at least walk_spoken_min_m (shorter ones would be heard as a reach). A walk to a
  /// spoken distance goes on through the turns the yaw corrections ask for; a walk that only
  /// follows the forward motor stops when a correction's pattern replaces it and ends.
  bool walk_spoken = false;
  double walk_spoken_min_m = 1.0;
  /// On an estimator reset, keep the stored target with reset_sigma_m more uncertainty
  /// (Guidance::widenMemory) instead of forgetting it: the estimator's new session continues
  /// the output frame from the IMU's dead reckoning, so the target stays where it was, up to
  /// that error. Off: forgotten, to be found again.
  bool keep_target_across_reset = false;
  double reset_sigma_m = 0.10;
  /// Within heading_beyond_m, until a distance within near_m has been said: aim the device's
  /// axis at the target one axis at a time, then reach along it. First the heading
  /// (left or right, a pattern of the bearing over proportional_deg_per_s), then the pitch (up
  /// or down, the elevation error over proportional_tilt_deg_per_s), each only beyond
  /// aim_axes_dead_deg; the sentences name no distance within near_m, so the user, who last
  /// heard one beyond reach, turns and tilts the device instead of shifting the hand. Once the
  /// axis points at the target: "forward, D metres", a reach along it, of the distance within
  /// near_m and of near_m beyond it (the user steps after the hand; the rest is reached after
  /// it). A target more than aim_max_pitch_deg below the hand cannot be aimed at: the other
  /// options decide then. After the reach is asked for, no guided command goes out until its
  /// sentence has been said, reach_settle_s more have passed and the hand is still (below
  /// walking_speed_m_s by the estimator), at most reach_settle_max_s after the sentence: a
  /// command from the pose before the reach would undo it.
  bool aim_by_axes = false;
  double aim_axes_dead_deg = 8.0;
  double reach_settle_s = 0.6;
  double reach_settle_max_s = 3.0;
  /// The flow dialogue (FlowDialogue): a few long commands instead of a correction every
  /// period. One turn towards the target, then one spoken walk ("forward, D metres") timed to be
  /// understood as the turn ends and sized to stop the hand flow_end_m (horizontally) from the
  /// target; turns only when the bearing is off by more than flow_walk_dead_deg while walking,
  /// and a tilt to the elevation the target will have at the walk's end; one spoken reach of the
  /// distance times flow_overshoot (at most near_m, and not deeper than flow_reach_below_m under
  /// the target) along the axis, said to be understood as the walk ends when the axis will point
  /// at the target from there (flow_reach_on_walk), else after the walk and a turn and a tilt
  /// beyond flow_aim_dead_deg; within reach, hand shifts (and a short reach) for what is left.
  /// The next command goes out as soon as the previous one is expected to have been carried out
  /// (pattern or sentence, flow_reaction_s, flow_settle_s), not at a fixed period (the scheduler
  /// offers a command every period_s; the preset: every guidance frame).
  bool flow = false;
  double flow_end_m = 0.45;          ///< horizontal hand-to-target distance where the walk ends
  double flow_stop_short_m = 0.35;   ///< how far short of a spoken walking distance the user stops
  double flow_walk_dead_deg = 6.0;   ///< while walking: a turn only beyond this bearing
  double flow_walk_turn_min_m = 1.0;  ///< ... and only while the target is farther than this
  double flow_aim_dead_deg = 12.0;   ///< at the walk's end: a turn or a tilt only beyond this
  double flow_overshoot = 1.1;       ///< the spoken reach is the distance times this (at most near_m)
  double flow_reaction_s = 0.4;      ///< the reaction time the device allows the user
  double flow_settle_s = 0.3;        ///< after a movement's expected end, before the next command
  double flow_lateral_dead_m = 0.04;  ///< within reach: a hand shift only beyond this offset
  double flow_walk_lead_s = 0.5;     ///< the walk is understood this long before the turn ends
  double flow_walk_accel_m_s2 = 1.0;  ///< how fast the user starts and stops a walk (its expected end)
  /// The reach is said during the walk, to be understood as the walk ends, when the axis will
  /// point at the target from there (off: said once the walk has ended and the axis is aimed).
  bool flow_reach_on_walk = true;
  double flow_reach_below_m = 0.03;  ///< a reach pitched down ends no lower than this under the target
  double flow_still_m_s = 0.05;      ///< after a reach the next command waits for the hand below this speed
  void validate() const;
};

/// What the device knows of the dialogue so far (the trial's state, for applyDevicePolicy).
struct PolicyContext {
  bool walking = false;              ///< the estimator's horizontal speed says the user walks
  bool said_near = false;            ///< the last distance the device said was within near_m
  double last_range_m = -1.0;        ///< the device's last known distance to the target (-1: none)
  double reached_distance_m = 0.10;  ///< the guidance's "reached" radius (GuidanceOptions::reached_distance_m)
  bool saying_near = false;          ///< the first distance within reach is still being said (near_spoken_first)
  bool reaching = false;             ///< an aimed reach was asked for and the hand has not come to rest (aim_by_axes)
  int commands_within_radius = 0;    ///< guided commands in a row made within reached_distance_m (reached_after_commands)
  bool still = true;                 ///< the estimator's speed is below flow_still_m_s (flow)
};

/// The policy applied to a scheduler's command: `R_w_h` the hand frame's rotation in the world
/// (gravity along −z), `walking` whether the estimator's horizontal speed says the user walks,
/// `label` the target's name. Returns false when the command is not to be sent (the hold of a
/// running pattern is the trial's, not this function's).
/// `said_near`: the last distance the device said was within policy.near_m.
bool applyDevicePolicy(const DevicePolicyOptions& policy, const Eigen::Matrix3d& R_w_h, bool walking,
                       const std::string& label, DeviceCommand* command, bool said_near = false);
/// The same with the whole dialogue state (lost_pull_back needs the last distance).
bool applyDevicePolicy(const DevicePolicyOptions& policy, const Eigen::Matrix3d& R_w_h, const PolicyContext& context,
                       const std::string& label, DeviceCommand* command);

/// DevicePolicyOptions::hold: whether `command` repeats the lateral pattern `held_motors` that
/// runs until held_until_s (and settles hold_settle_s more) at time t_s, and is not to be sent.
bool repeatsHeldPattern(const DevicePolicyOptions& policy, const DeviceCommand& command, uint8_t held_motors,
                        double held_until_s, double t_s);
/// The lateral pattern a sent command starts (its motors), 0 when it starts none.
uint8_t lateralPatternOf(const DeviceCommand& command);

/// DevicePolicyOptions::flow: the device's side of the flow dialogue. Its state is the
/// dialogue so far (what was said, when the user is expected to be done with it); one instance
/// per search. Paused commands (safety) and commands without a known range go through
/// applyDevicePolicy.
class FlowDialogue {
 public:
  enum class Stage { orient, walk, aim, near };
  explicit FlowDialogue(const DevicePolicyOptions& policy);
  /// The scheduler's command at t_s (seconds, any clock that does not go back): `R_w_h` the hand
  /// frame's rotation in the world (gravity along −z), `walking` whether the estimator's
  /// horizontal speed says the user walks. Rewrites *command; false when nothing is to be sent.
  /// `context.walking` and `context.still` say what the estimator's velocity shows.
  bool update(double t_s, const Eigen::Matrix3d& R_w_h, const PolicyContext& context, const std::string& label,
              DeviceCommand* command);
  Stage stage() const { return stage_; }
  /// No guided command before this time: the user is still carrying out the last one.
  double busyUntil() const { return busy_until_s_; }
  /// When the walk that was said is expected to end (-1: none said).
  double walkEndsAt() const { return walk_ends_s_; }

 private:
  /// A turn (left/right, at proportional_deg_per_s) or a tilt (up/down, at
  /// proportional_tilt_deg_per_s) of angle_deg; busy until it is expected to be done.
  void turnOrTilt(double t_s, double angle_deg, bool turn, DeviceCommand* c);
  /// A spoken reach along the axis of `distance_m` (at most near_m), with `lateral` motors for a
  /// hand shift of `shift_s` before it (0: none); busy until it is done and the hand is still.
  void reach(double t_s, double distance_m, uint8_t lateral, double shift_s, DeviceCommand* c);
  DevicePolicyOptions p_;
  Stage stage_ = Stage::orient;
  double busy_until_s_ = -1e9;
  double still_by_s_ = -1e9;  ///< after a reach: wait for the hand to be still until this time
  double walk_at_s_ = -1.0;   ///< orient: when the walk's sentence is to go out (after the turn)
  double walk_ends_s_ = -1.0;
  bool walked_ = false;       ///< the estimator has seen the walk
  bool paused_ = false;       ///< the last command was a pause (safety)
};

/// What the trial gives the device's guidance in place of its own perception. A measurement,
/// not a device: it splits a trial's time into what perception costs and what the policy and
/// the user take when the device knows what the simulator knows.
enum class PerceptionOracle {
  none,    ///< the device: rgbdvio's pose, NanoDet's box and the depth patch
  target,  ///< a perfect detector and range sensor: while the bowl is in view its true centre relative to
           ///< the device is stored, through the estimator's pose (NanoDet does not run)
  all,     ///< as `target`, and the true pose, velocity and status (nothing is rendered or estimated)
};
const char* toString(PerceptionOracle oracle);
/// "none", "target" or "all"; throws rgbdvio::ConfigError naming the choices otherwise.
PerceptionOracle perceptionOracleFromString(const std::string& name);

struct ClosedLoopOptions {
  double time_limit_s = 120.0;
  /// Paper VI.B: the subject stands 1.2 m in front of the bowl moving the device slowly, is
  /// escorted to a start point 3–6 m away and left looking away from the bowl.
  double show_distance_m = 1.2;
  double show_duration_s = 3.0;
  double start_distance_min_m = 3.0;
  double start_distance_max_m = 6.0;
  double start_min_off_axis_deg = 60.0;
  double escort_path_factor = 1.5;
  double escort_speed_m_s = 0.6;
  double hand_height_m = 1.1;
  /// The body motion is a cubic B-spline whose control points are the user's poses every
  /// knot_interval_s; IMU and frames are sampled from it.
  double knot_interval_s = 0.02;
  /// NanoDet runs on every detect_every-th frame (1: all 30 Hz frames).
  int detect_every = 3;
  /// The bowl's look (rgbdvio::sim::SceneOptions::bowl_finish): a glazed ceramic bowl, or the
  /// simulator's default photograph texture ("coffee"), which NanoDet takes for fruit from some
  /// sides.
  bool glazed_bowl = true;
  std::string model_path;    ///< empty: the installed nanodet.onnx
  int target_class_id = 45;  ///< COCO bowl
  std::string target_label = "bowl";
  float detector_score = 0.35f;
  GuidanceOptions guidance;  ///< class, label and depth range are set from the fields above
  SafetyOptions safety;
  DevicePolicyOptions policy;
  ContinuousUserOptions user;
  PerceptionOracle oracle = PerceptionOracle::none;
  /// "name=value" settings of the device's estimator over its defaults, as rgbdvio_run's --set
  /// (rgbdvio::setEstimatorOptionAssignment; docs/options.md).
  std::vector<std::string> estimator_settings;
  void validate() const;
};

/// The device policies of docs/wearable.md by name: "paper" (a command every 2 s, a 1 s pattern,
/// one direction at a time), "better", "reach", "aim", "near", "steer", "flow"; each replaces `o->policy`
/// and the guidance's confirm window. Throws rgbdvio::ConfigError naming the choices otherwise.
void applyPolicyPreset(const std::string& name, ClosedLoopOptions* o);

/// Where a guided search spends its time, on the search clock, split at milestones of the true
/// motion: `orient` until the person first walks (the body 0.25 m from where it started: the turn
/// towards the target), `walk` until the hand is first within arm's reach, `near` until it is
/// first within near_final_m (the hand brought down and across to the target), `final` until the
/// grasp or the limit. A milestone passed early (e.g. a start within reach) skips its phase.
/// Each phase also counts the time the hand was still (idle: waiting for a sentence or a
/// reaction, or holding still).
enum class SearchPhase { orient = 0, walk = 1, near = 2, final = 3 };
constexpr int kSearchPhases = 4;
const char* toString(SearchPhase phase);

class SearchPhaseClock {
 public:
  struct Options {
    double walked_m = 0.25;      ///< body displacement that ends `orient`
    double arm_reach_m = 0.70;   ///< hand-to-target distance that ends `walk`
    double near_final_m = 0.30;  ///< hand-to-target distance that ends `near`
    double still_m_s = 0.03;     ///< below this hand speed ...
    double still_deg_s = 3.0;    ///< ... and this rotation rate the hand is idle
  };
  explicit SearchPhaseClock(const Options& options);
  /// The interval (t_prev, t] of the search clock: the body's distance from its start, the hand's
  /// distance to the target at t, the hand's speed and rotation rate over the interval.
  void update(double t_s, double body_moved_m, double hand_distance_m, double hand_speed_m_s, double hand_rate_deg_s);
  SearchPhase phase() const { return phase_; }
  const double* seconds() const { return seconds_; }  ///< per SearchPhase
  const double* idleSeconds() const { return idle_; }

 private:
  Options o_;
  SearchPhase phase_ = SearchPhase::orient;
  double t_ = 0.0;
  double seconds_[kSearchPhases] = {0, 0, 0, 0};
  double idle_[kSearchPhases] = {0, 0, 0, 0};
};

/// Process CPU time of the device's parts over a trial (milliseconds summed over frames).
struct ClosedLoopCost {
  double render_ms = 0.0;  ///< the simulator (not part of the device)
  double user_ms = 0.0;    ///< the user model and the IMU synthesis (not the device)
  double frontend_ms = 0.0;
  double window_ms = 0.0;  ///< everything of the estimator after the front end
  double detector_ms = 0.0;
  double guidance_ms = 0.0;        ///< guidance, safety, scheduler, haptic encoding and decoding
  std::vector<double> latency_ms;  ///< frame in → command out (CPU time), per command
  int frames = 0;
  int detector_frames = 0;  ///< frames NanoDet ran on
  int guidance_frames = 0;  ///< frames the guidance ran on (every detect_every-th, also with an oracle)
};

struct ClosedLoopResult {
  bool success = false;
  double time_s = 0.0;  ///< from the start of the search; the limit when failed
  double start_distance_m = 0.0;
  double final_distance_m = 0.0;
  double time_within_reach_s = -1.0;  ///< hand first within arm's reach (-1: never)
  int commands = 0;
  int paused_commands = 0;
  int haptic_frames_sent = 0;
  int haptic_frames_accepted = 0;
  int frames_case[4] = {0, 0, 0, 0};  ///< search frames per TargetCase
  /// Detection over the whole trial (show, escort, search): frames on which NanoDet ran while
  /// the bowl was in view (at least 150 of its pixels unoccluded), and of these, those with a
  /// target-class box overlapping it; also by the camera's distance to the bowl
  /// (< 1.5 m, 1.5–3 m, ≥ 3 m).
  int detector_frames_bowl_visible = 0;
  int detector_frames_bowl_detected = 0;
  int visible_by_range[3] = {0, 0, 0};
  int detected_by_range[3] = {0, 0, 0};
  int detector_false_boxes = 0;  ///< target-class boxes away from the bowl
  double init_time_s = -1.0;     ///< first estimator pose, on the trial clock (show phase at 0)
  int estimator_resets = 0;
  double final_pose_error_m = 0.0;  ///< |p̂ − p| after aligning the first poses
  int misreadings = 0;
  /// The search's time per SearchPhase (they add up to time_s) and, of it, the time the hand was
  /// still (SearchPhaseClock).
  double phase_s[kSearchPhases] = {0, 0, 0, 0};
  double phase_idle_s[kSearchPhases] = {0, 0, 0, 0};
  ClosedLoopCost cost;
};

/// One command of a closed-loop trial (for --record and the tests).
struct ClosedLoopCommand {
  double t_s = 0.0;  ///< search clock; before the search (show, escort): the trial clock − 1000 s
  std::string text;
  uint8_t motors = 0;
  uint16_t duration_ms = 0;
  std::string frame_hex;
  double true_distance_m = 0.0;    ///< the hand's (camera's) distance to the bowl's centre
  double device_distance_m = -1.0;  ///< the device's idea of it (-1: range not known)
};

/// `record_dir` (empty: none): writes the trial as a dataset wroma_device_loop reads
/// (rendered frames, the IMU the estimator saw, ground truth), plus estimated poses, the
/// commands and the scene's bowl. `commands` (optional) receives every command.
/// `log` (nullptr: quiet) gets a line per phase and every 5 s of simulated time.
ClosedLoopResult runClosedLoopTrial(const ClosedLoopOptions& options, uint64_t seed, const std::string& record_dir = "",
                                    std::vector<ClosedLoopCommand>* commands = nullptr, std::ostream* log = nullptr);

}  // namespace wroma
