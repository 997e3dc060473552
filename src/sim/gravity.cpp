#include <rgbdvio/sim/gravity.h>

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace rgbdvio::sim {

Eigen::Quaterniond gravityAlignedRotation(const Eigen::Vector3d& gravity_dir_t) {
  const double n = gravity_dir_t.norm();
  if (!gravity_dir_t.allFinite() || n < 1e-9) {
    throw InputError("gravity direction must be a finite non-zero vector");
  }
  // FromTwoVectors handles the antiparallel case (ĝ = +z) with a half turn.
  return Eigen::Quaterniond::FromTwoVectors(gravity_dir_t / n, Eigen::Vector3d(0.0, 0.0, -1.0)).normalized();
}

Eigen::Vector3d parseVector3(const std::string& text, const std::string& what) {
  Eigen::Vector3d v;
  std::stringstream ss(text);
  std::string item;
  int k = 0;
  while (std::getline(ss, item, ',')) {
    if (k >= 3) throw InputError(what + ": expected three comma-separated numbers X,Y,Z, got '" + text + "'");
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x)) {
      throw InputError(what + ": '" + item + "' in '" + text + "' is not a number");
    }
    v(k++) = x;
  }
  if (k != 3) throw InputError(what + ": expected three comma-separated numbers X,Y,Z, got '" + text + "'");
  return v;
}

Transform alignPointsSE3(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size() || src.size() < 3) {
    throw InputError("alignPointsSE3: need at least 3 point pairs of equal count, got " + std::to_string(src.size()) +
                     " and " + std::to_string(dst.size()));
  }
  const double inv_n = 1.0 / static_cast<double>(src.size());
  Eigen::Vector3d mu_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d mu_d = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < src.size(); ++k) {
    mu_s += src[k];
    mu_d += dst[k];
  }
  mu_s *= inv_n;
  mu_d *= inv_n;
  // Cross-covariance Σ = (1/n) Σ (d − μ_d)(s − μ_s)ᵀ = U D Vᵀ; R = U S Vᵀ with S fixing det R = +1.
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < src.size(); ++k) sigma += (dst[k] - mu_d) * (src[k] - mu_s).transpose();
  sigma *= inv_n;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) S(2, 2) = -1.0;
  const Eigen::Matrix3d R = svd.matrixU() * S * svd.matrixV().transpose();
  return Transform(R, mu_d - R * mu_s);
}

PeerGravityResult gravityFromPeer(const Trajectory& gt, const Trajectory& peer, double max_time_diff_s) {
  if (gt.empty() || peer.empty()) throw InputError("gravityFromPeer: empty trajectory");
  const auto max_dt_ns = static_cast<int64_t>(std::llround(max_time_diff_s * 1e9));
  std::vector<Eigen::Vector3d> src;
  std::vector<Eigen::Vector3d> dst;
  // Nearest ground-truth pose for every peer pose (both sorted by time).
  size_t j = 0;
  for (const StampedPose& pp : peer) {
    while (j + 1 < gt.size() && std::llabs(gt[j + 1].t_ns - pp.t_ns) <= std::llabs(gt[j].t_ns - pp.t_ns)) ++j;
    if (std::llabs(gt[j].t_ns - pp.t_ns) <= max_dt_ns) {
      src.push_back(gt[j].T_w_b.translation());
      dst.push_back(pp.T_w_b.translation());
    }
  }
  if (src.size() < 3) {
    throw InputError("gravityFromPeer: only " + std::to_string(src.size()) +
                     " poses associate within the time tolerance; are both trajectories on the same clock?");
  }
  PeerGravityResult out;
  out.T_g_t = alignPointsSE3(src, dst);
  out.matched = src.size();
  double sum2 = 0.0;
  for (size_t k = 0; k < src.size(); ++k) sum2 += (out.T_g_t * src[k] - dst[k]).squaredNorm();
  out.alignment_rmse_m = std::sqrt(sum2 / static_cast<double>(src.size()));
  out.gravity_dir_t = out.T_g_t.rotation().conjugate() * Eigen::Vector3d(0.0, 0.0, -1.0);
  return out;
}

}  // namespace rgbdvio::sim

namespace rgbdvio::sim {
namespace {

// The 24 rotations that map the coordinate axes onto (signed) coordinate axes.
std::vector<Eigen::Matrix3d> axisAlignedRotations() {
  std::vector<Eigen::Matrix3d> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int c = 0; c < 3; ++c) R(p[c], c) = (signs >> c) & 1 ? -1.0 : 1.0;
      if (R.determinant() > 0.0) out.push_back(R);
    }
  }
  return out;
}

struct GravityState {
  Eigen::Matrix3d R_c_a = Eigen::Matrix3d::Identity();
  Eigen::Vector3d g_t = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
};

double gravityCost(const std::vector<AccelerometerObservation>& obs, const GravityState& s) {
  double cost = 0.0;
  for (const auto& o : obs) {
    const Eigen::Vector3d r =
        s.R_c_a.transpose() * (o.q_t_c.conjugate() * (o.accel_t - s.g_t)) + s.b_a - o.specific_force_a;
    cost += r.squaredNorm();
  }
  return cost;
}

