#include <rgbdvio/init/window_sfm.h>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <memory>
#include <string>

namespace rgbdvio {

namespace {

// Reprojection of a landmark P_r (reference frame) into camera k with pose T_r_c = (q, p):
// P_c = R_r_cᵀ (P_r − p_r_c), r = (P_c.xy / P_c.z − xy) / σ.
struct ReprojectionResidual {
  ReprojectionResidual(const Eigen::Vector2d& xy, double inv_sigma) : xy_(xy), inv_sigma_(inv_sigma) {}
  template <typename T>
  bool operator()(const T* q_r_c, const T* p_r_c, const T* P_r, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_r_c);
    const Eigen::Matrix<T, 3, 1> d =
        Eigen::Map<const Eigen::Matrix<T, 3, 1>>(P_r) - Eigen::Map<const Eigen::Matrix<T, 3, 1>>(p_r_c);
    const Eigen::Matrix<T, 3, 1> P_c = q.conjugate() * d;
    if (P_c.z() < T(1e-6)) return false;
    r[0] = T(inv_sigma_) * (P_c.x() / P_c.z() - T(xy_.x()));
    r[1] = T(inv_sigma_) * (P_c.y() / P_c.z() - T(xy_.y()));
    return true;
  }
  Eigen::Vector2d xy_;
  double inv_sigma_;
};

// Sensor depth as a prior on the landmark's depth in camera k: (P_c.z − d) / σ_z(d).
struct DepthPriorResidual {
  DepthPriorResidual(double depth, double inv_sigma) : depth_(depth), inv_sigma_(inv_sigma) {}
  template <typename T>
  bool operator()(const T* q_r_c, const T* p_r_c, const T* P_r, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_r_c);
    const Eigen::Matrix<T, 3, 1> d =
        Eigen::Map<const Eigen::Matrix<T, 3, 1>>(P_r) - Eigen::Map<const Eigen::Matrix<T, 3, 1>>(p_r_c);
    r[0] = T(inv_sigma_) * ((q.conjugate() * d).z() - T(depth_));
    return true;
  }
  double depth_;
  double inv_sigma_;
};

struct Obs {
  int frame;
  Eigen::Vector2d xy;
  double depth;
};

WindowSfmResult failWith(InitFailure f, std::string msg) {
  WindowSfmResult r;
  r.failure = f;
  r.message = std::move(msg);
  return r;
}

// Linear N-view triangulation (each view: [x P3 − P1; y P3 − P2] X = 0 on T_c_r).
bool triangulate(const std::vector<Obs>& obs, const std::vector<Transform>& T_r_c, const std::vector<uint8_t>& posed,
                 double min_angle_rad, Eigen::Vector3d* P_r) {
  Eigen::MatrixXd A(0, 4);
  std::vector<Eigen::Vector3d> rays;
  for (const Obs& o : obs) {
    if (!posed[o.frame]) continue;
    const Transform T_c_r = T_r_c[o.frame].inverse();
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = T_c_r.rotationMatrix();
    P.col(3) = T_c_r.translation();
    A.conservativeResize(A.rows() + 2, 4);
    A.row(A.rows() - 2) = o.xy.x() * P.row(2) - P.row(0);
    A.row(A.rows() - 1) = o.xy.y() * P.row(2) - P.row(1);
    rays.push_back(T_r_c[o.frame].rotationMatrix() * Eigen::Vector3d(o.xy.x(), o.xy.y(), 1.0).normalized());
  }
  if (rays.size() < 2) return false;
  double max_angle = 0.0;
  for (size_t a = 0; a < rays.size(); ++a) {
    for (size_t b = a + 1; b < rays.size(); ++b) {
      max_angle = std::max(max_angle, std::atan2(rays[a].cross(rays[b]).norm(), rays[a].dot(rays[b])));
    }
  }
  if (max_angle < min_angle_rad) return false;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X(3)) < 1e-12) return false;
  const Eigen::Vector3d P = X.head<3>() / X(3);
  for (const Obs& o : obs) {
    if (posed[o.frame] && (T_r_c[o.frame].inverse() * P).z() <= 0.0) return false;
  }
  *P_r = P;
  return true;
}

}  // namespace

void WindowSfmOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("WindowSfmOptions: ") + name + " must be finite and positive, got " +
                        std::to_string(v));
    }
  };
  positive(focal_length_px, "focal_length_px");
  positive(pnp_threshold_px, "pnp_threshold_px");
  positive(pixel_sigma_px, "pixel_sigma_px");
  positive(max_reprojection_rms_px, "max_reprojection_rms_px");
  if (!(min_parallax_px >= 0.0)) throw ConfigError("WindowSfmOptions: min_parallax_px must be >= 0");
  if (!(min_triangulation_angle_deg >= 0.0)) {
    throw ConfigError("WindowSfmOptions: min_triangulation_angle_deg must be >= 0");
  }
  if (min_keyframes < 2) throw ConfigError("WindowSfmOptions: min_keyframes must be >= 2");
  if (min_common_features < 5) throw ConfigError("WindowSfmOptions: min_common_features must be >= 5");
  if (min_pnp_points < 4) throw ConfigError("WindowSfmOptions: min_pnp_points must be >= 4");
  if (max_ba_iterations < 1) throw ConfigError("WindowSfmOptions: max_ba_iterations must be >= 1");
  depth_noise.validate();
}

WindowSfmResult runWindowSfm(const std::vector<FrameObservations>& frames, const RelativePoseSolver& solver,
                             const WindowSfmOptions& o) {
  o.validate();
  const int N = static_cast<int>(frames.size());
  if (N < o.min_keyframes) {
    return failWith(InitFailure::too_few_keyframes,
                    std::to_string(N) + " keyframes, need " + std::to_string(o.min_keyframes));
  }
  const double f = o.focal_length_px;

  // 1. Reference pair (l, N−1): the first l with enough shared features, parallax and a pose.
  WindowSfmResult fail = failWith(InitFailure::too_few_features, "");
  int l = -1;
  RelativePoseResult pose;
  for (int k = 0; k < N - 1 && l < 0; ++k) {
    const auto corr = matchFrames(frames[k], frames[N - 1]);
    if (static_cast<int>(corr.size()) < o.min_common_features) {
      if (fail.failure == InitFailure::too_few_features) {
        fail.message = "frames " + std::to_string(k) + " and " + std::to_string(N - 1) + " share " +
                       std::to_string(corr.size()) + " features, need " + std::to_string(o.min_common_features);
      }
      continue;
    }
    double parallax = 0.0;
    for (const auto& c : corr) parallax += f * (c.xy_i - c.xy_j).norm();
    parallax /= static_cast<double>(corr.size());
    if (parallax < o.min_parallax_px) {
      if (fail.failure != InitFailure::relative_pose_failed) {
        fail.failure = InitFailure::too_little_parallax;
        fail.message = "average parallax between frames " + std::to_string(k) + " and " + std::to_string(N - 1) +
                       " is " + std::to_string(parallax) + " px < " + std::to_string(o.min_parallax_px) + " px";
      }
      continue;
    }
    pose = solver.solve(corr);
    if (!pose.ok) {
      fail.failure = InitFailure::relative_pose_failed;
      fail.pose_failure = pose.failure;
      fail.message = solver.name() + " on frames " + std::to_string(k) + ", " + std::to_string(N - 1) + ": " +
                     toString(pose.failure) + " (" + pose.message + ")";
      continue;
    }
    l = k;
  }
  if (l < 0) return fail;

  // Observations per feature.
  std::map<uint64_t, std::vector<Obs>> tracks;
  for (int k = 0; k < N; ++k) {
    for (const FeatureObservation& ob : frames[k]) {
      if (!ob.xy.allFinite() || !std::isfinite(ob.depth_m)) {
        throw InputError("runWindowSfm: frame " + std::to_string(k) + " feature " + std::to_string(ob.id) +
                         " is not finite");
      }
      tracks[ob.id].push_back({k, ob.xy, ob.hasDepth() ? ob.depth_m : 0.0});
    }
  }
  // Features the pair's solver called outliers are left out of the structure.
  std::map<uint64_t, uint8_t> pair_outlier;
  {
    const auto corr = matchFrames(frames[l], frames[N - 1]);
    for (size_t m = 0; m < corr.size(); ++m) pair_outlier[corr[m].id] = pose.inliers[m] ? 0 : 1;
  }

  // 2. Poses T_l_c (camera k → camera l); frame l is the origin.
  std::vector<Transform> T_r_c(N);
  std::vector<uint8_t> posed(N, 0);
  posed[l] = 1;
  T_r_c[N - 1] = Transform(pose.R_ji, pose.t_ji).inverse();
  posed[N - 1] = 1;
  std::map<uint64_t, Eigen::Vector3d> points;
  const double min_angle = o.min_triangulation_angle_deg * M_PI / 180.0;
  const auto addPoints = [&]() {
    for (const auto& [id, obs] : tracks) {
      if (points.count(id) || pair_outlier[id]) continue;
      // A depth reading in a posed frame gives the point directly; otherwise triangulate.
      bool done = false;
      for (const Obs& ob : obs) {
        if (posed[ob.frame] && ob.depth > 0.0) {
          points[id] = T_r_c[ob.frame] * (ob.depth * Eigen::Vector3d(ob.xy.x(), ob.xy.y(), 1.0));
          done = true;
          break;
        }
      }
      Eigen::Vector3d P;
      if (!done && triangulate(obs, T_r_c, posed, min_angle, &P)) points[id] = P;
    }
  };
  addPoints();

  // 3. PnP for the other keyframes, outward from the pair: l+1 … N−2, then l−1 … 0.
  std::vector<int> order;
  for (int k = l + 1; k < N - 1; ++k) order.push_back(k);
  for (int k = l - 1; k >= 0; --k) order.push_back(k);
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  for (int k : order) {
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (const FeatureObservation& ob : frames[k]) {
      const auto it = points.find(ob.id);
      if (it == points.end()) continue;
      obj.emplace_back(it->second.x(), it->second.y(), it->second.z());
      img.emplace_back(ob.xy.x(), ob.xy.y());
    }
    if (static_cast<int>(obj.size()) < o.min_pnp_points) {
      return failWith(InitFailure::pnp_failed, "keyframe " + std::to_string(k) + " sees " + std::to_string(obj.size()) +
                                                   " structure points, need " + std::to_string(o.min_pnp_points));
    }
    // Initial guess: the nearest registered neighbour (k−1 going forward, k+1 going back).
    const int nb = k > l ? k - 1 : k + 1;
    const Transform T_c_r = T_r_c[nb].inverse();
    cv::Mat rvec, tvec, R_cv;
    Eigen::Matrix3d R0 = T_c_r.rotationMatrix();
    cv::eigen2cv(R0, R_cv);
    cv::Rodrigues(R_cv, rvec);
    Eigen::Vector3d t0 = T_c_r.translation();
    cv::eigen2cv(t0, tvec);
    std::vector<int> inl;
    bool found = false;
    try {
      found = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, true, 100,
                                 static_cast<float>(o.pnp_threshold_px / f), 0.99, inl, cv::SOLVEPNP_ITERATIVE);
    } catch (const cv::Exception& e) {
      return failWith(InitFailure::pnp_failed, "keyframe " + std::to_string(k) + ": " + e.what());
    }
    if (!found || static_cast<int>(inl.size()) < o.min_pnp_points) {
      return failWith(InitFailure::pnp_failed, "keyframe " + std::to_string(k) + ": PnP RANSAC found " +
                                                   std::to_string(inl.size()) + " inliers");
    }
    cv::Rodrigues(rvec, R_cv);
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    cv::cv2eigen(R_cv, R);
    cv::cv2eigen(tvec, t);
    T_r_c[k] = Transform(R, t).inverse();
    posed[k] = 1;
    addPoints();
  }

  // 4. Global bundle adjustment of poses and points; frame l fixed (the depths fix the scale).
  std::vector<std::array<double, 4>> q(N);
  std::vector<std::array<double, 3>> p(N);
  for (int k = 0; k < N; ++k) {
    const Eigen::Quaterniond& qk = T_r_c[k].rotation();
    q[k] = {qk.x(), qk.y(), qk.z(), qk.w()};
    p[k] = {T_r_c[k].translation().x(), T_r_c[k].translation().y(), T_r_c[k].translation().z()};
  }
  std::map<uint64_t, std::array<double, 3>> X;
  for (const auto& [id, P] : points) X[id] = {P.x(), P.y(), P.z()};
  ceres::Problem problem;
  const double inv_sigma = f / o.pixel_sigma_px;
  int num_obs = 0;
  for (auto& [id, P] : X) {
    for (const Obs& ob : tracks[id]) {
      if ((T_r_c[ob.frame].inverse() * Eigen::Vector3d(P[0], P[1], P[2])).z() <= 1e-3) continue;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 4, 3, 3>(new ReprojectionResidual(ob.xy, inv_sigma)),
          new ceres::CauchyLoss(1.0), q[ob.frame].data(), p[ob.frame].data(), P.data());
      ++num_obs;
      if (o.use_depth_priors && ob.depth > 0.0) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DepthPriorResidual, 1, 4, 3, 3>(
                                     new DepthPriorResidual(ob.depth, 1.0 / o.depth_noise.sigmaDepth(ob.depth))),
                                 new ceres::CauchyLoss(1.0), q[ob.frame].data(), p[ob.frame].data(), P.data());
      }
    }
  }
  for (int k = 0; k < N; ++k) {
    if (!problem.HasParameterBlock(q[k].data())) continue;
    problem.SetManifold(q[k].data(), new ceres::EigenQuaternionManifold);
  }
  if (problem.HasParameterBlock(q[l].data())) {
    problem.SetParameterBlockConstant(q[l].data());
    problem.SetParameterBlockConstant(p[l].data());
  }
  if (!o.use_depth_priors && problem.HasParameterBlock(p[N - 1].data())) {
    problem.SetParameterBlockConstant(p[N - 1].data());  // the pair's metric baseline keeps the scale
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = o.max_ba_iterations;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    return failWith(InitFailure::bundle_adjustment_failed, "BA: " + summary.message);
  }

  WindowSfmResult result;
  for (int k = 0; k < N; ++k) {
    T_r_c[k] =
        Transform(Eigen::Quaterniond(q[k][3], q[k][0], q[k][1], q[k][2]), Eigen::Vector3d(p[k][0], p[k][1], p[k][2]));
  }
  // RMS over observations within 3σ-ish of the model (the Cauchy loss has down-weighted the rest).
  double sq = 0.0;
  int cnt = 0;
  for (const auto& [id, P] : X) {
    for (const Obs& ob : tracks[id]) {
      const Eigen::Vector3d Pc = T_r_c[ob.frame].inverse() * Eigen::Vector3d(P[0], P[1], P[2]);
      if (Pc.z() <= 0.0) continue;
      const double e = f * (Pc.head<2>() / Pc.z() - ob.xy).norm();
      if (e > 10.0 * o.pixel_sigma_px) continue;
      sq += e * e;
      ++cnt;
    }
  }
  result.reprojection_rms_px = cnt > 0 ? std::sqrt(sq / cnt) : 0.0;
  result.num_observations = num_obs;
  if (cnt == 0 || result.reprojection_rms_px > o.max_reprojection_rms_px) {
    return failWith(InitFailure::bundle_adjustment_failed, "BA reprojection RMS " +
                                                               std::to_string(result.reprojection_rms_px) + " px > " +
                                                               std::to_string(o.max_reprojection_rms_px) + " px");
  }
  // Re-express everything in camera 0.
  const Transform T_c0_r = T_r_c[0].inverse();
  result.T_c0_c.resize(N);
  for (int k = 0; k < N; ++k) result.T_c0_c[k] = T_c0_r * T_r_c[k];
  for (const auto& [id, P] : X) result.points_c0[id] = T_c0_r * Eigen::Vector3d(P[0], P[1], P[2]);
  result.ok = true;
  result.failure = InitFailure::none;
  result.reference_frame = l;
  result.message = "ok";
  return result;
}

}  // namespace rgbdvio
