#include <rgbdvio/frontend/patch_template.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

namespace rgbdvio {
namespace {

// Samples the (2 half + 1)² grid centred on uv, bilinearly; false when a sample leaves the image.
bool sampleGrid(const cv::Mat& grey, const Eigen::Vector2d& uv, int half, std::vector<float>* out) {
  const double x0 = uv.x() - half;
  const double y0 = uv.y() - half;
  const int side = 2 * half + 1;
  if (!(x0 >= 0.0) || !(y0 >= 0.0) || x0 + side >= grey.cols - 1 || y0 + side >= grey.rows - 1) return false;
  const int ix = static_cast<int>(x0);
  const int iy = static_cast<int>(y0);
  const float ax = static_cast<float>(x0 - ix);
  const float ay = static_cast<float>(y0 - iy);
  const float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
  out->resize(static_cast<size_t>(side) * side);
  for (int r = 0; r < side; ++r) {
    const uchar* row0 = grey.ptr<uchar>(iy + r) + ix;
    const uchar* row1 = grey.ptr<uchar>(iy + r + 1) + ix;
    float* o = out->data() + static_cast<size_t>(r) * side;
    for (int c = 0; c < side; ++c) o[c] = w00 * row0[c] + w01 * row0[c + 1] + w10 * row1[c] + w11 * row1[c + 1];
  }
  return true;
}

// Samples uv + A (x, y) for the (2 half + 1)² offsets (x, y), bilinearly; false outside the image.
// The column terms uv + A (x, 0) are computed once per patch and the row terms A (0, y) once per
// row: the same operations in the same order as uv + A00 x + A01 y per sample, so the same bits.
bool sampleWarped(const cv::Mat& grey, const Eigen::Vector2d& uv, const Eigen::Matrix2d& A, int half,
                  std::vector<float>* out) {
  const int side = 2 * half + 1;
  const double reach = half * (std::abs(A(0, 0)) + std::abs(A(0, 1)) + std::abs(A(1, 0)) + std::abs(A(1, 1)));
  if (!(uv.x() - reach >= 0.0) || !(uv.y() - reach >= 0.0) || uv.x() + reach >= grey.cols - 1 ||
      uv.y() + reach >= grey.rows - 1) {
    return false;
  }
  constexpr int kMaxSide = 64;
  double col_x[kMaxSide], col_y[kMaxSide];
  if (side > kMaxSide) return false;
  for (int c = 0; c < side; ++c) {
    const double x = c - half;
    col_x[c] = uv.x() + A(0, 0) * x;
    col_y[c] = uv.y() + A(1, 0) * x;
  }
  out->resize(static_cast<size_t>(side) * side);
  const uchar* data = grey.data;
  const size_t step = grey.step[0];
  for (int r = 0; r < side; ++r) {
    const double y = r - half;
    const double row_x = A(0, 1) * y, row_y = A(1, 1) * y;
    float* o = out->data() + static_cast<size_t>(r) * side;
    for (int c = 0; c < side; ++c) {
      const double px = col_x[c] + row_x;
      const double py = col_y[c] + row_y;
      const int ix = static_cast<int>(px), iy = static_cast<int>(py);
      const float ax = static_cast<float>(px - ix), ay = static_cast<float>(py - iy);
      const uchar* row0 = data + static_cast<size_t>(iy) * step + ix;
      const uchar* row1 = row0 + step;
      o[c] = (1 - ax) * (1 - ay) * row0[0] + ax * (1 - ay) * row0[1] + (1 - ax) * ay * row1[0] + ax * ay * row1[1];
    }
  }
  return true;
}

// Mean and standard deviation of the inner (2 radius + 1)² samples of a grid of side `side`.
bool innerStats(const std::vector<float>& g, int side, int margin, double* mean, double* stddev) {
  double s = 0.0, s2 = 0.0;
  int n = 0;
  for (int r = margin; r < side - margin; ++r) {
    for (int c = margin; c < side - margin; ++c) {
      const double v = g[static_cast<size_t>(r) * side + c];
      s += v;
      s2 += v * v;
      ++n;
    }
  }
  *mean = s / n;
  const double var = s2 / n - *mean * *mean;
  *stddev = var > 0.0 ? std::sqrt(var) : 0.0;
  return *stddev > 1.0;  // grey levels: below one the patch is flat but for noise
}

}  // namespace

PatchTemplate::PatchTemplate(const cv::Mat& grey, const Eigen::Vector2d& uv, int radius) : radius_(radius) {
  std::vector<float> g;  // one sample more on every side, for the central differences
  const int side = 2 * radius + 3;
  double mean = 0.0, stddev = 0.0;
  if (radius < 1 || radius > 31 || grey.type() != CV_8UC1 || !sampleGrid(grey, uv, radius + 1, &g) ||
      !innerStats(g, side, 1, &mean, &stddev)) {
    return;
  }
  const int n = 2 * radius + 1;
  values_.resize(static_cast<size_t>(n) * n);
  gx_.resize(values_.size());
  gy_.resize(values_.size());
  const float m = static_cast<float>(mean), inv = static_cast<float>(1.0 / stddev);
  Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const auto at = [&](int rr, int cc) { return g[static_cast<size_t>(rr) * side + cc]; };
      const size_t k = static_cast<size_t>(r) * n + c;
      values_[k] = (at(r + 1, c + 1) - m) * inv;
      gx_[k] = 0.5f * (at(r + 1, c + 2) - at(r + 1, c)) * inv;
      gy_[k] = 0.5f * (at(r + 2, c + 1) - at(r, c + 1)) * inv;
      h(0, 0) += gx_[k] * gx_[k];
      h(0, 1) += gx_[k] * gy_[k];
      h(1, 1) += gy_[k] * gy_[k];
    }
  }
  h(1, 0) = h(0, 1);
  // A patch without texture in one direction cannot be aligned along it.
  const double det = h.determinant();
  if (!(det > 1e-6 * h.trace() * h.trace())) return;
  h_inv_ = h.inverse();
  // Affine warp parameters p = (A − I row-major, t): ∂W/∂p at template offset (x, y) is
  // [x y 0 0 1 0; 0 0 x y 0 1], the steepest-descent row ∇T ∂W/∂p.
  Eigen::Matrix<double, 6, 6> ha = Eigen::Matrix<double, 6, 6>::Zero();
  steepest_.resize(6, static_cast<Eigen::Index>(values_.size()));
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const size_t k = static_cast<size_t>(r) * n + c;
      const double x = c - radius, y = r - radius;
      const double gx = gx_[k], gy = gy_[k];
      auto sd = steepest_.col(static_cast<Eigen::Index>(k));
      sd << gx * x, gx * y, gy * x, gy * y, gx, gy;
      ha += sd * sd.transpose();
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(ha);
  affine_ok_ = eig.eigenvalues()(0) > 1e-4 * eig.eigenvalues()(5);
  if (affine_ok_) h_affine_inv_ = ha.inverse();
  valid_ = true;
}

