#include <rgbdvio/frontend/patch_template.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>
#include <cstdint>

namespace rgbdvio {
namespace {

// Grey levels: a patch whose standard deviation is below one is flat but for noise.
constexpr double kMinPatchStddev = 1.0;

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
// In fixed point: each row starts at its exact coordinates (16 fractional bits) and steps by A's
// first column, rounded to 1/65536 px (at most 1e-4 px off at the patch's edge), and the
// bilinear weights have 11 bits (1/2048 px), far below the refinement's convergence tolerance.
// This was the front end's largest cost (docs/experiments/frontend_tracking.md, "The refinement's cost").
bool sampleWarped(const cv::Mat& grey, const Eigen::Vector2d& uv, const Eigen::Matrix2d& A, int half,
                  std::vector<float>* out, double* mean, double* stddev) {
  constexpr double kOne = 65536.0;  // 16.16 fixed point
  constexpr int kWeightShift = 5;   // 16 fractional bits → 11-bit weights
  constexpr int kWeightOne = 1 << 11;
  constexpr float kToFloat = 1.0f / static_cast<float>(1 << 22);  // two weights' product
  const int side = 2 * half + 1;
  const double reach = half * (std::abs(A(0, 0)) + std::abs(A(0, 1)) + std::abs(A(1, 0)) + std::abs(A(1, 1)));
  // A margin of 0.01 px keeps the rounded coordinates inside too.
  if (!(uv.x() - reach >= 0.01) || !(uv.y() - reach >= 0.01) || !(uv.x() + reach < grey.cols - 1.01) ||
      !(uv.y() + reach < grey.rows - 1.01) || grey.cols > 30000 || grey.rows > 30000) {
    return false;
  }
  const auto fixed = [](double v) { return static_cast<int32_t>(std::lround(v * kOne)); };
  const int32_t step_x = fixed(A(0, 0)), step_y = fixed(A(1, 0));
  out->resize(static_cast<size_t>(side) * side);
  const uchar* data = grey.data;
  const size_t stride = grey.step[0];
  // The patch's statistics from the same integers: their sum exactly, their squares at 11
  // fractional bits (rounded), so that no second pass over the floats is needed.
  int64_t sum = 0, sum_sq = 0;
  for (int r = 0; r < side; ++r) {
    const double y = r - half;
    int32_t px = fixed(uv.x() - A(0, 0) * half + A(0, 1) * y);
    int32_t py = fixed(uv.y() - A(1, 0) * half + A(1, 1) * y);
    float* o = out->data() + static_cast<size_t>(r) * side;
    for (int c = 0; c < side; ++c, px += step_x, py += step_y) {
      const int fx = (px & 0xFFFF) >> kWeightShift, fy = (py & 0xFFFF) >> kWeightShift;
      const uchar* row0 = data + static_cast<size_t>(py >> 16) * stride + (px >> 16);
      const uchar* row1 = row0 + stride;
      // (2^11 − f) a + f b as 2^11 a + f (b − a): the same integers with half the products.
      const int top = row0[0] * kWeightOne + fx * (row0[1] - row0[0]);  // at most 2^11 · 255
      const int bottom = row1[0] * kWeightOne + fx * (row1[1] - row1[0]);
      const int value = top * kWeightOne + fy * (bottom - top);  // < 2^30
      o[c] = static_cast<float>(value) * kToFloat;
      sum += value;
      const int64_t v11 = (value + (1 << 10)) >> 11;  // grey level · 2^11
      sum_sq += v11 * v11;
    }
  }
  const double n = static_cast<double>(side) * side;
  *mean = static_cast<double>(sum) * kToFloat / n;
  const double var = static_cast<double>(sum_sq) / (n * static_cast<double>(1 << 22)) - *mean * *mean;
  *stddev = var > 0.0 ? std::sqrt(var) : 0.0;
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
  return *stddev > kMinPatchStddev;
}

}  // namespace

PatchTemplate::PatchTemplate(const cv::Mat& grey, const Eigen::Vector2d& uv, int radius) : radius_(radius) {
  std::vector<float> g;  // one sample more on every side, for the central differences
  const int side = 2 * radius + 3;
  double mean = 0.0, stddev = 0.0;
  if (radius < 1 || grey.type() != CV_8UC1 || !sampleGrid(grey, uv, radius + 1, &g) ||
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
      Eigen::Matrix<double, 6, 1> sd;
      sd << gx * x, gx * y, gy * x, gy * y, gx, gy;
      ha += sd * sd.transpose();
      steepest_.col(static_cast<Eigen::Index>(k)) = sd.cast<float>();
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
  if (A.isIdentity(1e-12)) {
    if (!sampleGrid(grey, uv, radius_, out) || !innerStats(*out, side, 0, &mean, &stddev)) return false;
  } else if (!sampleWarped(grey, uv, A, radius_, out, &mean, &stddev) || !(stddev > kMinPatchStddev)) {
    return false;
  }
  const float m = static_cast<float>(mean), inv = static_cast<float>(1.0 / stddev);
  for (float& v : *out) v = (v - m) * inv;
  return true;
}

PatchRefinement PatchTemplate::refine(const cv::Mat& grey, const Eigen::Vector2d& start, const Eigen::Matrix2d& A_start,
                                      bool affine, int max_iterations, double epsilon_px) const {
  PatchRefinement out;
  out.uv = start;
  out.A = A_start;
  if (!valid_ || grey.type() != CV_8UC1) return out;
  affine = affine && affine_ok_;
  std::vector<float> patch;
  Eigen::Vector2d t = start;
  Eigen::Matrix2d A = A_start;
  const size_t pixels = values_.size();
  std::vector<float> error(pixels);
  for (int it = 0; it < max_iterations; ++it) {
    if (!sampleNormalized(grey, t, A, &patch)) return out;
    for (size_t k = 0; k < pixels; ++k) error[k] = patch[k] - values_[k];
    // The gradient of the SSD over the warp parameters, Σ sd_k e_k (in float: 225 terms of at
    // most a few units each).
    const Eigen::Matrix<double, 6, 1> b =
        (steepest_ * Eigen::Map<const Eigen::VectorXf>(error.data(), static_cast<Eigen::Index>(pixels))).cast<double>();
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
    const double moved =
        dt.norm() + radius_ * (std::abs(dA(0, 0)) + std::abs(dA(0, 1)) + std::abs(dA(1, 0)) + std::abs(dA(1, 1)));
    if (moved < epsilon_px) {
      // The correlation of the patch this step was computed from: the warp has since moved it
      // by less than epsilon_px, which changes the correlation by far less than any threshold
      // on it can tell, and sampling it again was one sample in seven on figure_eight.
      double dot = 0.0;
      for (size_t k = 0; k < pixels; ++k) dot += patch[k] * values_[k];
      out.zncc = dot / static_cast<double>(pixels);
      out.uv = t;
      out.A = A;
      out.converged = true;
      return out;
    }
  }
  return out;
}

}  // namespace rgbdvio
