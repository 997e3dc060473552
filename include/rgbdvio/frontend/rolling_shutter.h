// Rolling-shutter compensation of a frame's tracks: a rolling-shutter camera exposes row v at
// t_frame + t_r (v / H − 1/2), so while it turns every row sees the scene at another time. Each
// observation is moved along its image velocity to the middle row's time, the one the frame's
// stamp (and the estimator's state) stands for:  x̄ = x − ẋ · t_r (v / H − 1/2).
#pragma once

#include <rgbdvio/frontend/feature_tracker.h>

namespace rgbdvio {

/// The time of pixel row `v` relative to the middle row, for a readout time `readout_s` over an
/// image of `height` rows (negative above the middle).
inline double rollingShutterRowTime(double v, int height, double readout_s) {
  return readout_s * (v / static_cast<double>(height) - 0.5);
}

/// Moves every feature's normalized coordinates to the middle row's time along its velocity
/// (velocity_xy_s: on a new feature the gyroscope's, FeatureTrackerOptions::
/// new_feature_gyro_velocity; without that option zero, and the feature stays where it was
/// seen). readout_s = 0 leaves the frame as it is.
inline void compensateRollingShutter(FrameFeatures* frame, int height, double readout_s) {
  if (readout_s == 0.0) return;
  for (TrackedFeature& f : frame->features) {
    f.xy -= f.velocity_xy_s * rollingShutterRowTime(f.uv.y(), height, readout_s);
  }
}

}  // namespace rgbdvio