bool PatchTemplate::sampleNormalized(const cv::Mat& grey, const Eigen::Vector2d& uv, const Eigen::Matrix2d& A,
                                     std::vector<float>* out) const {
  const int side = 2 * radius_ + 1;
  double mean = 0.0, stddev = 0.0;
  const bool ok = A.isIdentity(1e-12) ? sampleGrid(grey, uv, radius_, out) : sampleWarped(grey, uv, A, radius_, out);
  if (!ok || !innerStats(*out, side, 0, &mean, &stddev)) return false;
  const float m = static_cast<float>(mean), inv = static_cast<float>(1.0 / stddev);
  for (float& v : *out) v = (v - m) * inv;
  return true;
}

PatchRefinement PatchTemplate::refine(const cv::Mat& grey, const Eigen::Vector2d& start,
                                      const Eigen::Matrix2d& A_start, bool affine, int max_iterations,
                                      double epsilon_px) const {
  PatchRefinement out;
  out.uv = start;
  out.A = A_start;
  if (!valid_ || grey.type() != CV_8UC1) return out;
  affine = affine && affine_ok_;
  std::vector<float> patch;
  Eigen::Vector2d t = start;
  Eigen::Matrix2d A = A_start;
  const size_t pixels = values_.size();
  for (int it = 0; it < max_iterations; ++it) {
    if (!sampleNormalized(grey, t, A, &patch)) return out;
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    const double* sd = steepest_.data();
    for (size_t k = 0; k < pixels; ++k, sd += 6) {
      const double e = patch[k] - values_[k];
      b(0) += sd[0] * e, b(1) += sd[1] * e, b(2) += sd[2] * e, b(3) += sd[3] * e;
      b(4) += sd[4] * e, b(5) += sd[5] * e;
    }
    // Inverse compositional: the step Δ warps the template towards the image, so the image warp
    // is composed with Δ's inverse: W ← W ∘ W(Δ)⁻¹.
    Eigen::Matrix2d dA = Eigen::Matrix2d::Zero();
    Eigen::Vector2d dt;
    if (affine) {
      const Eigen::Matrix<double, 6, 1> d = h_affine_inv_ * b;
      dA << d(0), d(1), d(2), d(3);
      dt = d.tail<2>();
    } else {
      dt = h_inv_ * b.tail<2>();
    }
    const Eigen::Matrix2d inv = (Eigen::Matrix2d::Identity() + dA).inverse();
    t -= A * inv * dt;
    A = A * inv;
    out.iterations = it + 1;
    const Eigen::Vector2d sv = A.jacobiSvd().singularValues();
    const double sv_ratio = sv(0) / std::max(1e-9, sv(1));
    if (!t.allFinite() || !A.allFinite() || (t - start).norm() > radius_ || sv_ratio > 3.0 ||
        std::abs(A.determinant()) < 0.25 || std::abs(A.determinant()) > 4.0) {
      return out;
    }
    // The largest move of a template pixel in this step.
    const double moved = dt.norm() + radius_ * (std::abs(dA(0, 0)) + std::abs(dA(0, 1)) + std::abs(dA(1, 0)) +
                                                std::abs(dA(1, 1)));
    if (moved < epsilon_px) {
      if (!sampleNormalized(grey, t, A, &patch)) return out;
      double dot = 0.0;
      for (size_t k = 0; k < patch.size(); ++k) dot += patch[k] * values_[k];
      out.zncc = dot / static_cast<double>(patch.size());
      out.uv = t;
      out.A = A;
      out.converged = true;
      return out;
    }
  }
  return out;
}

}  // namespace rgbdvio
