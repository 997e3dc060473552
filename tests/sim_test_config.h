// A small, fast simulator configuration for tests: a 160×120 camera (focal 115 px, centred),
// no progress output, the given duration and seed.
#pragma once

#include <rgbdvio/sim/sim_config.h>

#include <cstdint>

namespace rgbdvio::test {

inline sim::SimConfig smallSimConfig(double duration_s, uint64_t seed) {
  sim::SimConfig cfg;
  cfg.seed = seed;
  cfg.camera.width = 160;
  cfg.camera.height = 120;
  cfg.camera.fx = cfg.camera.fy = 115.0;
  cfg.camera.cx = 80.0;
  cfg.camera.cy = 60.0;
  cfg.sequence.duration_s = duration_s;
  cfg.sequence.show_progress = false;
  return cfg;
}

}  // namespace rgbdvio::test
