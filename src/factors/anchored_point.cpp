#include <rgbdvio/factors/anchored_point.h>

#include <rgbdvio/geometry/so3.h>

namespace rgbdvio {

AnchoredPoint transferAnchoredPoint(const Transform& T_w_bi, const Transform& T_w_bj, const Transform& T_b_c,
                                    double lambda, const AnchoredObservation& obs, double td,
                                    AnchoredJacobians which) {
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
  if (which == AnchoredJacobians::none) return out;

  const Eigen::Matrix3d R_cb_Rjt = R_bc.transpose() * R_j.transpose();
  const Eigen::Matrix3d R_cj_ci = R_cb_Rjt * R_i * R_bc;
  out.J_pose_i.leftCols<3>() = R_cb_Rjt;
  out.J_pose_i.rightCols<3>() = -R_cb_Rjt * R_i * skew(p_bi);
  out.J_pose_j.leftCols<3>() = -R_cb_Rjt;
  out.J_pose_j.rightCols<3>() = R_bc.transpose() * skew(p_bj);
  out.J_lambda = -R_cj_ci * ray_i / (lambda * lambda);
  out.J_td = R_cj_ci * Eigen::Vector3d(-obs.velocity_i.x(), -obs.velocity_i.y(), 0.0) / lambda;
  if (which != AnchoredJacobians::states_and_extrinsic) return out;
  // p_b_c enters twice, R_b_c three times: carrying P_ci into body i (R_b_c Exp(δθ) P_ci moves
  // P_bi by −R_b_c [P_ci]× δθ) and taking body j to camera j (Exp(−δθ) R_c_b turns P_cj by
  // [P_cj]× δθ).
  out.J_extrinsic.leftCols<3>() = R_cb_Rjt * R_i - R_bc.transpose();
  out.J_extrinsic.rightCols<3>() = skew(out.p_cj) - R_cj_ci * skew(p_ci);
  return out;
}

}  // namespace rgbdvio
