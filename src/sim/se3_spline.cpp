#include <rgbdvio/sim/se3_spline.h>

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

namespace rgbdvio::sim {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Cumulative cubic basis λ1..λ3 (λ0 = 1) and the ordinary basis B0..B3 at u.
template <typename T>
void cumulativeBasis(T u, T lambda[3]) {
  const T u2 = u * u;
  const T u3 = u2 * u;
  lambda[0] = (T(5) + T(3) * u - T(3) * u2 + u3) / T(6);
  lambda[1] = (T(1) + T(3) * u + T(3) * u2 - T(2) * u3) / T(6);
  lambda[2] = u3 / T(6);
}

template <typename T>
void uniformBasis(T u, T b[4]) {
  const T u2 = u * u;
  const T u3 = u2 * u;
  const T w = T(1) - u;
  b[0] = w * w * w / T(6);
  b[1] = (T(3) * u3 - T(6) * u2 + T(4)) / T(6);
  b[2] = (-T(3) * u3 + T(3) * u2 + T(3) * u + T(1)) / T(6);
  b[3] = u3 / T(6);
}

// Quaternions below are arrays in Ceres' (w, x, y, z) order.
template <typename T>
void conjugate(const T* q, T* out) {
  out[0] = q[0];
  out[1] = -q[1];
  out[2] = -q[2];
  out[3] = -q[3];
}

// Log(aᵀ b) as a rotation vector.
template <typename T>
void relativeLog(const T* a, const T* b, T* phi) {
  T ac[4];
  T rel[4];
  conjugate(a, ac);
  ceres::QuaternionProduct(ac, b, rel);
  ceres::QuaternionToAngleAxis(rel, phi);
}

// R(u) of one segment from its four control rotations (Ceres order).
template <typename T>
void segmentRotation(const T* const q[4], double u, T* out) {
  double lambda[3];
  cumulativeBasis(u, lambda);
  T acc[4] = {q[0][0], q[0][1], q[0][2], q[0][3]};
  for (int j = 1; j <= 3; ++j) {
    T d[3];
    relativeLog(q[j - 1], q[j], d);
    const T scaled[3] = {T(lambda[j - 1]) * d[0], T(lambda[j - 1]) * d[1], T(lambda[j - 1]) * d[2]};
    T e[4];
    ceres::AngleAxisToQuaternion(scaled, e);
    T next[4];
    ceres::QuaternionProduct(acc, e, next);
    std::copy(next, next + 4, acc);
  }
  std::copy(acc, acc + 4, out);
}

// Residual of one trajectory sample: [Log(R_measᵀ R(t))/σ_r, (p(t) − p_meas)/σ_p].
struct SampleResidual {
  SampleResidual(double u, const Quaterniond& q_meas, const Vector3d& p_meas, double inv_sigma_r, double inv_sigma_p)
      : u_(u), p_meas_(p_meas), inv_sigma_r_(inv_sigma_r), inv_sigma_p_(inv_sigma_p) {
    q_meas_conj_[0] = q_meas.w();
    q_meas_conj_[1] = -q_meas.x();
    q_meas_conj_[2] = -q_meas.y();
    q_meas_conj_[3] = -q_meas.z();
  }

  template <typename T>
  bool operator()(const T* q0, const T* q1, const T* q2, const T* q3, const T* p0, const T* p1, const T* p2,
                  const T* p3, T* residual) const {
    const T* const q[4] = {q0, q1, q2, q3};
    T r[4];
    segmentRotation(q, u_, r);
    T mq[4] = {T(q_meas_conj_[0]), T(q_meas_conj_[1]), T(q_meas_conj_[2]), T(q_meas_conj_[3])};
    T err[4];
    ceres::QuaternionProduct(mq, r, err);
    T phi[3];
    ceres::QuaternionToAngleAxis(err, phi);
    double b[4];
    uniformBasis(u_, b);
    for (int k = 0; k < 3; ++k) {
      residual[k] = phi[k] * T(inv_sigma_r_);
      const T p = T(b[0]) * p0[k] + T(b[1]) * p1[k] + T(b[2]) * p2[k] + T(b[3]) * p3[k];
      residual[3 + k] = (p - T(p_meas_[k])) * T(inv_sigma_p_);
    }
    return true;
  }

