// Visual-inertial alignment (init/visual_inertial_alignment.h). Compiled once here: its
// dense least-squares solves are heavy to compile, and the header is included by every file
// that builds an initializer.
#include <rgbdvio/init/visual_inertial_alignment.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rgbdvio {

namespace {

VisualInertialAlignmentResult failWith(InitFailure f, std::string msg) {
  VisualInertialAlignmentResult r;
  r.failure = f;
  r.message = std::move(msg);
  return r;
}

// How gravity enters the linear system: free (3 unknowns), or g = g0 + B w on the sphere's
// tangent plane at g0 (2 unknowns).
struct GravityModel {
  bool tangent = false;
  Eigen::Vector3d g0 = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 2> B = Eigen::Matrix<double, 3, 2>::Zero();
};

struct LinearSystem {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
};

// Unknowns [v_0 … v_{N−1} (camera-0 frame), gravity (3 or 2), s (if free), δp_c_b (if free)].
// Per interval k (T):
//   s (pc_{k+1} − pc_k) + (Rc_{k+1} − Rc_k) p_c_b − v_k T − ½ g T² = R_k Δp_k
//   v_{k+1} − v_k − g T = R_k Δv_k
// with R_k = R_c0_bk = Rc_k R_c_b (body positions p_k = s pc_k + Rc_k p_c_b). A free lever arm
// adds (Rc_{k+1} − Rc_k) δp_c_b to the position rows: a camera that turns moves its centre
// by the calibration's translation error, which would otherwise read as a wrong scale.
LinearSystem buildSystem(const std::vector<Transform>& T_c0_c, const std::vector<Preintegration>& pre,
                         const Transform& T_b_c, const GravityModel& gm, bool free_scale, bool free_lever_arm = false) {
  const int N = static_cast<int>(T_c0_c.size());
  const int ng = gm.tangent ? 2 : 3;
  const int nx = 3 * N + ng + (free_scale ? 1 : 0) + (free_lever_arm ? 3 : 0);
  const int ig = 3 * N;
  const int is = 3 * N + ng;
  const int il = is + (free_scale ? 1 : 0);
  LinearSystem s;
  s.A = Eigen::MatrixXd::Zero(6 * (N - 1), nx);
  s.b = Eigen::VectorXd::Zero(6 * (N - 1));
  const Eigen::Matrix3d R_c_b = T_b_c.rotationMatrix().transpose();
  const Eigen::Vector3d p_c_b = -(R_c_b * T_b_c.translation());
  for (int k = 0; k + 1 < N; ++k) {
    const double T = pre[k].deltaTime();
    const Eigen::Matrix3d Rc0 = T_c0_c[k].rotationMatrix();
    const Eigen::Matrix3d Rc1 = T_c0_c[k + 1].rotationMatrix();
    const Eigen::Matrix3d Rk = Rc0 * R_c_b;
    const Eigen::Vector3d dpc = T_c0_c[k + 1].translation() - T_c0_c[k].translation();
    const int r = 6 * k;
    // Position rows.
    s.A.block<3, 3>(r, 3 * k) = -T * Eigen::Matrix3d::Identity();
    Eigen::Vector3d rhs_p = Rk * pre[k].deltaP() - (Rc1 - Rc0) * p_c_b;
    if (gm.tangent) {
      s.A.block<3, 2>(r, ig) = -0.5 * T * T * gm.B;
      rhs_p += 0.5 * T * T * gm.g0;
    } else {
      s.A.block<3, 3>(r, ig) = -0.5 * T * T * Eigen::Matrix3d::Identity();
    }
    if (free_scale) {
      s.A.block<3, 1>(r, is) = dpc;
    } else {
      rhs_p -= dpc;
    }
    if (free_lever_arm) s.A.block<3, 3>(r, il) = Rc1 - Rc0;
    s.b.segment<3>(r) = rhs_p;
    // Velocity rows.
    s.A.block<3, 3>(r + 3, 3 * (k + 1)) = Eigen::Matrix3d::Identity();
    s.A.block<3, 3>(r + 3, 3 * k) = -Eigen::Matrix3d::Identity();
    Eigen::Vector3d rhs_v = Rk * pre[k].deltaV();
    if (gm.tangent) {
      s.A.block<3, 2>(r + 3, ig) = -T * gm.B;
      rhs_v += T * gm.g0;
    } else {
      s.A.block<3, 3>(r + 3, ig) = -T * Eigen::Matrix3d::Identity();
    }
    s.b.segment<3>(r + 3) = rhs_v;
  }
  return s;
}

// The larger standard deviation of the gravity direction's two tangent unknowns (columns
// ig, ig + 1 of the refinement's system at its solution x), (AᵀA)⁻¹ scaled by the residual's
// variance per degree of freedom, as an angle in degrees. Infinite without degrees of freedom.
double gravityTiltStdDeg(const LinearSystem& s, const Eigen::VectorXd& x, int ig, double g_norm) {
  const Eigen::Index dof = s.A.rows() - s.A.cols();
  if (dof <= 0) return std::numeric_limits<double>::infinity();
  const double sigma2 = (s.A * x - s.b).squaredNorm() / static_cast<double>(dof);
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(s.A.cols(), 2);
  E(ig, 0) = 1.0;
  E(ig + 1, 1) = 1.0;
  const Eigen::MatrixXd AtA = s.A.transpose() * s.A;
  const Eigen::Matrix2d cov = sigma2 * (E.transpose() * AtA.ldlt().solve(E));
  const double largest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues().maxCoeff();
  return std::sqrt(std::max(0.0, largest)) / g_norm * 180.0 / M_PI;
}

// ∂r/∂c of the free-scale system's residual r = A x − b at its solution x, for the calibration
// errors c = (φ, δ): φ the rotation of the extrinsic, R_c_b,true = R_c_b Exp(φ) (body frame), δ
// the camera–IMU time offset (the camera poses belong to t + δ). Columns 0–2 are φ, column 3 is δ.
//   φ: R_k Δp_k becomes R_k Exp(φ) Δp_k ≈ R_k Δp_k − R_k [Δp_k]× φ, so ∂r/∂φ = R_k [Δp_k]×
//      (and R_k [Δv_k]× in the velocity rows).
//   δ: the pose at the IMU's t_k is the visual one moved back by δ: pc_k − ċ_k δ and
//      Rc_k Exp(−ω_c,k δ). ċ_k is the solution's velocity v_k (the lever arm's ω × p_c_b, a few
//      cm/s, is left out), ω_c,k = R_c_b ω_k with ω_k the mean of the body rates of the
//      intervals beside keyframe k (Log ΔR̃ / T); the lever arm's own term is left out as well.
Eigen::Matrix<double, Eigen::Dynamic, 4> calibrationJacobian(const std::vector<Transform>& T_c0_c,
                                                             const std::vector<Preintegration>& pre,
                                                             const Transform& T_b_c, const Eigen::VectorXd& x,
                                                             int scale_index) {
  const int N = static_cast<int>(T_c0_c.size());
  const Eigen::Matrix3d R_c_b = T_b_c.rotationMatrix().transpose();
  std::vector<Eigen::Vector3d> rate(N - 1);
  for (int k = 0; k + 1 < N; ++k) rate[k] = logSO3(pre[k].deltaQ().toRotationMatrix()) / pre[k].deltaTime();
  const double s = x(scale_index);
  Eigen::Matrix<double, Eigen::Dynamic, 4> J = Eigen::Matrix<double, Eigen::Dynamic, 4>::Zero(6 * (N - 1), 4);
  for (int k = 0; k + 1 < N; ++k) {
    const Eigen::Matrix3d Rc0 = T_c0_c[k].rotationMatrix();
    const Eigen::Matrix3d Rk = Rc0 * R_c_b;
    const Eigen::Vector3d w_b = k == 0 ? rate[0] : Eigen::Vector3d(0.5 * (rate[k - 1] + rate[k]));
    const Eigen::Matrix3d W_c = skew(R_c_b * w_b);
    const int r = 6 * k;
    J.block<3, 3>(r, 0) = Rk * skew(pre[k].deltaP());
    J.block<3, 3>(r + 3, 0) = Rk * skew(pre[k].deltaV());
    J.block<3, 1>(r, 3) = -s * (x.segment<3>(3 * (k + 1)) - x.segment<3>(3 * k)) + Rc0 * W_c * R_c_b * pre[k].deltaP();
    J.block<3, 1>(r + 3, 3) = Rc0 * W_c * R_c_b * pre[k].deltaV();
  }
  return J;
}

Eigen::Matrix<double, 3, 2> tangentBasis(const Eigen::Vector3d& g) {
  const Eigen::Vector3d n = g.normalized();
  Eigen::Vector3d a = std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d b1 = (a - n * n.dot(a)).normalized();
  const Eigen::Vector3d b2 = n.cross(b1);
  Eigen::Matrix<double, 3, 2> B;
  B << b1, b2;
  return B;
}

}  // namespace

