#include <wroma/guidance.h>
#include <wroma/haptic_protocol.h>
#include <wroma/trial.h>
#include <wroma/user_model.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace wroma {

namespace {

constexpr double kDeg = M_PI / 180.0;

void require(bool ok, const std::string& what) {
  if (!ok) throw rgbdvio::ConfigError("ContinuousUserOptions." + what);
}

double wrapAngle(double a) {
  return std::atan2(std::sin(a), std::cos(a));
}

/// Smoothing factor of a first-order lag over dt.
double lag(double dt, double tau) {
  return tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
}

}  // namespace

void ContinuousUserOptions::validate() const {
  require(reaction_mean_s > 0.0 && reaction_sd_s >= 0.0 && reaction_min_s > 0.0 && reaction_min_s <= reaction_mean_s,
          "reaction_*: expected mean > 0, sd >= 0, 0 < min <= mean");
  require(walk_speed_m_s > 0.0 && walk_accel_m_s2 > 0.0 && walk_heading_sd_deg >= 0.0,
          "walk_*: expected speed and acceleration > 0, heading sd >= 0");
  require(turn_rate_deg_s > 0.0 && tilt_rate_deg_s > 0.0 && hand_speed_m_s > 0.0,
          "turn_rate_deg_s, tilt_rate_deg_s, hand_speed_m_s: expected > 0");
  require(rate_time_constant_s >= 0.0, "rate_time_constant_s: expected >= 0");
  require(reach_time_base_s > 0.0 && reach_time_per_m >= 0.0 && reach_magnitude_sd >= 0.0,
          "reach_*: expected base > 0, per-metre and sd >= 0");
  require(misread_probability >= 0.0 && misread_probability <= 1.0, "misread_probability: expected [0, 1]");
  require(arm_reach_m > 0.0 && stop_short_m >= 0.0 && grasp_radius_m > 0.0,
          "arm_reach_m, grasp_radius_m: expected > 0, stop_short_m >= 0");
  require(speech_rate_wpm > 0.0, "speech_rate_wpm: expected > 0");
}

double minimumJerk(double tau) {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

double minimumJerkRate(double tau) {
  const double t = std::clamp(tau, 0.0, 1.0);
  return 30.0 * t * t * (1.0 + t * (-2.0 + t));
}

rgbdvio::Transform cameraPoseOf(const HandState& h) {
  return handCameraPose(h.p, h.yaw, h.pitch);
}

ContinuousUser::ContinuousUser(const ContinuousUserOptions& options, const HandState& start, uint64_t seed)
    : o_(options), hand_(start), rng_(seed * 0x9E3779B97F4A7C15ULL + 777) {
  o_.validate();
}

double ContinuousUser::reactionTime() {
  const double rt =
      std::max(o_.reaction_min_s, o_.reaction_mean_s + o_.reaction_sd_s * std::normal_distribution<double>()(rng_));
  reaction_log_.push_back(rt);
  return rt;
}

uint8_t ContinuousUser::misread(uint8_t motors) {
  const Eigen::Vector2d v = lateralDirection(motors);
  if (v.norm() == 0.0) return motors;
  if (std::uniform_real_distribution<double>()(rng_) >= o_.misread_probability) return motors;
  ++misreadings_;
  // The neighbouring sector: one more (or one fewer) of the adjacent lateral motors.
  const int k = static_cast<int>(sectorFromAngle(std::atan2(v.y(), v.x()) / kDeg));
  const int side = std::uniform_real_distribution<double>()(rng_) < 0.5 ? 1 : 7;
  const uint8_t other = motors & static_cast<uint8_t>(~(motor::kUp | motor::kDown | motor::kLeft | motor::kRight));
  return static_cast<uint8_t>(other | motorsFor(static_cast<Direction>((k + side) % 8)));
}

void ContinuousUser::feel(double t_on_s, uint8_t motors, double duration_s) {
  const uint8_t felt = misread(motors);
  const double on = t_on_s + reactionTime();
  const auto insert = [&](Stimulus s) {
    auto it = std::upper_bound(pending_.begin(), pending_.end(), s.t_s,
                               [](double t, const Stimulus& x) { return t < x.t_s; });
    pending_.insert(it, std::move(s));
  };
  // The running pattern is replaced now: it does not stop on its own any more.
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                [&](const Stimulus& x) { return x.kind == 2 && x.stops_s > t_on_s; }),
                 pending_.end());
  insert({on, 0, felt, "", 0.0});
  if (felt != 0 && duration_s > 0.0) {
    // The end of the vibration is felt after its own reaction time.
    const double off = std::max(on, t_on_s + duration_s + reactionTime());
    insert({off, 2, felt, "", t_on_s + duration_s});
  }
}

