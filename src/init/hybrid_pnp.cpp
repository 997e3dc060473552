#include <rgbdvio/init/hybrid_pnp.h>

#include <rgbdvio/geometry/so3.h>

#include "two_view_internal.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <memory>
#include <string>

namespace rgbdvio {

namespace {

// Whitened residual of eq. 3 for one depth point: r = L⁻¹ M (R P_i + t), M = [1 0 −u_j; 0 1 −v_j],
// i.e. r = L⁻¹ (A t − b). L is the Cholesky factor of the residual covariance, fixed at the
// linear solution (see computeWhitening()).
struct DepthPointResidual {
  DepthPointResidual(const Eigen::Vector3d& P_i, const Eigen::Vector2d& xy_j, const Eigen::Matrix2d& W)
      : P_i_(P_i), xy_j_(xy_j), W_(W) {}

  template <typename T>
  bool operator()(const T* q_ji, const T* t_ji, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_ji);
    const Eigen::Matrix<T, 3, 1> P_j = q * P_i_.cast<T>() + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_ji);
    const T r0 = P_j.x() - T(xy_j_.x()) * P_j.z();
    const T r1 = P_j.y() - T(xy_j_.y()) * P_j.z();
    residual[0] = T(W_(0, 0)) * r0 + T(W_(0, 1)) * r1;
    residual[1] = T(W_(1, 0)) * r0 + T(W_(1, 1)) * r1;
    return true;
  }

  Eigen::Vector3d P_i_;
  Eigen::Vector2d xy_j_;
  Eigen::Matrix2d W_;  ///< L⁻¹
};

// Sampson distance of an essential inlier under E = [t]× R, over its σ (normalized units);
// scale-free in t, so these residuals constrain R and the direction of t only.
struct SampsonResidual {
  SampsonResidual(const Eigen::Vector2d& xy_i, const Eigen::Vector2d& xy_j, double inv_sigma)
      : x1_(xy_i.x(), xy_i.y(), 1.0), x2_(xy_j.x(), xy_j.y(), 1.0), inv_sigma_(inv_sigma) {}

  template <typename T>
  bool operator()(const T* q_ji, const T* t_ji, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_ji);
    const Eigen::Matrix<T, 3, 1> t = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_ji);
    const Eigen::Matrix<T, 3, 3> R = q.toRotationMatrix();
    Eigen::Matrix<T, 3, 3> tx;
    tx << T(0), -t(2), t(1), t(2), T(0), -t(0), -t(1), t(0), T(0);
    const Eigen::Matrix<T, 3, 3> E = tx * R;
    const Eigen::Matrix<T, 3, 1> Ex1 = E * x1_.cast<T>();
    const Eigen::Matrix<T, 3, 1> Etx2 = E.transpose() * x2_.cast<T>();
    const T e = x2_.cast<T>().dot(Ex1);
    const T den = Ex1(0) * Ex1(0) + Ex1(1) * Ex1(1) + Etx2(0) * Etx2(0) + Etx2(1) * Etx2(1) + T(1e-300);
    residual[0] = T(inv_sigma_) * e / ceres::sqrt(den);
    return true;
  }

  Eigen::Vector3d x1_;
  Eigen::Vector3d x2_;
  double inv_sigma_;
};

Eigen::Matrix<double, 2, 3> eliminationMatrix(const Eigen::Vector2d& xy_j) {
  Eigen::Matrix<double, 2, 3> M;
  M << 1.0, 0.0, -xy_j.x(), 0.0, 1.0, -xy_j.y();
  return M;
}

// Σ_k = Z_j² σ_n² I + σ_z(Z_i)² g gᵀ + Z_i² σ_n² G Gᵀ with g = M R p̃_i (∂r/∂Z_i) and
// G = M R [e1 e2] (∂r/∂(u_i, v_i) / Z_i); Z_j² σ_n² is ∂r/∂(u_j, v_j) = −Z_j I.
// Returns L⁻¹ with L Lᵀ = Σ_k.
Eigen::Matrix2d computeWhitening(const TwoViewCorrespondence& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                 double sigma_n, double sigma_rot, const DepthNoiseModel& depth_noise) {
  const Eigen::Vector3d p_i(c.xy_i.x(), c.xy_i.y(), 1.0);
  const double Z_i = c.depth_i_m;
  const Eigen::Matrix<double, 2, 3> M = eliminationMatrix(c.xy_j);
  const double Z_j = std::max(1e-3, (R * (Z_i * p_i) + t).z());
  const Eigen::Vector2d g = M * R * p_i;
  const Eigen::Matrix2d G = M * R.leftCols<2>();
  const double sz = depth_noise.sigmaDepth(Z_i);
  // ∂r/∂δθ for R ← R Exp(δθ): −M R [P_i]×; the rotation is not exact, and its error moves far
  // points more than near ones.
  const Eigen::Matrix<double, 2, 3> Gr = -M * R * skew(Eigen::Vector3d(Z_i * p_i));
  const Eigen::Matrix2d S = Z_j * Z_j * sigma_n * sigma_n * Eigen::Matrix2d::Identity() + sz * sz * g * g.transpose() +
                            Z_i * Z_i * sigma_n * sigma_n * G * G.transpose() +
                            sigma_rot * sigma_rot * Gr * Gr.transpose();
  const Eigen::Matrix2d L = S.llt().matrixL();
  return L.inverse();
}

}  // namespace

void HybridPnPOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("HybridPnPOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(focal_length_px, "focal_length_px");
  positive(ransac_threshold_px, "ransac_threshold_px");
  positive(pixel_sigma_px, "pixel_sigma_px");
  positive(robust_loss_scale, "robust_loss_scale");
  positive(depth_outlier_sigma, "depth_outlier_sigma");
  if (!(rotation_sigma_deg >= 0.0)) throw ConfigError("HybridPnPOptions: rotation_sigma_deg must be >= 0");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    throw ConfigError("HybridPnPOptions: ransac_confidence must be in (0, 1), got " +
                      std::to_string(ransac_confidence));
  }
  if (ransac_max_iterations < 1) throw ConfigError("HybridPnPOptions: ransac_max_iterations must be >= 1");
  if (min_correspondences < 5) throw ConfigError("HybridPnPOptions: min_correspondences must be >= 5 (5-point)");
  if (min_inliers < 5) throw ConfigError("HybridPnPOptions: min_inliers must be >= 5");
  if (min_depth_points < 2) throw ConfigError("HybridPnPOptions: min_depth_points must be >= 2 (eq. 3)");
  if (!(min_parallax_px >= 0.0)) throw ConfigError("HybridPnPOptions: min_parallax_px must be >= 0");
  if (!(min_spread_ratio >= 0.0 && min_spread_ratio < 1.0)) {
    throw ConfigError("HybridPnPOptions: min_spread_ratio must be in [0, 1)");
  }
  depth_noise.validate();
}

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
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<SampsonResidual, 1, 4, 3>(new SampsonResidual(pi[k], pj[k], inv_sigma)),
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
    // Linear, weighted least squares: Σ A_kᵀ W_k A_k t = Σ A_kᵀ W_k b_k, with the weights at
    // t = 0 (Z_j ≈ R3 P_i), which is first-order exact for the short baselines of interest.
    // On the second pass the weights are those at the first pass's solution.
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::vector<Eigen::Matrix2d> W(idx.size());
    for (size_t m = 0; m < idx.size(); ++m) {
      const TwoViewCorrespondence& ck = c[idx[m]];
      const Eigen::Vector3d P_i = ck.depth_i_m * Eigen::Vector3d(ck.xy_i.x(), ck.xy_i.y(), 1.0);
      const Eigen::Matrix<double, 2, 3> A = eliminationMatrix(ck.xy_j);
      const Eigen::Vector2d b = -A * (R * P_i);  // [(u_j R3 − R1) P_i; (v_j R3 − R2) P_i]
      W[m] = computeWhitening(ck, R, t, sigma_n, sigma_rot, options_.depth_noise);
      const Eigen::Matrix<double, 2, 3> WA = W[m] * A;
      H += WA.transpose() * WA;
      g += WA.transpose() * (W[m] * b);
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(H);
    if (!(es.eigenvalues()(0) > 1e-12 * es.eigenvalues()(2))) {
      return RelativePoseResult::fail(RelativePoseFailure::degenerate_configuration,
                                      "translation system A t = b is rank deficient (all depth points project to "
                                      "one pixel)");
    }
    t = H.ldlt().solve(g);

    if (options_.refine) {
      Eigen::Quaterniond q(R);
      double q_param[4] = {q.x(), q.y(), q.z(), q.w()};
      double t_param[3] = {t.x(), t.y(), t.z()};
      ceres::Problem problem;
      for (size_t m = 0; m < idx.size(); ++m) {
        const TwoViewCorrespondence& ck = c[idx[m]];
        const Eigen::Vector3d P_i = ck.depth_i_m * Eigen::Vector3d(ck.xy_i.x(), ck.xy_i.y(), 1.0);
        const Eigen::Matrix2d Wm = computeWhitening(ck, R, t, sigma_n, sigma_rot, options_.depth_noise);
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<DepthPointResidual, 2, 4, 3>(new DepthPointResidual(P_i, ck.xy_j, Wm)),
            new ceres::CauchyLoss(options_.robust_loss_scale), q_param, t_param);
      }
      if (options_.refine_rotation) {
        for (int k = 0; k < n; ++k) {
          if (!use_in[k] || c[k].depth_i_m > 0.0) continue;
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SampsonResidual, 1, 4, 3>(
                                       new SampsonResidual(c[k].xy_i, c[k].xy_j, 1.0 / sigma_n)),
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
      const Eigen::Vector3d P_i = ck.depth_i_m * Eigen::Vector3d(ck.xy_i.x(), ck.xy_i.y(), 1.0);
      const Eigen::Vector2d r = computeWhitening(ck, R, t, sigma_n, sigma_rot, options_.depth_noise) *
                                (eliminationMatrix(ck.xy_j) * (R * P_i + t));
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
