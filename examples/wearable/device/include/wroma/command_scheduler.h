// Turns per-frame guidance and safety into what the user gets: one haptic pattern and one
// sentence every `period_s` (paper section VI.B: every two seconds), immediately when the
// target is first found or tracking is lost, and nothing directional while safety pauses.
#pragma once

#include <wroma/guidance.h>
#include <wroma/haptic_protocol.h>
#include <wroma/safety.h>

#include <cstdint>
#include <optional>
#include <string>

namespace wroma {

struct SchedulerOptions {
  double period_s = 2.0;
  uint16_t pattern_ms = 1000;  ///< paper: each vibration pattern held for one second
  std::string label = "bowl";
  void validate() const;  ///< throws rgbdvio::ConfigError naming the field
};

struct DeviceCommand {
  int64_t t_ns = 0;
  std::string text;  ///< the sentence to speak
  bool has_haptic = false;
  HapticCommand haptic;     ///< motors 0 / 0 ms = stop (tracking lost, reached)
  bool paused = false;      ///< safety paused guidance
  GuidanceOutput guidance;  ///< what the command was made from
};

/// The haptic pattern for a guidance result (no pattern for `none`).
std::optional<HapticCommand> hapticFor(const GuidanceOutput& guidance, uint16_t pattern_ms);

class CommandScheduler {
 public:
  explicit CommandScheduler(const SchedulerOptions& options = {});
  /// One frame; a command when one is due.
  std::optional<DeviceCommand> update(const GuidanceOutput& guidance, const SafetyState& safety);

 private:
  SchedulerOptions options_;
  int64_t last_emit_ns_ = 0;
  bool emitted_ = false;
  bool was_paused_ = false;
};

}  // namespace wroma