  double u_;
  double q_meas_conj_[4];
  Vector3d p_meas_;
  double inv_sigma_r_;
  double inv_sigma_p_;
};

// Smoothness prior on three consecutive control points: the second difference of the relative
// rotations and of the positions, i.e. Δt² times the angular and linear acceleration at a knot.
struct SmoothnessResidual {
  SmoothnessResidual(double w_rot, double w_pos) : w_rot_(w_rot), w_pos_(w_pos) {}

  template <typename T>
  bool operator()(const T* qa, const T* qb, const T* qc, const T* pa, const T* pb, const T* pc, T* residual) const {
    T d1[3];
    T d2[3];
    relativeLog(qa, qb, d1);
    relativeLog(qb, qc, d2);
    for (int k = 0; k < 3; ++k) {
      residual[k] = (d2[k] - d1[k]) * T(w_rot_);
      residual[3 + k] = (pa[k] - T(2) * pb[k] + pc[k]) * T(w_pos_);
    }
    return true;
  }

  double w_rot_;
  double w_pos_;
};

// Pose of a trajectory at time t by interpolation between its samples (clamped at the ends).
Transform interpolateTrajectory(const Trajectory& traj, int64_t t_ns) {
  if (t_ns <= traj.front().t_ns) return traj.front().T_w_b;
  if (t_ns >= traj.back().t_ns) return traj.back().T_w_b;
  const auto it =
      std::lower_bound(traj.begin(), traj.end(), t_ns, [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return interpolate(a.T_w_b, b.T_w_b, s);
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

}  // namespace

void Se3SplineFitOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(std::string("Se3SplineFitOptions: ") + name + " must be finite and positive, got " + fmt(v));
    }
  };
  positive(knot_interval_s, "knot_interval_s");
  positive(max_gap_s, "max_gap_s");
  positive(position_sigma_m, "position_sigma_m");
  positive(rotation_sigma_rad, "rotation_sigma_rad");
  positive(accel_sigma_mps2, "accel_sigma_mps2");
  positive(angular_accel_sigma_radps2, "angular_accel_sigma_radps2");
  if (max_iterations < 1) {
    throw ConfigError("Se3SplineFitOptions: max_iterations must be at least 1, got " + std::to_string(max_iterations));
  }
}

Se3Spline::Se3Spline(double t0_s, double knot_interval_s, std::vector<Quaterniond> rotations,
                     std::vector<Vector3d> positions)
    : t0_(t0_s), dt_(knot_interval_s), rotations_(std::move(rotations)), positions_(std::move(positions)) {
  if (rotations_.size() != positions_.size() || positions_.size() < 4) {
    throw InputError("Se3Spline: need at least 4 control points and as many rotations as positions, got " +
                     std::to_string(rotations_.size()) + " rotations and " + std::to_string(positions_.size()) +
                     " positions");
  }
  if (!std::isfinite(t0_) || !std::isfinite(dt_) || dt_ <= 0.0) {
    throw InputError("Se3Spline: start time must be finite and the knot interval positive, got t0 = " + fmt(t0_) +
                     ", dt = " + fmt(dt_));
  }
  for (auto& q : rotations_) q.normalize();
}

void Se3Spline::locate(double t_s, size_t* segment, double* u) const {
  const double s = std::clamp((t_s - t0_) / dt_, 0.0, static_cast<double>(numSegments()));
  size_t i = static_cast<size_t>(std::floor(s));
  if (i >= numSegments()) i = numSegments() - 1;
  *segment = i;
  *u = std::clamp(s - static_cast<double>(i), 0.0, 1.0);
}

Vector3d Se3Spline::position(double t_s) const {
  size_t i = 0;
  double u = 0.0;
  locate(t_s, &i, &u);
  double b[4];
  uniformBasis(u, b);
  return b[0] * positions_[i] + b[1] * positions_[i + 1] + b[2] * positions_[i + 2] + b[3] * positions_[i + 3];
}