Eigen::Vector3d estimateGyroBias(const std::vector<Eigen::Matrix3d>& R_c0_b, std::vector<Preintegration>& pre,
                                 int iterations) {
  Eigen::Vector3d bg = pre.front().linearizationGyroBias();
  const Eigen::Vector3d ba = pre.front().linearizationAccelBias();
  for (auto& p : pre) {
    if (p.linearizationGyroBias() != bg) p.repropagate(p.linearizationAccelBias(), bg);
  }
  for (int it = 0; it < iterations; ++it) {
    // ΔR(b_g + δ) ≈ ΔR̂ Exp(J δ) = R_kᵀ R_k+1  ⇒  J δ ≈ Log(ΔR̂ᵀ R_kᵀ R_k+1).
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < pre.size(); ++k) {
      const Eigen::Matrix3d J = pre[k].dR_dBg();
      const Eigen::Vector3d r =
          logSO3(pre[k].deltaQ().toRotationMatrix().transpose() * R_c0_b[k].transpose() * R_c0_b[k + 1]);
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    bg += H.ldlt().solve(g);
    for (auto& p : pre) p.repropagate(ba, bg);
  }
  return bg;
}

Eigen::Matrix3d gravityAlignedRotation(const Eigen::Vector3d& g_c0, const Eigen::Matrix3d& R_c0_b0) {
  const Eigen::Matrix3d R1 =
      Eigen::Quaterniond::FromTwoVectors(g_c0.normalized(), Eigen::Vector3d(0.0, 0.0, -1.0)).toRotationMatrix();
  const Eigen::Matrix3d R_w_b0 = R1 * R_c0_b0;
  const double yaw = std::atan2(R_w_b0(1, 0), R_w_b0(0, 0));
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R1;
}