void ContinuousUser::hear(double t_s, const std::string& sentence) {
  std::istringstream is(sentence);
  int words = 0;
  for (std::string w; is >> w;) ++words;
  const double spoken_s = words * 60.0 / o_.speech_rate_wpm;
  Stimulus s{t_s + spoken_s + reactionTime(), 1, 0, sentence, 0.0};
  auto it =
      std::upper_bound(pending_.begin(), pending_.end(), s.t_s, [](double t, const Stimulus& x) { return t < x.t_s; });
  pending_.insert(it, std::move(s));
}

uint8_t ContinuousUser::spokenMotors(const std::string& sentence) {
  const size_t m = sentence.find("move ");
  if (m == std::string::npos) return 0;
  const std::string rest = sentence.substr(m + 5);
  for (int k = 0; k < 8; ++k) {
    const std::string name = toString(static_cast<Direction>(k));
    if (rest.compare(0, name.size(), name) == 0 && (rest.size() == name.size() || rest[name.size()] == ',')) {
      return motorsFor(static_cast<Direction>(k));
    }
  }
  return 0;
}

std::optional<double> ContinuousUser::spokenDistance(const std::string& sentence) {
  const size_t m = sentence.find(" metres");
  if (m == std::string::npos) return std::nullopt;
  size_t b = m;
  while (b > 0 && (std::isdigit(static_cast<unsigned char>(sentence[b - 1])) || sentence[b - 1] == '.')) --b;
  if (b == m) return std::nullopt;
  return std::stod(sentence.substr(b, m - b));
}

void ContinuousUser::startWalk(double distance_m) {
  walk_left_m_ = std::max(0.0, distance_m);
  walk_heading_ = hand_.yaw + o_.walk_heading_sd_deg * kDeg * std::normal_distribution<double>()(rng_);
  walk_while_felt_ = false;
}

void ContinuousUser::startReach(const Eigen::Vector3d& displacement) {
  reaching_ = true;
  ++reaches_;
  reach_t0_ = t_;
  reach_T_ = o_.reach_time_base_s + o_.reach_time_per_m * displacement.norm();
  reach_from_ = hand_.p;
  reach_to_ = hand_.p + displacement;
}

void ContinuousUser::apply(const Stimulus& s) {
  const rgbdvio::Transform T_w_c = cameraPoseOf(hand_);
  const Eigen::Vector3d z_c = T_w_c.rotation() * Eigen::Vector3d::UnitZ();
  if (s.kind == 2) {  // the felt vibration ended
    if (felt_motors_ == s.motors) {
      felt_motors_ = 0;
      if (walk_while_felt_) walk_left_m_ = 0.0;
    }
    return;
  }
  if (s.kind == 0) {
    felt_motors_ = s.motors;
    if (s.motors != 0) last_felt_s_ = t_;
    if (s.motors == 0) {
      if (walk_while_felt_) walk_left_m_ = 0.0;
      return;
    }
    if (s.motors & motor::kBackward) {
      walk_left_m_ = 0.0;
      if (near_) {
        startReach(-0.10 * z_c);
      } else if (std::abs(turn_left_rad_) < 1e-6) {
        turn_left_rad_ = (std::uniform_real_distribution<double>()(rng_) < 0.5 ? 1.0 : -1.0) * M_PI;
      }
    }
    if ((s.motors & motor::kForward) && !near_ && walk_left_m_ <= 0.0) {
      // Forward while far: walk while it runs; the sentence may then give the distance.
      startWalk(100.0);
      walk_while_felt_ = true;
    }
    return;
  }
  // A sentence.
  const std::string& text = s.sentence;
  const auto has = [&](const char* w) { return text.find(w) != std::string::npos; };
  // A spoken direction without a vibration (speech-only guidance) is followed like a felt
  // pattern of the paper's length (1 s).
  const bool felt_since_last_sentence = last_felt_s_ > last_sentence_s_;
  last_sentence_s_ = t_;
  if (felt_motors_ == 0 && !felt_since_last_sentence) {
    if (const uint8_t m = spokenMotors(text)) {
      spoken_motors_ = m;
      spoken_until_s_ = t_ + 1.0;
    }
    if (has("walk forward") && walk_left_m_ <= 0.0) startWalk(o_.walk_speed_m_s * 1.0);
  }
  hold_still_ = has("tracking lost");
  if (hold_still_) {
    walk_left_m_ = 0.0;
    scanning_ = false;
    return;
  }
  scanning_ = has("searching");
  groping_ = has("reached");
  if (groping_) walk_left_m_ = 0.0;
  if (has("far away")) {
    near_ = false;
    last_distance_m_.reset();
  }
  if (const auto d = spokenDistance(text)) {
    last_distance_m_ = *d;
    near_ = *d <= o_.arm_reach_m;
    if (has("forward")) {
      if (near_) {
        walk_left_m_ = 0.0;
        const double mag = std::max(0.2, 1.0 + o_.reach_magnitude_sd * std::normal_distribution<double>()(rng_));
        if (!reaching_) startReach(*d * mag * z_c);
      } else {
        startWalk(*d - o_.stop_short_m);
      }
    }
  }
}