Quaterniond Se3Spline::rotation(double t_s) const {
  size_t i = 0;
  double u = 0.0;
  locate(t_s, &i, &u);
  double lambda[3];
  cumulativeBasis(u, lambda);
  Quaterniond q = rotations_[i];
  for (int j = 1; j <= 3; ++j) {
    const Vector3d d = logQuaternion(rotations_[i + j - 1].conjugate() * rotations_[i + j]);
    q = q * expQuaternion(lambda[j - 1] * d);
  }
  return q.normalized();
}

Transform Se3Spline::pose(double t_s) const {
  return Transform(rotation(t_s), position(t_s));
}

SplineState Se3Spline::evaluate(double t_s) const {
  size_t i = 0;
  double u = 0.0;
  locate(t_s, &i, &u);
  const double inv_dt = 1.0 / dt_;
  const double inv_dt2 = inv_dt * inv_dt;

  // Position and its derivatives from the uniform basis (derivatives with respect to u).
  const double w = 1.0 - u;
  const double b[4] = {w * w * w / 6.0, (3.0 * u * u * u - 6.0 * u * u + 4.0) / 6.0,
                       (-3.0 * u * u * u + 3.0 * u * u + 3.0 * u + 1.0) / 6.0, u * u * u / 6.0};
  const double db[4] = {-0.5 * w * w, 1.5 * u * u - 2.0 * u, -1.5 * u * u + u + 0.5, 0.5 * u * u};
  const double ddb[4] = {w, 3.0 * u - 2.0, 1.0 - 3.0 * u, u};
  SplineState s;
  Vector3d p = Vector3d::Zero();
  for (int j = 0; j < 4; ++j) {
    p += b[j] * positions_[i + j];
    s.v_w += db[j] * inv_dt * positions_[i + j];
    s.a_w += ddb[j] * inv_dt2 * positions_[i + j];
  }

  // Rotation, ω_b and α_b by the cumulative recursion.
  double lambda[3];
  cumulativeBasis(u, lambda);
  const double dlambda[3] = {0.5 * w * w * inv_dt, (0.5 + u - u * u) * inv_dt, 0.5 * u * u * inv_dt};
  const double ddlambda[3] = {-w * inv_dt2, (1.0 - 2.0 * u) * inv_dt2, u * inv_dt2};
  Quaterniond q = rotations_[i];
  Vector3d omega = Vector3d::Zero();
  Vector3d alpha = Vector3d::Zero();
  for (int j = 0; j < 3; ++j) {
    const Vector3d d = logQuaternion(rotations_[i + j].conjugate() * rotations_[i + j + 1]);
    const Quaterniond A = expQuaternion(lambda[j] * d);
    const Eigen::Matrix3d At = A.toRotationMatrix().transpose();
    q = q * A;
    omega = At * omega + dlambda[j] * d;
    alpha = At * alpha + ddlambda[j] * d + dlambda[j] * omega.cross(d);
  }
  s.T_w_b = Transform(q.normalized(), p);
  s.omega_b = omega;
  s.alpha_b = alpha;
  return s;
}

Se3Spline Se3Spline::transformed(const Transform& T_new_w) const {
  std::vector<Quaterniond> rotations;
  std::vector<Vector3d> positions;
  rotations.reserve(rotations_.size());
  positions.reserve(positions_.size());
  for (size_t k = 0; k < rotations_.size(); ++k) {
    rotations.push_back((T_new_w.rotation() * rotations_[k]).normalized());
    positions.push_back(T_new_w * positions_[k]);
  }
  return Se3Spline(t0_, dt_, std::move(rotations), std::move(positions));
}

Trajectory Se3Spline::sample(double rate_hz) const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw InputError("Se3Spline::sample: rate must be positive, got " + fmt(rate_hz));
  }
  Trajectory out;
  const auto n = static_cast<size_t>(std::floor(duration() * rate_hz + 1e-9)) + 1;
  out.reserve(n);
  const int64_t t0_ns = secondsToNs(t0_);
  for (size_t k = 0; k < n; ++k) {
    const int64_t t_ns = t0_ns + secondsToNs(static_cast<double>(k) / rate_hz);
    const SplineState s = evaluate(nsToSeconds(t_ns));
    StampedPose sp;
    sp.t_ns = t_ns;
    sp.T_w_b = s.T_w_b;
    sp.v_w_b = s.v_w;
    out.push_back(sp);
  }
  return out;
}

