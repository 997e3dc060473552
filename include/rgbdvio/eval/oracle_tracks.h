// A diagnostic: the front end's tracks replaced by the exact projections of what they track,
// from a ground-truth trajectory. Each feature's point is fixed where the feature was first
// seen (its ray times its measured depth, in the world of the ground truth); in every later
// frame its pixel, normalized coordinates and depth become that point's projection through the
// true pose. Measurements then agree with one rigid scene and one trajectory exactly, so what
// the estimator still gets wrong is its own (docs/experiments/depth_margin.md, "Perfect tracks").
#pragma once

#include <rgbdvio/frontend/feature_tracker.h>
#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/io/trajectory_io.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace rgbdvio {

class OracleTracks {
 public:
  /// gt: body poses T_w_b in time order (readTrajectory's); T_b_c: camera → body. Throws
  /// InputError for fewer than two poses.
  OracleTracks(Trajectory gt, const PinholeCamera& camera, const Transform& T_b_c);

  /// Rewrites `features` of the frame at t_ns (on the ground truth's clock). Features first
  /// seen without depth, behind the camera or outside the ground truth's time span are removed:
  /// there is no true point for them.
  void apply(int64_t t_ns, FrameFeatures& features);

  /// The true camera pose at t_ns (linear in position, spherical in rotation between the two
  /// bracketing poses); false outside the ground truth's span.
  bool cameraPose(int64_t t_ns, Transform* T_w_c) const;

  /// How far the front end's pixels were from the true projections they were replaced with,
  /// by track length: what the tracker's error grows to along a track. Likewise its depth
  /// readings against the point's depth: the reading at the first sight placed the point, so
  /// a later error is the difference of two readings' errors (their sensor noise, the pixel
  /// each was read at, quantization), which is what a depth residual between them sees.
  struct AgeBin {
    int min_length = 0, max_length = 0;  ///< track lengths in the bin, inclusive
    std::vector<float> errors_px;        ///< |uv_tracked − uv_true|
    std::vector<float> depth_errors_m;   ///< depth read − the point's depth, where one was read
  };
  const std::vector<AgeBin>& trackErrors() const { return bins_; }
  /// One line per bin: count, median and the share beyond 3 px (occlusions, lost tracks); the
  /// depth readings' count, median |error| and mean error (a bias) where there were any.
  std::vector<std::string> describeTrackErrors() const;

 private:
  Trajectory gt_;
  PinholeCamera camera_;
  Transform T_b_c_;
  std::unordered_map<uint64_t, Eigen::Vector3d> points_w_;  ///< by feature id
  std::vector<AgeBin> bins_;
};

}  // namespace rgbdvio
