// The visual-inertial initializer over one window of keyframes: window SfM with metric scale
// (seeded by a RelativePoseSolver: HPnP or the EPnP baseline), then visual-inertial alignment.
#pragma once

#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/imu/nav_state.h>
#include <rgbdvio/imu/preintegration.h>
#include <rgbdvio/init/init_status.h>
#include <rgbdvio/init/observations.h>
#include <rgbdvio/init/relative_pose_solver.h>
#include <rgbdvio/init/visual_inertial_alignment.h>
#include <rgbdvio/init/window_sfm.h>

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace rgbdvio {

struct InitKeyframe {
  int64_t t_ns = 0;
  FrameObservations features;
};

struct InitializerOptions {
  WindowSfmOptions sfm;
  VisualInertialAlignmentOptions alignment;
  void validate() const {
    sfm.validate();
    alignment.validate();
  }
};

struct InitializationResult {
  bool ok = false;
  InitFailure failure = InitFailure::none;
  std::string message;                           ///< names the stage ("sfm: …", "alignment: …")
  std::vector<NavState> states;                  ///< per keyframe, in W
  std::map<uint64_t, Eigen::Vector3d> points_w;  ///< landmarks in W
  WindowSfmResult sfm;
  VisualInertialAlignmentResult alignment;
};

/// `preintegrations[k]` spans keyframe k to k+1 and is repropagated with the estimated gyro
/// bias. Never throws on bad geometry (the result says why); throws InputError on bad sizes.
InitializationResult initializeVisualInertial(const std::vector<InitKeyframe>& keyframes,
                                              std::vector<Preintegration>& preintegrations, const Transform& T_b_c,
                                              const RelativePoseSolver& solver, const InitializerOptions& options = {});

// ---- definitions ------------------------------------------------------------------------

inline InitializationResult initializeVisualInertial(const std::vector<InitKeyframe>& keyframes,
                                                     std::vector<Preintegration>& preintegrations,
                                                     const Transform& T_b_c, const RelativePoseSolver& solver,
                                                     const InitializerOptions& options) {
  options.validate();
  InitializationResult res;
  if (preintegrations.size() + 1 != keyframes.size()) {
    throw InputError("initializeVisualInertial: " + std::to_string(preintegrations.size()) + " preintegrations for " +
                     std::to_string(keyframes.size()) + " keyframes");
  }
  std::vector<FrameObservations> frames;
  std::vector<int64_t> t_ns;
  for (const InitKeyframe& kf : keyframes) {
    frames.push_back(kf.features);
    t_ns.push_back(kf.t_ns);
  }
  res.sfm = runWindowSfm(frames, solver, options.sfm);
  if (!res.sfm.ok) {
    res.failure = res.sfm.failure;
    res.message = "sfm: " + res.sfm.message;
    return res;
  }
  res.alignment = alignVisualInertial(res.sfm.T_c0_c, preintegrations, T_b_c, t_ns, options.alignment);
  if (!res.alignment.ok) {
    res.failure = res.alignment.failure;
    res.message = "alignment: " + res.alignment.message;
    return res;
  }
  res.states = res.alignment.states;
  for (const auto& [id, P] : res.sfm.points_c0) res.points_w[id] = res.alignment.T_w_c0 * P;
  res.ok = true;
  res.message = "ok";
  return res;
}

}  // namespace rgbdvio
