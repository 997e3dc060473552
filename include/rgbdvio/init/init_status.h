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

inline const char* toString(InitFailure failure) {
  switch (failure) {
    case InitFailure::none:
      return "none";
    case InitFailure::too_few_keyframes:
      return "too_few_keyframes";
    case InitFailure::too_few_features:
      return "too_few_features";
    case InitFailure::too_little_parallax:
      return "too_little_parallax";
    case InitFailure::relative_pose_failed:
      return "relative_pose_failed";
    case InitFailure::pnp_failed:
      return "pnp_failed";
    case InitFailure::bundle_adjustment_failed:
      return "bundle_adjustment_failed";
    case InitFailure::gyro_bias_failed:
      return "gyro_bias_failed";
    case InitFailure::gravity_norm_check_failed:
      return "gravity_norm_check_failed";
    case InitFailure::scale_check_failed:
      return "scale_check_failed";
    case InitFailure::alignment_residual_too_large:
      return "alignment_residual_too_large";
    case InitFailure::gravity_not_observable:
      return "gravity_not_observable";
    case InitFailure::not_static:
      return "not_static";
    case InitFailure::invalid_input:
      return "invalid_input";
  }
  return "unknown";
}

}  // namespace rgbdvio
