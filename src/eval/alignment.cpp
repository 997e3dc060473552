// Umeyama least-squares alignment of point sets.
#include <rgbdvio/eval/alignment.h>

#include <rgbdvio/error.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <string>

namespace rgbdvio {

Similarity3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& x_est, const std::vector<Eigen::Vector3d>& x_gt,
                             bool with_scale) {
  if (x_est.size() != x_gt.size()) {
    throw InputError("umeyamaAlignment: " + std::to_string(x_est.size()) + " estimate points but " +
                     std::to_string(x_gt.size()) + " ground-truth points; expected equal counts");
  }
  if (x_est.size() < 3) {
    throw InputError("umeyamaAlignment: " + std::to_string(x_est.size()) + " point pairs; at least 3 are needed");
  }
  const double n = static_cast<double>(x_est.size());
  Eigen::Vector3d mu_est = Eigen::Vector3d::Zero();
  Eigen::Vector3d mu_gt = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < x_est.size(); ++i) {
    if (!x_est[i].allFinite() || !x_gt[i].allFinite()) {
      throw InputError("umeyamaAlignment: point pair " + std::to_string(i) + " is not finite");
    }
    mu_est += x_est[i];
    mu_gt += x_gt[i];
  }
  mu_est /= n;
  mu_gt /= n;

  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();  // (1/n) Σ y_gt y_estᵀ
  double var_est = 0.0;                             // (1/n) Σ |y_est|²
  for (std::size_t i = 0; i < x_est.size(); ++i) {
    const Eigen::Vector3d y_est = x_est[i] - mu_est;
    const Eigen::Vector3d y_gt = x_gt[i] - mu_gt;
    sigma += y_gt * y_est.transpose();
    var_est += y_est.squaredNorm();
  }
  sigma /= n;
  var_est /= n;
  // All estimate points equal (to rounding): any rotation fits equally well.
  if (!(var_est > 1e-20 * (1.0 + mu_est.squaredNorm()))) {
    throw InputError("umeyamaAlignment: the estimate points have no spread (all equal); alignment undefined");
  }

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s_diag(1.0, 1.0, 1.0);
  // A reflection (det < 0) is replaced by the closest rotation: flip the weakest direction.
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s_diag.z() = -1.0;

  Similarity3 T;
  T.R_gt_est = svd.matrixU() * s_diag.asDiagonal() * svd.matrixV().transpose();
  T.scale = with_scale ? svd.singularValues().dot(s_diag) / var_est : 1.0;
  T.p_gt_est = mu_gt - T.scale * (T.R_gt_est * mu_est);
  return T;
}

}  // namespace rgbdvio
