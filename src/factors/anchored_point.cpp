#include <rgbdvio/factors/anchored_point.h>

#include <rgbdvio/factors/state_blocks.h>

#include <Eigen/Geometry>

namespace rgbdvio {

AnchoredChain anchoredChain(const double* pose_i, const double* pose_j, const double* extrinsic, double inverse_depth,
                            const AnchoredObservation& obs, double td) {
  AnchoredChain c;
  c.R_i = Eigen::Quaterniond(poseRotation(pose_i)).normalized().toRotationMatrix();
  c.R_j = Eigen::Quaterniond(poseRotation(pose_j)).normalized().toRotationMatrix();
  c.R_bc = Eigen::Quaterniond(poseRotation(extrinsic)).normalized().toRotationMatrix();
  const Eigen::Vector3d p_bc(posePosition(extrinsic));
  c.inverse_depth = inverse_depth;
  c.ray_i = obs.rayI(td);
  c.dray_i_dtd = Eigen::Vector3d(-obs.velocity_i.x(), -obs.velocity_i.y(), 0.0);
  c.p_ci = c.ray_i / inverse_depth;
  c.p_bi = c.R_bc * c.p_ci + p_bc;
  const Eigen::Vector3d p_w = c.R_i * c.p_bi + Eigen::Vector3d(posePosition(pose_i));
  c.p_bj = c.R_j.transpose() * (p_w - Eigen::Vector3d(posePosition(pose_j)));
  c.p_cj = c.R_bc.transpose() * (c.p_bj - p_bc);
  return c;
}

}  // namespace rgbdvio
