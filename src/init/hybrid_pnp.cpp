#include <rgbdvio/init/hybrid_pnp.h>

#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/init/hpnp_translation.h>
#include <rgbdvio/init/two_view_geometry.h>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <memory>
#include <string>

namespace rgbdvio {

HybridPnP::HybridPnP(const HybridPnPOptions& options) : options_(options) {
  options_.validate();
}

RelativePoseResult HybridPnP::solve(const std::vector<TwoViewCorrespondence>& c) const {
  checkCorrespondences(c);
  const int n = static_cast<int>(c.size());
  if (n < options_.min_correspondences) {
    return RelativePoseResult::fail(
        RelativePoseFailure::too_few_correspondences,
        std::to_string(n) + " correspondences, need " + std::to_string(options_.min_correspondences));
  }
  const double f = options_.focal_length_px;

  std::vector<Eigen::Vector2d> pi(n), pj(n);
  for (int k = 0; k < n; ++k) {
    pi[k] = c[k].xy_i;
    pj[k] = c[k].xy_j;
  }
  const double spread = std::min(init_detail::spreadRatio(pi), init_detail::spreadRatio(pj));
  if (spread < options_.min_spread_ratio) {
    return RelativePoseResult::fail(RelativePoseFailure::degenerate_configuration,
                                    "image points are collinear (spread ratio " + std::to_string(spread) + " < " +
                                        std::to_string(options_.min_spread_ratio) +
                                        "): all points in one plane through both camera centres");
  }

  // Pure rotation: E = [t]× R is undefined (every t fits), so the decomposition is arbitrary.
  const std::vector<uint8_t> all(n, 1);
  const double rot_residual = init_detail::pureRotationResidual(c, all);
  if (rot_residual * f < options_.min_parallax_px) {
    return RelativePoseResult::fail(RelativePoseFailure::pure_rotation,
                                    "median parallax after the best pure rotation is " +
                                        std::to_string(rot_residual * f) + " px < " +
                                        std::to_string(options_.min_parallax_px) + " px");
  }

  // Rotation: essential matrix RANSAC on all correspondences (identity K, normalized points).
  std::vector<cv::Point2d> cv_i(n), cv_j(n);
  for (int k = 0; k < n; ++k) {
    cv_i[k] = {pi[k].x(), pi[k].y()};
    cv_j[k] = {pj[k].x(), pj[k].y()};
  }
  cv::Mat mask;
  cv::Mat E_cv;
  try {
    E_cv = cv::findEssentialMat(cv_i, cv_j, 1.0, cv::Point2d(0.0, 0.0), cv::RANSAC, options_.ransac_confidence,
                                options_.ransac_threshold_px / f, options_.ransac_max_iterations, mask);
  } catch (const cv::Exception& e) {
    return RelativePoseResult::fail(RelativePoseFailure::ransac_failed, std::string("findEssentialMat: ") + e.what());
  }
  if (E_cv.rows != 3 || E_cv.cols != 3) {
    return RelativePoseResult::fail(RelativePoseFailure::ransac_failed, "essential RANSAC returned no model");
  }
  Eigen::Matrix3d E;
  cv::cv2eigen(E_cv, E);
  std::vector<uint8_t> inliers(n, 0);
  for (int k = 0; k < n; ++k) inliers[k] = mask.at<uchar>(k) != 0;

  // Decomposition: the four (R, ±t) candidates, chosen by the cheirality vote of the inliers.
  cv::Mat R1_cv, R2_cv, t_cv;
  cv::decomposeEssentialMat(E_cv, R1_cv, R2_cv, t_cv);
  Eigen::Matrix3d R1, R2;
  Eigen::Vector3d t_dir;
  cv::cv2eigen(R1_cv, R1);
  cv::cv2eigen(R2_cv, R2);
  cv::cv2eigen(t_cv, t_dir);
  const Eigen::Matrix3d Rs[4] = {R1, R1, R2, R2};
  const Eigen::Vector3d ts[4] = {t_dir, -t_dir, t_dir, -t_dir};
  int best = -1;
  int best_votes = -1;
  for (int s = 0; s < 4; ++s) {
    int votes = 0;
    for (int k = 0; k < n; ++k) {
      if (!inliers[k]) continue;
      const Eigen::Vector2d z = init_detail::triangulateDepths(Rs[s], ts[s], pi[k], pj[k]);
      if (z(0) > 0.0 && z(1) > 0.0) ++votes;
    }
    if (votes > best_votes) {
      best_votes = votes;
      best = s;
    }
  }
  Eigen::Matrix3d R_ji = Rs[best];
  Eigen::Vector3d t_unit = ts[best];
  // An inlier in front of both cameras, or one with too little parallax for its depth sign to
  // mean anything (it still constrains the rotation).
  int num_inliers = 0;
  for (int k = 0; k < n; ++k) {
    if (!inliers[k]) continue;
    const Eigen::Vector3d ray = R_ji * Eigen::Vector3d(pi[k].x(), pi[k].y(), 1.0);
    const double parallax_px = f * (ray.head<2>() / ray.z() - pj[k]).norm();
    const Eigen::Vector2d z = init_detail::triangulateDepths(R_ji, t_unit, pi[k], pj[k]);
    inliers[k] = (z(0) > 0.0 && z(1) > 0.0) || parallax_px < 2.0 * options_.ransac_threshold_px;
    num_inliers += inliers[k];
  }
  if (num_inliers < options_.min_inliers) {
    return RelativePoseResult::fail(
        RelativePoseFailure::ransac_failed,
        std::to_string(num_inliers) + " essential inliers, need " + std::to_string(options_.min_inliers));
  }

  // The RANSAC model comes from one 5-point sample; refine R and the direction of t on the
  // Sampson error of all inliers (robust), so that the rotation uses every correspondence.
  if (options_.refine_essential) {
    Eigen::Quaterniond q(R_ji);
    double q_param[4] = {q.x(), q.y(), q.z(), q.w()};
    double t_param[3] = {t_unit.x(), t_unit.y(), t_unit.z()};
    ceres::Problem problem;
    const double inv_sigma = f / options_.pixel_sigma_px;
    for (int k = 0; k < n; ++k) {
      if (!inliers[k]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<hpnp::SampsonResidual, 1, 4, 3>(
                                   new hpnp::SampsonResidual(pi[k], pj[k], inv_sigma)),
                               new ceres::CauchyLoss(options_.robust_loss_scale), q_param, t_param);
    }
    problem.SetManifold(q_param, new ceres::EigenQuaternionManifold);
    problem.SetManifold(t_param, new ceres::SphereManifold<3>);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 20;
    so.function_tolerance = 1e-10;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-12;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    const Eigen::Quaterniond q_ref(q_param[3], q_param[0], q_param[1], q_param[2]);
    const Eigen::Vector3d t_ref(t_param[0], t_param[1], t_param[2]);
    if (summary.IsSolutionUsable() && q_ref.coeffs().allFinite() && t_ref.allFinite()) {
      R_ji = q_ref.normalized().toRotationMatrix();
      t_unit = t_ref.normalized();
      // Inliers again under the refined model, over all correspondences.
      const Eigen::Matrix3d E_ref = skew(t_unit) * R_ji;
      num_inliers = 0;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d ray = R_ji * Eigen::Vector3d(pi[k].x(), pi[k].y(), 1.0);
        const double parallax_px = f * (ray.head<2>() / ray.z() - pj[k]).norm();
        const Eigen::Vector2d z = init_detail::triangulateDepths(R_ji, t_unit, pi[k], pj[k]);
        inliers[k] = sampsonDistance(E_ref, pi[k], pj[k]) * f < options_.ransac_threshold_px &&
                     ((z(0) > 0.0 && z(1) > 0.0) || parallax_px < 2.0 * options_.ransac_threshold_px);
        num_inliers += inliers[k];
      }
      if (num_inliers < options_.min_inliers) {
        return RelativePoseResult::fail(
            RelativePoseFailure::ransac_failed,
            std::to_string(num_inliers) + " inliers after refining E, need " + std::to_string(options_.min_inliers));
      }
    }
  }

