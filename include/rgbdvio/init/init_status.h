// Why the initializer has not (yet) produced a state: one reason for the window SfM, the
// visual-inertial alignment and the static start.
#pragma once

#include <string>

namespace rgbdvio {

enum class InitFailure {
  none,
  too_few_keyframes,             ///< the window holds fewer keyframes than needed
  too_few_features,              ///< too few features shared by the candidate frame pairs
  too_little_parallax,           ///< no frame pair has the required average parallax
  relative_pose_failed,          ///< the relative pose solver failed on every candidate pair
  pnp_failed,                    ///< a keyframe could not be registered to the structure
  bundle_adjustment_failed,      ///< BA did not converge or its reprojection error is too large
  gyro_bias_failed,              ///< gyro bias estimate non-finite or implausibly large
  gravity_norm_check_failed,     ///< unconstrained gravity far from the configured |g|
  scale_check_failed,            ///< estimated scale far from 1: depth and IMU disagree
  alignment_residual_too_large,  ///< the IMU does not fit the visual structure
  gravity_not_observable,        ///< the window leaves gravity's direction uncertain by more than allowed
  not_static,                    ///< no still segment in the IMU data (static start)
  invalid_input,                 ///< sizes or timestamps inconsistent
};

const char* toString(InitFailure failure);

}  // namespace rgbdvio
