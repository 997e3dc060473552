// A feature's appearance where its track began, for correcting the drift of frame-to-frame KLT.
//
// KLT from frame to frame adds a small error at every step, and the errors add up along the
// track, and translational KLT is biased where the patch grows or shrinks (walking towards a
// surface): it aligns the patch's edges, so a point off a corner's vertex slides along with the
// scale change (docs/experiments/frontend_tracking.md, "Track drift"). A track refined against the patch it started
// with, under an affine warp, keeps the error of one alignment. The refinement is affine
// Lucas-Kanade in the inverse-compositional form (Baker & Matthews 2004) on zero-mean,
// unit-variance patches, so an exposure change (gain and offset) does not move it either.
#pragma once

#include <opencv2/core/mat.hpp>

#include <Eigen/Core>

#include <vector>

namespace rgbdvio {

struct PatchRefinement {
  bool converged = false;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< the refined pixel (the start when not converged)
  /// The patch's linear deformation: template offset x maps to image point uv + A x.
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  /// Normalized cross-correlation, in [−1, 1], of the patch the last step was computed from
  /// (within epsilon_px of uv).
  double zncc = 0.0;
  int iterations = 0;
};

class PatchTemplate {
 public:
  PatchTemplate() = default;

  /// The (2 radius + 1)² patch of the CV_8UC1 image `grey` centred on uv (bilinear), with its
  /// gradients. valid() is false when the patch leaves the image or has no texture, or the
  /// image is not CV_8UC1 or larger than 30000 pixels on a side.
  PatchTemplate(const cv::Mat& grey, const Eigen::Vector2d& uv, int radius);

  bool valid() const { return valid_; }
  int radius() const { return radius_; }

  /// Lucas-Kanade from the warp (start, A_start): at most max_iterations steps, converged when
  /// no template pixel moves by more than epsilon_px in a step. Not converged when the patch
  /// leaves the image, the steps diverge or the image patch has no texture. With `affine`
  /// false the warp keeps A_start and only the translation is refined.
  PatchRefinement refine(const cv::Mat& grey, const Eigen::Vector2d& start,
                         const Eigen::Matrix2d& A_start = Eigen::Matrix2d::Identity(), bool affine = true,
                         int max_iterations = 15, double epsilon_px = 0.01) const;

 private:
  /// Zero-mean, unit-variance samples of `grey` at uv + A x over the patch grid x; false
  /// outside the image or without texture.
  bool sampleNormalized(const cv::Mat& grey, const Eigen::Vector2d& uv, const Eigen::Matrix2d& A,
                        std::vector<float>* out) const;

  bool valid_ = false;
  int radius_ = 0;
  std::vector<float> values_;  ///< normalized template, row-major
  std::vector<float> gx_, gy_;  ///< its gradients
  /// The steepest-descent images ∇T ∂W/∂p per pixel (column), p the affine parameters.
  Eigen::Matrix<float, 6, Eigen::Dynamic> steepest_;
  Eigen::Matrix2d h_inv_ = Eigen::Matrix2d::Zero();                  ///< translation only
  Eigen::Matrix<double, 6, 6> h_affine_inv_ = Eigen::Matrix<double, 6, 6>::Zero();
  bool affine_ok_ = false;  ///< the affine Hessian is well conditioned
};

}  // namespace rgbdvio
