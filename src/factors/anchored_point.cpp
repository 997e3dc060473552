#include <rgbdvio/factors/anchored_point.h>

#include <rgbdvio/geometry/so3.h>

namespace rgbdvio {

AnchoredPoint transferAnchoredPoint(const Transform& T_w_bi, const Transform& T_w_bj, const Transform& T_b_c,
                                    double lambda, const AnchoredObservation& obs, double td, bool with_jacobians) {
  const Eigen::Matrix3d R_i = T_w_bi.rotationMatrix();
  const Eigen::Matrix3d R_j = T_w_bj.rotationMatrix();
  const Eigen::Matrix3d R_bc = T_b_c.rotationMatrix();
  const Eigen::Vector3d ray_i = obs.rayI(td);
  const Eigen::Vector3d p_ci = ray_i / lambda;
  const Eigen::Vector3d p_bi = R_bc * p_ci + T_b_c.translation();
  const Eigen::Vector3d p_w = R_i * p_bi + T_w_bi.translation();
  const Eigen::Vector3d p_bj = R_j.transpose() * (p_w - T_w_bj.translation());
  AnchoredPoint out;
  out.p_cj = R_bc.transpose() * (p_bj - T_b_c.translation());
  if (!with_jacobians) return out;

  const Eigen::Matrix3d R_cb_Rjt = R_bc.transpose() * R_j.transpose();
  const Eigen::Matrix3d R_cj_ci = R_cb_Rjt * R_i * R_bc;
  out.J_pose_i.leftCols<3>() = R_cb_Rjt;
  out.J_pose_i.rightCols<3>() = -R_cb_Rjt * R_i * skew(p_bi);
  out.J_pose_j.leftCols<3>() = -R_cb_Rjt;
  out.J_pose_j.rightCols<3>() = R_bc.transpose() * skew(p_bj);
  out.J_lambda = -R_cj_ci * ray_i / (lambda * lambda);
  out.J_td = R_cj_ci * Eigen::Vector3d(-obs.velocity_i.x(), -obs.velocity_i.y(), 0.0) / lambda;
  return out;
}

}  // namespace rgbdvio
