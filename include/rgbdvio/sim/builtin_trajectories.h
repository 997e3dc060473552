// Synthetic handheld trajectories built into the simulator, so that it runs without any
// recorded ground truth. All are in the gravity-aligned W (z up) with the body frame of a
// Structure Core held upright (body x up, camera looking along body −z).
#pragma once

#include <rgbdvio/sim/se3_spline.h>

#include <string>
#include <vector>

namespace rgbdvio::sim {

/// "handheld_loop": a person walks an elliptical 8 m × 6 m loop (22 m per lap, 0.7–0.9 m/s)
///   holding the device at 1.4 m, looking where they walk with a slow look-around (±0.35 rad
///   yaw), hand tremor and a 1.8 Hz step bounce; starts from rest over 2 s.
/// "figure_eight": a figure eight of 7 m × 4 m at up to 1 m/s with the view along the path and
///   stronger hand rotation (up to ~1.5 rad/s).
/// "static_start": 4 s held still (a little tremor only), then handheld_loop.
/// "back_and_forth": stepping 3 m sideways along a wall and back every 10 s, facing it (up to
///   0.94 m/s, a slow ±0.15 rad look-around): every view recurs, for map reuse.
std::vector<std::string> builtinTrajectoryNames();

/// One-line description for --help.
std::string builtinTrajectoryDescription(const std::string& name);

/// Duration when none is asked for, seconds.
double builtinDefaultDuration(const std::string& name);

/// The trajectory as a spline on [0, duration_s] (duration_s ≤ 0: the default). Throws
/// InputError for an unknown name (the message lists the known ones).
Se3Spline makeBuiltinTrajectory(const std::string& name, double duration_s = 0.0, double knot_interval_s = 0.05);

}  // namespace rgbdvio::sim