// For a fixed R_c_a the residual is linear in (g_t, b_a): solve it directly.
void solveLinearPart(const std::vector<AccelerometerObservation>& obs, GravityState* s) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& o : obs) {
    const Eigen::Matrix3d A = s->R_c_a.transpose() * o.q_t_c.conjugate().toRotationMatrix();
    Eigen::Matrix<double, 3, 6> J;
    J << -A, Eigen::Matrix3d::Identity();
    const Eigen::Vector3d y = o.specific_force_a - A * o.accel_t;  // J x = y
    H += J.transpose() * J;
    rhs += J.transpose() * y;
  }
  const Eigen::Matrix<double, 6, 1> x = H.ldlt().solve(rhs);
  s->g_t = x.head<3>();
  s->b_a = x.tail<3>();
}

// Gauss-Newton on (δθ of R_c_a ← R_c_a Exp(δθ), g_t, b_a), with step halving.
void refineGravity(const std::vector<AccelerometerObservation>& obs, GravityState* s) {
  double cost = gravityCost(obs, *s);
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix<double, 9, 9> H = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> grad = Eigen::Matrix<double, 9, 1>::Zero();
    for (const auto& o : obs) {
      const Eigen::Matrix3d R_c_t = o.q_t_c.conjugate().toRotationMatrix();
      const Eigen::Vector3d f_pred = s->R_c_a.transpose() * (R_c_t * (o.accel_t - s->g_t));
      const Eigen::Vector3d r = f_pred + s->b_a - o.specific_force_a;
      Eigen::Matrix<double, 3, 9> J;
      J << skew(f_pred), -s->R_c_a.transpose() * R_c_t, Eigen::Matrix3d::Identity();
      H += J.transpose() * J;
      grad += J.transpose() * r;
    }
    const Eigen::Matrix<double, 9, 1> dx = -H.ldlt().solve(grad);
    if (!dx.allFinite()) return;
    double step = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 8 && !improved; ++halving, step *= 0.5) {
      GravityState trial = *s;
      trial.R_c_a = s->R_c_a * expSO3(step * dx.head<3>());
      trial.g_t += step * dx.segment<3>(3);
      trial.b_a += step * dx.tail<3>();
      const double c = gravityCost(obs, trial);
      if (c < cost) {
        *s = trial;
        improved = cost - c > 1e-12 * cost;
        cost = c;
        if (!improved) return;
      }
    }
    if (!improved) return;
  }
}

void checkObservations(const std::vector<AccelerometerObservation>& obs) {
  if (obs.size() < 10) {
    throw InputError("fitAccelerometerGravity: need at least 10 accelerometer samples, got " +
                     std::to_string(obs.size()));
  }
  for (const auto& o : obs) {
    if (!o.specific_force_a.allFinite() || !o.accel_t.allFinite() || !o.q_t_c.coeffs().allFinite()) {
      throw InputError("fitAccelerometerGravity: a sample has a non-finite value");
    }
  }
}

AccelerometerGravityFit summarize(const std::vector<AccelerometerObservation>& obs, const GravityState& best) {
  AccelerometerGravityFit fit;
  fit.gravity_t = best.g_t;
  fit.q_c_a = Eigen::Quaterniond(best.R_c_a).normalized();
  fit.accel_bias = best.b_a;
  fit.samples = obs.size();
  fit.rms_residual_mps2 = std::sqrt(gravityCost(obs, best) / static_cast<double>(obs.size()));
  // Spread of gravity as the camera saw it: the largest angle from its mean direction.
  const Eigen::Vector3d g_dir = best.g_t.normalized();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& o : obs) mean += o.q_t_c.conjugate() * g_dir;
  mean.normalize();
  double spread = 0.0;
  for (const auto& o : obs) {
    const double c = std::clamp(mean.dot(o.q_t_c.conjugate() * g_dir), -1.0, 1.0);
    spread = std::max(spread, std::acos(c));
  }
  fit.attitude_spread_deg = spread * 180.0 / M_PI;
  return fit;
}

}  // namespace

AccelerometerGravityFit fitAccelerometerGravity(const std::vector<AccelerometerObservation>& obs) {
  checkObservations(obs);
  GravityState best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& start : axisAlignedRotations()) {
    GravityState s;
    s.R_c_a = start;
    solveLinearPart(obs, &s);
    refineGravity(obs, &s);
    const double c = gravityCost(obs, s);
    if (c < best_cost) {
      best_cost = c;
      best = s;
    }
  }
  return summarize(obs, best);
}

AccelerometerGravityFit refineAccelerometerGravity(const std::vector<AccelerometerObservation>& obs,
                                                   const AccelerometerGravityFit& start) {
  checkObservations(obs);
  GravityState s;
  s.R_c_a = start.q_c_a.toRotationMatrix();
  s.g_t = start.gravity_t;
  s.b_a = start.accel_bias;
  refineGravity(obs, &s);
  return summarize(obs, s);
}

}  // namespace rgbdvio::sim