void ContinuousUser::advanceTo(double t_s) {
  while (t_ < t_s - 1e-12) {
    while (!pending_.empty() && pending_.front().t_s <= t_) {
      const Stimulus s = pending_.front();
      pending_.pop_front();
      apply(s);
    }
    double dt = std::min(0.005, t_s - t_);
    if (!pending_.empty()) dt = std::min(dt, std::max(1e-6, pending_.front().t_s - t_));
    step(dt);
    t_ += dt;
  }
}

void ContinuousUser::step(double dt) {
  const rgbdvio::Transform T_w_c = cameraPoseOf(hand_);
  const Eigen::Vector3d x_c = T_w_c.rotation() * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d up_c = -(T_w_c.rotation() * Eigen::Vector3d::UnitY());
  const uint8_t acting = felt_motors_ != 0 ? felt_motors_ : (t_ < spoken_until_s_ ? spoken_motors_ : 0);
  const Eigen::Vector2d v = hold_still_ ? Eigen::Vector2d::Zero() : lateralDirection(acting);

  // Target rates: far, a lateral motor aims the device (turn, tilt); near, it shifts the hand.
  double yaw_target = 0.0, pitch_target = 0.0;
  Eigen::Vector3d hand_target = Eigen::Vector3d::Zero();
  if (near_) {
    hand_target = o_.hand_speed_m_s * (v.x() * x_c + v.y() * up_c);
  } else {
    yaw_target = -v.x() * o_.turn_rate_deg_s * kDeg;
    pitch_target = v.y() * o_.tilt_rate_deg_s * kDeg;
  }
  if (scanning_ && !hold_still_) yaw_target = 0.5 * o_.turn_rate_deg_s * kDeg;
  if (std::abs(turn_left_rad_) > 1e-6 && !hold_still_) {
    yaw_target = std::copysign(o_.turn_rate_deg_s * kDeg, turn_left_rad_);
  }
  const double a = lag(dt, o_.rate_time_constant_s);
  yaw_rate_ += a * (yaw_target - yaw_rate_);
  pitch_rate_ += a * (pitch_target - pitch_rate_);
  hand_velocity_ += a * (hand_target - hand_velocity_);

  // Turning rotates the device and the extended hand about the body.
  const double dyaw = yaw_rate_ * dt;
  if (std::abs(turn_left_rad_) > 1e-6) {
    turn_left_rad_ = std::abs(dyaw) >= std::abs(turn_left_rad_) ? 0.0 : turn_left_rad_ - dyaw;
  }
  const Eigen::Rotation2Dd rot(dyaw);
  const Eigen::Vector2d rel = rot * (hand_.p.head<2>() - hand_.body_xy);
  hand_.p.head<2>() = hand_.body_xy + rel;
  hand_.yaw = wrapAngle(hand_.yaw + dyaw);
  if (walk_left_m_ > 0.0) walk_heading_ += dyaw;
  hand_.pitch = std::clamp(hand_.pitch + pitch_rate_ * dt, -60.0 * kDeg, 45.0 * kDeg);

  // Walking: the body carries the hand; speed ramps up and down to stop at the distance.
  const double v_stop = std::sqrt(2.0 * o_.walk_accel_m_s2 * std::max(0.0, walk_left_m_));
  const double v_goal = hold_still_ ? 0.0 : std::min(o_.walk_speed_m_s, v_stop);
  walk_speed_ = v_goal > walk_speed_ ? std::min(v_goal, walk_speed_ + o_.walk_accel_m_s2 * dt)
                                     : std::max(v_goal, walk_speed_ - 2.0 * o_.walk_accel_m_s2 * dt);
  if (walk_speed_ > 0.0) {
    const double ds = walk_speed_ * dt;
    const Eigen::Vector2d d(std::cos(walk_heading_), std::sin(walk_heading_));
    hand_.body_xy += ds * d;
    hand_.p.head<2>() += ds * d;
    walk_left_m_ = std::max(0.0, walk_left_m_ - ds);
  }

  // The hand: a minimum-jerk reach, a lateral shift, or feeling around the spot.
  if (reaching_) {
    const double tau = (t_ + dt - reach_t0_) / reach_T_;
    const Eigen::Vector3d target = reach_from_ + minimumJerk(tau) * (reach_to_ - reach_from_);
    hand_.p = target;
    if (tau >= 1.0) reaching_ = false;
  } else if (groping_ && !hold_still_) {
    std::normal_distribution<double> n;
    const Eigen::Vector3d r(n(rng_), n(rng_), 0.3 * n(rng_));
    startReach(0.05 * r.normalized());
  }
  hand_.p += hand_velocity_ * dt;
  hand_.p.z() = std::clamp(hand_.p.z(), 0.3, 2.0);
  // The arm is only so long: beyond it the person steps after the hand.
  const Eigen::Vector2d from_body = hand_.p.head<2>() - hand_.body_xy;
  if (from_body.norm() > o_.arm_reach_m) {
    hand_.body_xy = hand_.p.head<2>() - o_.arm_reach_m * from_body.normalized();
  }
}

}  // namespace wroma