Se3Spline Se3Spline::fit(const Trajectory& traj, const Se3SplineFitOptions& options, Se3SplineFitReport* report) {
  options.validate();
  if (traj.size() < 2) {
    throw InputError("Se3Spline::fit: need at least 2 poses, got " + std::to_string(traj.size()));
  }
  const auto wall_start = std::chrono::steady_clock::now();
  Se3SplineFitReport rep;
  rep.num_samples = traj.size();
  for (size_t k = 1; k < traj.size(); ++k) {
    if (traj[k].t_ns <= traj[k - 1].t_ns) {
      throw InputError("Se3Spline::fit: timestamps must increase, pose " + std::to_string(k) + " at " +
                       std::to_string(traj[k].t_ns) + " ns follows " + std::to_string(traj[k - 1].t_ns) + " ns");
    }
    const double gap = nsToSeconds(traj[k].t_ns - traj[k - 1].t_ns);
    if (gap > options.max_gap_s) {
      throw InputError(
          "Se3Spline::fit: gap of " + fmt(gap) + " s between poses at t = " + fmt(nsToSeconds(traj[k - 1].t_ns)) +
          " s and t = " + fmt(nsToSeconds(traj[k].t_ns)) + " s exceeds max_gap_s = " + fmt(options.max_gap_s));
    }
    rep.max_gap_s = std::max(rep.max_gap_s, gap);
    if (gap > options.knot_interval_s) ++rep.num_gaps_bridged;
  }

  // Times relative to the first pose keep full precision in the basis arguments.
  const int64_t t0_ns = traj.front().t_ns;
  const double t0 = nsToSeconds(t0_ns);
  const double dt = options.knot_interval_s;
  const double span = nsToSeconds(traj.back().t_ns - t0_ns);
  const auto num_segments = std::max<size_t>(1, static_cast<size_t>(std::ceil(span / dt - 1e-9)));
  const size_t n = num_segments + 3;

  // Control point k sits at t0 + (k − 1)Δt: start from the interpolated trajectory there.
  std::vector<std::array<double, 4>> q(n);
  std::vector<std::array<double, 3>> p(n);
  Quaterniond previous = traj.front().T_w_b.rotation();
  for (size_t k = 0; k < n; ++k) {
    const double tk = (static_cast<double>(k) - 1.0) * dt;
    const Transform T = interpolateTrajectory(traj, t0_ns + secondsToNs(tk));
    Quaterniond qk = T.rotation();
    if (qk.dot(previous) < 0.0) qk.coeffs() *= -1.0;  // keep the sign continuous
    previous = qk;
    q[k] = {qk.w(), qk.x(), qk.y(), qk.z()};
    p[k] = {T.translation().x(), T.translation().y(), T.translation().z()};
  }

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::QuaternionManifold quaternion_manifold;
  for (const StampedPose& sp : traj) {
    const double s = std::min(nsToSeconds(sp.t_ns - t0_ns) / dt, static_cast<double>(num_segments));
    size_t i = std::min(static_cast<size_t>(std::floor(s)), num_segments - 1);
    const double u = std::clamp(s - static_cast<double>(i), 0.0, 1.0);
    auto* cost = new ceres::AutoDiffCostFunction<SampleResidual, 6, 4, 4, 4, 4, 3, 3, 3, 3>(
        new SampleResidual(u, sp.T_w_b.rotation(), sp.T_w_b.translation(), 1.0 / options.rotation_sigma_rad,
                           1.0 / options.position_sigma_m));
    problem.AddResidualBlock(cost, nullptr, q[i].data(), q[i + 1].data(), q[i + 2].data(), q[i + 3].data(), p[i].data(),
                             p[i + 1].data(), p[i + 2].data(), p[i + 3].data());
  }
  const double w_rot = 1.0 / (options.angular_accel_sigma_radps2 * dt * dt);
  const double w_pos = 1.0 / (options.accel_sigma_mps2 * dt * dt);
  for (size_t k = 1; k + 1 < n; ++k) {
    auto* cost =
        new ceres::AutoDiffCostFunction<SmoothnessResidual, 6, 4, 4, 4, 3, 3, 3>(new SmoothnessResidual(w_rot, w_pos));
    problem.AddResidualBlock(cost, nullptr, q[k - 1].data(), q[k].data(), q[k + 1].data(), p[k - 1].data(), p[k].data(),
                             p[k + 1].data());
  }
  for (size_t k = 0; k < n; ++k) problem.SetManifold(q[k].data(), &quaternion_manifold);

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;  // deterministic and polite on a shared machine
  solver_options.function_tolerance = 1e-10;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw InputError("Se3Spline::fit: the least-squares solve failed: " + summary.BriefReport());
  }

  std::vector<Quaterniond> rotations(n);
  std::vector<Vector3d> positions(n);
  for (size_t k = 0; k < n; ++k) {
    rotations[k] = Quaterniond(q[k][0], q[k][1], q[k][2], q[k][3]).normalized();
    positions[k] = Vector3d(p[k][0], p[k][1], p[k][2]);
  }
  Se3Spline spline(t0, dt, std::move(rotations), std::move(positions));

  double sum_p2 = 0.0;
  double sum_r2 = 0.0;
  for (const StampedPose& sp : traj) {
    const Transform T = spline.pose(nsToSeconds(sp.t_ns));
    const double ep = (T.translation() - sp.T_w_b.translation()).norm();
    const double er = rotationAngle(T.rotation(), sp.T_w_b.rotation());
    sum_p2 += ep * ep;
    sum_r2 += er * er;
    rep.max_position_error_m = std::max(rep.max_position_error_m, ep);
    rep.max_rotation_error_rad = std::max(rep.max_rotation_error_rad, er);
  }
  rep.num_control_points = n;
  rep.rms_position_error_m = std::sqrt(sum_p2 / static_cast<double>(traj.size()));
  rep.rms_rotation_error_rad = std::sqrt(sum_r2 / static_cast<double>(traj.size()));
  rep.iterations = static_cast<int>(summary.iterations.size());
  rep.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (report != nullptr) *report = rep;
  return spline;
}