VisualInertialAlignmentResult alignVisualInertial(const std::vector<Transform>& T_c0_c,
                                                  std::vector<Preintegration>& pre, const Transform& T_b_c,
                                                  const std::vector<int64_t>& t_ns,
                                                  const VisualInertialAlignmentOptions& o) {
  o.validate();
  const int N = static_cast<int>(T_c0_c.size());
  if (N < 3) return failWith(InitFailure::too_few_keyframes, std::to_string(N) + " keyframes, need 3");
  if (static_cast<int>(pre.size()) != N - 1) {
    throw InputError("alignVisualInertial: " + std::to_string(pre.size()) + " preintegrations for " +
                     std::to_string(N) + " keyframes (need " + std::to_string(N - 1) + ")");
  }
  if (!t_ns.empty() && static_cast<int>(t_ns.size()) != N) {
    throw InputError("alignVisualInertial: " + std::to_string(t_ns.size()) + " timestamps for " + std::to_string(N) +
                     " keyframes");
  }
  for (int k = 0; k + 1 < N; ++k) {
    if (!(pre[k].deltaTime() > 0.0)) {
      throw InputError("alignVisualInertial: preintegration " + std::to_string(k) + " spans no time");
    }
  }
  const Eigen::Matrix3d R_c_b = T_b_c.rotationMatrix().transpose();
  std::vector<Eigen::Matrix3d> R_c0_b(N);
  for (int k = 0; k < N; ++k) R_c0_b[k] = T_c0_c[k].rotationMatrix() * R_c_b;

  // 1. Gyroscope bias.
  const Eigen::Vector3d bg = estimateGyroBias(R_c0_b, pre, o.gyro_bias_iterations);
  if (!bg.allFinite() || bg.norm() > o.max_gyro_bias) {
    return failWith(InitFailure::gyro_bias_failed, "gyro bias estimate |b_g| = " + std::to_string(bg.norm()) +
                                                       " rad/s > " + std::to_string(o.max_gyro_bias));
  }

  double rot_sq = 0.0;
  for (int k = 0; k + 1 < N; ++k) {
    rot_sq +=
        logSO3(pre[k].deltaQ().toRotationMatrix().transpose() * R_c0_b[k].transpose() * R_c0_b[k + 1]).squaredNorm();
  }
  const double rot_rms_deg = std::sqrt(rot_sq / (N - 1)) * 180.0 / M_PI;
  if (!(rot_rms_deg <= o.max_rotation_residual_deg)) {
    VisualInertialAlignmentResult f =
        failWith(InitFailure::gyro_bias_failed, "visual rotations disagree with the gyroscope: RMS " +
                                                    std::to_string(rot_rms_deg) + " deg > " +
                                                    std::to_string(o.max_rotation_residual_deg) + " deg");
    f.rotation_residual_deg = rot_rms_deg;
    return f;
  }

  // 2. Health check: scale and gravity free.
  VisualInertialAlignmentResult res;
  res.rotation_residual_deg = rot_rms_deg;
  {
    const LinearSystem s = buildSystem(T_c0_c, pre, T_b_c, GravityModel{}, true, o.free_lever_arm_in_check);
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr = s.A.colPivHouseholderQr();
    const Eigen::VectorXd x = qr.solve(s.b);
    res.free_gravity_norm = x.segment<3>(3 * N).norm();
    res.free_scale = x(3 * N + 3);
    // The calibration's share: δx = −A⁺ (∂r/∂c) δc, its scale row scaled by the stated σ.
    if (o.scale_check_rotation_std_deg > 0.0 || o.scale_check_time_offset_std_s > 0.0) {
      const Eigen::Matrix<double, Eigen::Dynamic, 4> J = calibrationJacobian(T_c0_c, pre, T_b_c, x, 3 * N + 3);
      const Eigen::MatrixXd dx = qr.solve(Eigen::MatrixXd(J));
      const double sr = o.scale_check_rotation_std_deg * M_PI / 180.0;
      const double st = o.scale_check_time_offset_std_s;
      const double var =
          sr * sr * dx.block(3 * N + 3, 0, 1, 3).squaredNorm() + st * st * dx(3 * N + 3, 3) * dx(3 * N + 3, 3);
      res.free_scale_calibration_std = std::sqrt(var);
    }
    // σ_s from (AᵀA)⁻¹ scaled by the residual's variance per degree of freedom.
    const Eigen::Index dof = s.A.rows() - s.A.cols();
    if (dof > 0) {
      const double sigma2 = (s.A * x - s.b).squaredNorm() / static_cast<double>(dof);
      const Eigen::MatrixXd AtA = s.A.transpose() * s.A;
      const Eigen::VectorXd e_s = Eigen::VectorXd::Unit(s.A.cols(), 3 * N + 3);
      res.free_scale_std = std::sqrt(std::max(0.0, sigma2 * AtA.ldlt().solve(e_s)(3 * N + 3)));
    }
  }
  const auto healthFail = [&](InitFailure f, const std::string& msg) {
    VisualInertialAlignmentResult r = failWith(f, msg);
    r.free_scale = res.free_scale;
    r.free_gravity_norm = res.free_gravity_norm;
    r.free_scale_std = res.free_scale_std;
    r.free_scale_calibration_std = res.free_scale_calibration_std;
    r.rotation_residual_deg = res.rotation_residual_deg;
    r.gyro_bias = bg;
    return r;
  };
  const double scale_error = std::abs(res.free_scale - 1.0);
  double mean_translation = 0.0;
  for (int k = 0; k + 1 < N; ++k) mean_translation += (T_c0_c[k + 1].translation() - T_c0_c[k].translation()).norm();
  mean_translation /= static_cast<double>(N - 1);
  const bool scale_testable = mean_translation >= o.min_scale_check_translation_m;
  const double scale_std = std::hypot(res.free_scale_std, res.free_scale_calibration_std);
  if (scale_testable &&
      (!std::isfinite(res.free_scale) || (scale_error > o.max_scale_error && !(scale_error <= 3.0 * scale_std)))) {
    return healthFail(InitFailure::scale_check_failed,
                      "free scale estimate " + std::to_string(res.free_scale) + " ± " + std::to_string(scale_std) +
                          " (noise " + std::to_string(res.free_scale_std) + ", calibration " +
                          std::to_string(res.free_scale_calibration_std) + ") differs from 1 by more than " +
                          std::to_string(o.max_scale_error) + " and three standard deviations");
  }
  if (!std::isfinite(res.free_gravity_norm) || std::abs(res.free_gravity_norm - o.g_norm) > o.max_gravity_norm_error) {
    return healthFail(InitFailure::gravity_norm_check_failed,
                      "free gravity estimate |g| = " + std::to_string(res.free_gravity_norm) + " m/s², expected " +
                          std::to_string(o.g_norm) + " ± " + std::to_string(o.max_gravity_norm_error));
  }

  // 3. Scale fixed to 1 (metric depth); gravity free, then on the sphere |g| = g_norm.
  Eigen::VectorXd x;
  Eigen::Vector3d g;
  {
    const LinearSystem s = buildSystem(T_c0_c, pre, T_b_c, GravityModel{}, false);
    x = s.A.colPivHouseholderQr().solve(s.b);
    g = x.segment<3>(3 * N);
  }
  double rms = 0.0;
  for (int it = 0; it < o.gravity_refine_iterations; ++it) {
    GravityModel gm;
    gm.tangent = true;
    gm.g0 = o.g_norm * g.normalized();
    gm.B = tangentBasis(gm.g0);
    const LinearSystem s = buildSystem(T_c0_c, pre, T_b_c, gm, false);
    x = s.A.colPivHouseholderQr().solve(s.b);
    g = o.g_norm * (gm.g0 + gm.B * x.segment<2>(3 * N)).normalized();
    rms = std::sqrt((s.A * x - s.b).squaredNorm() / static_cast<double>(s.b.size()));
    if (it + 1 == o.gravity_refine_iterations) {
      res.gravity_tilt_std_deg = gravityTiltStdDeg(s, x, 3 * N, o.g_norm);
    }
  }
  res.residual_rms = rms;
  if (!x.allFinite() || rms > o.max_residual_rms) {
    VisualInertialAlignmentResult f =
        failWith(InitFailure::alignment_residual_too_large,
                 "alignment residual RMS " + std::to_string(rms) + " > " + std::to_string(o.max_residual_rms));
    f.residual_rms = rms;
    f.free_scale = res.free_scale;
    f.free_gravity_norm = res.free_gravity_norm;
    return f;
  }
  if (!(res.gravity_tilt_std_deg <= o.max_gravity_tilt_std_deg)) {
    VisualInertialAlignmentResult f =
        failWith(InitFailure::gravity_not_observable,
                 "gravity direction known to " + std::to_string(res.gravity_tilt_std_deg) + " deg (1 sigma) > " +
                     std::to_string(o.max_gravity_tilt_std_deg) + " deg: the window does not observe it yet");
    f.residual_rms = rms;
    f.free_scale = res.free_scale;
    f.free_gravity_norm = res.free_gravity_norm;
    f.gravity_tilt_std_deg = res.gravity_tilt_std_deg;
    return f;
  }

  // 4. States in W.
  const Eigen::Matrix3d R_w_c0 = gravityAlignedRotation(g, R_c0_b[0]);
  const Eigen::Vector3d p_c_b = -(R_c_b * T_b_c.translation());
  const auto bodyPosition = [&](int k) {
    return Eigen::Vector3d(T_c0_c[k].translation() + T_c0_c[k].rotationMatrix() * p_c_b);
  };
  const Eigen::Vector3d p0 = bodyPosition(0);
  res.T_w_c0 = Transform(R_w_c0, Eigen::Vector3d(-(R_w_c0 * p0)));
  res.states.resize(N);
  for (int k = 0; k < N; ++k) {
    NavState& st = res.states[k];
    st.t_ns = t_ns.empty() ? (k == 0 ? pre[0].startTimeNs() : pre[k - 1].endTimeNs()) : t_ns[k];
    st.q_w_b = Eigen::Quaterniond(R_w_c0 * R_c0_b[k]).normalized();
    st.p_w_b = R_w_c0 * (bodyPosition(k) - p0);
    st.v_w_b = R_w_c0 * x.segment<3>(3 * k);
    st.gyro_bias = bg;
    st.accel_bias = pre.front().linearizationAccelBias();
  }
  res.gyro_bias = bg;
  res.gravity_c0 = g;
  res.ok = true;
  res.message = "ok";
  return res;
}

}  // namespace rgbdvio
