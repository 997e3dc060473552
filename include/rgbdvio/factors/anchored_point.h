// A landmark parameterized by its inverse depth λ in the anchor camera i, carried into an
// observing camera j: P_cj = T_c_b T_bj_w T_w_bi T_b_c (x̄_i / λ), with its Jacobians.
// Shared by the reprojection factor and the depth edge.
#pragma once

#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>

namespace rgbdvio {

/// One feature seen in anchor keyframe i and observing keyframe j: undistorted normalized
/// coordinates and their image velocities (for the time-offset correction), and for each of
/// the two frames the time offset t_d that placed its state (state time = stamp + t_d then).
/// The offsets differ once t_d is estimated online: each frame's state sits at the time the
/// estimate of its day gave, and only the change since then may move its observation.
struct AnchoredObservation {
  Eigen::Vector2d xy_i = Eigen::Vector2d::Zero();
  Eigen::Vector2d xy_j = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_i = Eigen::Vector2d::Zero();  ///< normalized units per second
  Eigen::Vector2d velocity_j = Eigen::Vector2d::Zero();
  double td_reference_i_s = 0.0;
  double td_reference_j_s = 0.0;

  /// Observations moved to the state time for offset t_d: x̄ = x − (t_d − t_d,ref) · ẋ.
  Eigen::Vector3d rayI(double td) const {
    const Eigen::Vector2d xy = xy_i - (td - td_reference_i_s) * velocity_i;
    return {xy.x(), xy.y(), 1.0};
  }
  Eigen::Vector3d rayJ(double td) const {
    const Eigen::Vector2d xy = xy_j - (td - td_reference_j_s) * velocity_j;
    return {xy.x(), xy.y(), 1.0};
  }
};

/// P_cj and d P_cj / d {pose_i (6), pose_j (6), λ, t_d, T_b_c (6)}, right-perturbed rotations
/// (the extrinsic as a pose block too: p_b_c ← p_b_c + δp, R_b_c ← R_b_c Exp(δθ)).
struct AnchoredPoint {
  Eigen::Vector3d p_cj;
  Eigen::Matrix<double, 3, 6> J_pose_i;
  Eigen::Matrix<double, 3, 6> J_pose_j;
  Eigen::Vector3d J_lambda;
  Eigen::Vector3d J_td;
  Eigen::Matrix<double, 3, 6> J_extrinsic;  ///< set only when asked for (online calibration)
};

/// Which Jacobians transferAnchoredPoint computes.
enum class AnchoredJacobians { none, states, states_and_extrinsic };

/// Evaluates the chain and the Jacobians `which` asks for.
AnchoredPoint transferAnchoredPoint(const Transform& T_w_bi, const Transform& T_w_bj, const Transform& T_b_c,
                                    double inverse_depth, const AnchoredObservation& obs, double td,
                                    AnchoredJacobians which);

}  // namespace rgbdvio
