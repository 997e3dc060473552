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

}  // namespace rgbdvio