KnotIntervalChoice chooseKnotInterval(const Trajectory& traj, const std::vector<double>& candidates,
                                      const Se3SplineFitOptions& base) {
  if (candidates.empty()) throw InputError("chooseKnotInterval: no candidate knot intervals");
  if (traj.size() < 8) throw InputError("chooseKnotInterval: need at least 8 poses, got " + std::to_string(traj.size()));
  Trajectory fitted;
  Trajectory held_out;
  for (size_t k = 0; k < traj.size(); ++k) (k % 2 == 0 ? fitted : held_out).push_back(traj[k]);
  KnotIntervalChoice choice;
  double best = std::numeric_limits<double>::infinity();
  for (double dt : candidates) {
    Se3SplineFitOptions options = base;
    options.knot_interval_s = dt;
    options.max_gap_s = 2.0 * base.max_gap_s;  // every other pose: gaps double
    const Se3Spline spline = Se3Spline::fit(fitted, options);
    KnotIntervalCandidate c;
    c.knot_interval_s = dt;
    double sp = 0.0;
    double sr = 0.0;
    size_t n = 0;
    for (const StampedPose& sample : held_out) {
      const double t = nsToSeconds(sample.t_ns);
      if (t < spline.startTime() || t > spline.endTime()) continue;
      const Transform T = spline.pose(t);
      sp += (T.translation() - sample.T_w_b.translation()).squaredNorm();
      const double angle = rotationAngle(T.rotation(), sample.T_w_b.rotation());
      sr += angle * angle;
      ++n;
    }
    if (n == 0) continue;
    c.held_out_position_rms_m = std::sqrt(sp / static_cast<double>(n));
    c.held_out_rotation_rms_rad = std::sqrt(sr / static_cast<double>(n));
    c.score = std::hypot(c.held_out_position_rms_m / base.position_sigma_m,
                         c.held_out_rotation_rms_rad / base.rotation_sigma_rad);
    choice.candidates.push_back(c);
    if (c.score < best) {
      best = c.score;
      choice.knot_interval_s = dt;
    }
  }
  if (choice.candidates.empty()) throw InputError("chooseKnotInterval: no held-out pose inside any fit");
  return choice;
}

}  // namespace rgbdvio::sim
