#include <rgbdvio/sim/gravity.h>

#include <rgbdvio/error.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdlib>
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
