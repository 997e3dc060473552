#include <wroma/command_scheduler.h>
#include <wroma/speech.h>

#include <rgbdvio/error.h>

#include <cmath>

namespace wroma {

void SchedulerOptions::validate() const {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw rgbdvio::ConfigError("SchedulerOptions.period_s: expected a finite value > 0 seconds");
  }
  if (pattern_ms == 0) throw rgbdvio::ConfigError("SchedulerOptions.pattern_ms: expected > 0 milliseconds");
  if (label.empty()) throw rgbdvio::ConfigError("SchedulerOptions.label: expected the target's name");
}

std::optional<HapticCommand> hapticFor(const GuidanceOutput& g, uint16_t pattern_ms) {
  switch (g.kind) {
    case CommandKind::none:
      return std::nullopt;
    case CommandKind::lateral:
      return HapticCommand{motorsFor(g.direction), pattern_ms};
    case CommandKind::forward:
    case CommandKind::walk_forward:
      return HapticCommand{motor::kForward, pattern_ms};
    case CommandKind::backward:
      return HapticCommand{motor::kBackward, pattern_ms};
    case CommandKind::reached:
      return HapticCommand{0, 0};
  }
  return std::nullopt;
}

CommandScheduler::CommandScheduler(const SchedulerOptions& options) : options_(options) {
  options_.validate();
}

std::optional<DeviceCommand> CommandScheduler::update(const GuidanceOutput& g, const SafetyState& safety) {
  const bool paused = !safety.guidance_allowed;
  const bool due = !emitted_ || (g.t_ns - last_emit_ns_) * 1e-9 >= options_.period_s - 1e-9;
  const bool urgent = (paused && !was_paused_) || (!paused && g.newly_found);
  was_paused_ = paused;
  if (!due && !urgent) return std::nullopt;

  DeviceCommand c;
  c.t_ns = g.t_ns;
  c.guidance = g;
  c.paused = paused;
  if (paused) {
    c.text = safety.message;
    c.has_haptic = true;
    c.haptic = HapticCommand{0, 0};  // stop: never leave a stale direction running
  } else {
    c.text = guidanceSentence(g, options_.label);
    if (const auto h = hapticFor(g, options_.pattern_ms)) {
      c.has_haptic = true;
      c.haptic = *h;
    }
  }
  last_emit_ns_ = g.t_ns;
  emitted_ = true;
  return c;
}

}  // namespace wroma
