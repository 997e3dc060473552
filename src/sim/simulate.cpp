#include <rgbdvio/sim/simulate.h>

#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/builtin_trajectories.h>
#include <rgbdvio/sim/gravity.h>
#include <rgbdvio/sim/renderer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <vector>

namespace rgbdvio::sim {

SimulationRun simulateSequence(const SimConfig& cfg, const std::string& out_dir, std::ostream* progress,
                               std::ostream* log) {
  cfg.validate();
  SimulationRun run;

  // ---- motion in the gravity-aligned W ----
  SequenceSource src;
  const Eigen::Vector3d g_src = cfg.effectiveGravityDirection();
  src.gravity_dir_source = g_src.normalized();
  src.T_w_source = Transform(gravityAlignedRotation(g_src), Eigen::Vector3d::Zero());
  Se3Spline spline_src;
  if (!cfg.trajectory.empty()) {
    const Trajectory traj = readTrajectory(cfg.trajectory);
    if (log != nullptr) *log << "fitting the spline to " << traj.size() << " poses of " << cfg.trajectory << " ...\n";
    spline_src = Se3Spline::fit(traj, cfg.spline, &src.fit_report);
    src.has_fit_report = true;
    src.description = "file " + cfg.trajectory;
    if (log != nullptr) {
      char line[256];
      std::snprintf(line, sizeof(line),
                    "spline: %zu knots, RMS residual %.3f mm / %.4f deg, %zu gaps bridged (max %.3f s), %.2f s\n",
                    src.fit_report.num_control_points, 1e3 * src.fit_report.rms_position_error_m,
                    src.fit_report.rms_rotation_error_rad * 180.0 / M_PI, src.fit_report.num_gaps_bridged,
                    src.fit_report.max_gap_s, src.fit_report.solve_time_s);
      *log << line;
    }
  } else {
    const double d = cfg.sequence.duration_s > 0.0 ? cfg.sequence.duration_s : 0.0;
    spline_src = makeBuiltinTrajectory(cfg.builtin, d, cfg.spline.knot_interval_s);
    src.description = "builtin " + cfg.builtin;
  }
  run.spline_w_b = spline_src.transformed(src.T_w_source);
  src.spline_w_b = &run.spline_w_b;

  // ---- scene around the camera path ----
  const Transform T_b_c = cfg.camera.T_b_c();
  const double t0 = run.spline_w_b.startTime();
  const double t1 = cfg.sequence.duration_s > 0.0 ? std::min(run.spline_w_b.endTime(), t0 + cfg.sequence.duration_s)
                                                  : run.spline_w_b.endTime();
  std::vector<Transform> camera_poses;
  for (double t = t0; t <= t1; t += 0.1) camera_poses.push_back(run.spline_w_b.pose(t) * T_b_c);
  const auto scene_start = std::chrono::steady_clock::now();
  const Scene scene = Scene::buildIndoorRoom(camera_poses, Eigen::Vector3d(0.0, 0.0, -1.0), cfg.scene, cfg.seed);
  run.scene_build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - scene_start).count();
  src.has_target = true;
  src.target = scene.target();
  src.scene_summary = scene.summary();
  run.target = scene.target();
  run.scene_summary = scene.summary();
  run.num_primitives = scene.primitives().size();
  run.has_fit_report = src.has_fit_report;
  run.fit_report = src.fit_report;
  const RgbdRenderer renderer(scene, cfg.camera.camera(), cfg.camera.depth, cfg.render);
  const SceneFrameRenderer frame_renderer(renderer);
  if (log != nullptr) {
    *log << "scene: " << run.num_primitives << " primitives, built in " << run.scene_build_seconds << " s\n";
  }
  run.summary = writeSequence(out_dir, cfg, src, frame_renderer, progress);
  return run;
}

}  // namespace rgbdvio::sim