  RelativePoseResult result = solveTranslation(c, R_ji, inliers);
  if (!result.ok) return result;
  // Non-depth inliers stay inliers: they carried the rotation.
  for (int k = 0; k < n; ++k) {
    if (inliers[k] && c[k].depth_i_m <= 0.0) result.inliers[k] = 1;
  }
  result.num_inliers = 0;
  for (uint8_t v : result.inliers) result.num_inliers += v;
  return result;
}

RelativePoseResult HybridPnP::solveTranslation(const std::vector<TwoViewCorrespondence>& c, const Eigen::Matrix3d& R_ji,
                                               const std::vector<uint8_t>& use_in) const {
  checkCorrespondences(c);
  if (use_in.size() != c.size()) {
    throw InputError("HybridPnP::solveTranslation: " + std::to_string(use_in.size()) + " flags for " +
                     std::to_string(c.size()) + " correspondences");
  }
  const int n = static_cast<int>(c.size());
  const double sigma_n = options_.pixel_sigma_px / options_.focal_length_px;
  const double sigma_rot = options_.rotation_sigma_deg * M_PI / 180.0;
  std::vector<uint8_t> use(n, 0);
  for (int k = 0; k < n; ++k) use[k] = use_in[k] && c[k].depth_i_m > 0.0;

  Eigen::Matrix3d R = R_ji;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> idx;
    for (int k = 0; k < n; ++k) {
      if (use[k]) idx.push_back(k);
    }
    if (static_cast<int>(idx.size()) < options_.min_depth_points) {
      return RelativePoseResult::fail(RelativePoseFailure::too_few_depth_points,
                                      std::to_string(idx.size()) + " inliers with depth in frame i, need " +
                                          std::to_string(options_.min_depth_points));
    }
    // Linear, weighted least squares with the weights at t = 0 (Z_j ≈ R3 P_i), which is
    // first-order exact for the short baselines of interest; on the second pass the weights
    // are those at the first pass's solution.
    if (!hpnp::linearTranslation(c, idx, R, t, sigma_n, sigma_rot, options_.depth_noise, &t)) {
      return RelativePoseResult::fail(RelativePoseFailure::degenerate_configuration,
                                      "translation system A t = b is rank deficient (all depth points project to "
                                      "one pixel)");
    }

    if (options_.refine) {
      Eigen::Quaterniond q(R);
      double q_param[4] = {q.x(), q.y(), q.z(), q.w()};
      double t_param[3] = {t.x(), t.y(), t.z()};
      ceres::Problem problem;
      for (size_t m = 0; m < idx.size(); ++m) {
        const TwoViewCorrespondence& ck = c[idx[m]];
        const Eigen::Vector3d P_i = ck.depth_i_m * Eigen::Vector3d(ck.xy_i.x(), ck.xy_i.y(), 1.0);
        const Eigen::Matrix2d Wm = hpnp::computeWhitening(ck, R, t, sigma_n, sigma_rot, options_.depth_noise);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<hpnp::DepthPointResidual, 2, 4, 3>(
                                     new hpnp::DepthPointResidual(P_i, ck.xy_j, Wm)),
                                 new ceres::CauchyLoss(options_.robust_loss_scale), q_param, t_param);
      }
      if (options_.refine_rotation) {
        for (int k = 0; k < n; ++k) {
          if (!use_in[k] || c[k].depth_i_m > 0.0) continue;
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<hpnp::SampsonResidual, 1, 4, 3>(
                                       new hpnp::SampsonResidual(c[k].xy_i, c[k].xy_j, 1.0 / sigma_n)),
                                   new ceres::CauchyLoss(options_.robust_loss_scale), q_param, t_param);
        }
        problem.SetManifold(q_param, new ceres::EigenQuaternionManifold);
      } else {
        problem.SetParameterBlockConstant(q_param);
      }
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = 20;
      so.function_tolerance = 1e-10;
      so.gradient_tolerance = 1e-14;
      so.parameter_tolerance = 1e-12;
      so.logging_type = ceres::SILENT;
      so.num_threads = 1;
      ceres::Solver::Summary summary;
      ceres::Solve(so, &problem, &summary);
      const Eigen::Vector3d t_ref(t_param[0], t_param[1], t_param[2]);
      const Eigen::Quaterniond q_ref(q_param[3], q_param[0], q_param[1], q_param[2]);
      if (!summary.IsSolutionUsable() || !t_ref.allFinite() || !q_ref.coeffs().allFinite()) {
        return RelativePoseResult::fail(RelativePoseFailure::refinement_failed,
                                        "LM refinement of the translation: " + summary.message);
      }
      t = t_ref;
      R = q_ref.normalized().toRotationMatrix();
    }

    // Depth outliers (a depth across an edge, a wrong track): whitened residual above the
    // threshold at the refined pose. Drop them and solve once more.
    int removed = 0;
    for (size_t m = 0; m < idx.size(); ++m) {
      const TwoViewCorrespondence& ck = c[idx[m]];
      const Eigen::Vector2d r = hpnp::whitenedResidual(ck, R, t, sigma_n, sigma_rot, options_.depth_noise);
      if (r.norm() > options_.depth_outlier_sigma) {
        use[idx[m]] = 0;
        ++removed;
      }
    }
    if (removed == 0 || pass == 1) break;
  }

  RelativePoseResult result;
  result.ok = true;
  result.R_ji = R;
  result.t_ji = t;
  result.inliers = use;
  for (uint8_t v : use) result.num_depth_inliers += v;
  result.num_inliers = result.num_depth_inliers;
  result.message = "ok";
  return result;
}

}  // namespace rgbdvio
