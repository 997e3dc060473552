#include <rgbdvio/sim/simulate.h>

#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/builtin_trajectories.h>
#include <rgbdvio/sim/gravity.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <vector>

namespace rgbdvio::sim {

SimulationWorld::SimulationWorld(const SimConfig& cfg, std::ostream* log) : config_(cfg) {
  cfg.validate();

  // ---- motion in the gravity-aligned W ----
  const Eigen::Vector3d g_src = cfg.effectiveGravityDirection();
  source_.gravity_dir_source = g_src.normalized();
  source_.T_w_source = Transform(gravityAlignedRotation(g_src), Eigen::Vector3d::Zero());
  Se3Spline spline_src;
  if (!cfg.trajectory.empty()) {
    const Trajectory traj = readTrajectory(cfg.trajectory);
    if (log != nullptr) *log << "fitting the spline to " << traj.size() << " poses of " << cfg.trajectory << " ...\n";
    spline_src = Se3Spline::fit(traj, cfg.spline, &source_.fit_report);
    source_.has_fit_report = true;
    source_.description = "file " + cfg.trajectory;
    if (log != nullptr) {
      const Se3SplineFitReport& r = source_.fit_report;
      char line[256];
      std::snprintf(line, sizeof(line),
                    "spline: %zu knots, RMS residual %.3f mm / %.4f deg, %zu gaps bridged (max %.3f s), %.2f s\n",
                    r.num_control_points, 1e3 * r.rms_position_error_m, r.rms_rotation_error_rad * 180.0 / M_PI,
                    r.num_gaps_bridged, r.max_gap_s, r.solve_time_s);
      *log << line;
    }
  } else {
    const double d = cfg.sequence.duration_s > 0.0 ? cfg.sequence.duration_s : 0.0;
    spline_src = makeBuiltinTrajectory(cfg.builtin, d, cfg.spline.knot_interval_s);
    source_.description = "builtin " + cfg.builtin;
  }
  spline_w_b_ = spline_src.transformed(source_.T_w_source);
  source_.spline_w_b = &spline_w_b_;
  t_begin_ = spline_w_b_.startTime();
  t_end_ = cfg.sequence.duration_s > 0.0 ? std::min(spline_w_b_.endTime(), t_begin_ + cfg.sequence.duration_s)
                                         : spline_w_b_.endTime();

  // ---- scene around the camera path ----
  const Transform T_b_c = cfg.camera.T_b_c();
  std::vector<Transform> camera_poses;
  for (double t = t_begin_; t <= t_end_; t += 0.1) camera_poses.push_back(spline_w_b_.pose(t) * T_b_c);
  const auto scene_start = std::chrono::steady_clock::now();
  scene_ = std::make_unique<Scene>(
      Scene::buildIndoorRoom(camera_poses, Eigen::Vector3d(0.0, 0.0, -1.0), cfg.scene, cfg.seed));
  scene_build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - scene_start).count();
  source_.has_target = true;
  source_.target = scene_->target();
  source_.scene_summary = scene_->summary();
  renderer_ = std::make_unique<RgbdRenderer>(*scene_, cfg.camera.camera(), cfg.camera.depth, cfg.render);
  frame_renderer_ = std::make_unique<SceneFrameRenderer>(*renderer_);
  if (log != nullptr) {
    *log << "scene: " << scene_->primitives().size() << " primitives, built in " << scene_build_seconds_ << " s\n";
  }
}

SimulationRun simulateSequence(const SimConfig& cfg, const std::string& out_dir, std::ostream* progress,
                               std::ostream* log) {
  const SimulationWorld world(cfg, log);
  SimulationRun run;
  run.spline_w_b = world.spline();
  run.target = world.scene().target();
  run.scene_summary = world.scene().summary();
  run.num_primitives = world.scene().primitives().size();
  run.scene_build_seconds = world.sceneBuildSeconds();
  run.has_fit_report = world.source().has_fit_report;
  run.fit_report = world.source().fit_report;
  run.summary = writeSequence(out_dir, cfg, world.source(), world.frameRenderer(), progress);
  return run;
}

}  // namespace rgbdvio::sim
