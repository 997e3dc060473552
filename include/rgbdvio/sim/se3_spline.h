// Uniform cumulative cubic B-spline on SO(3) × R³ (C², split representation): the smooth
// body motion T_w_b(t) from which the simulator samples poses, velocities, rates and
// accelerations analytically, fitted by least squares to a sampled ground-truth trajectory.
#pragma once

#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/io/trajectory_io.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace rgbdvio::sim {

/// Options of Se3Spline::fit().
struct Se3SplineFitOptions {
  /// Knot interval Δt. 0.05 s resolves hand motion up to about 1/(2Δt) = 10 Hz (handheld
  /// motion has almost all of its energy below 5 Hz) while every interval still holds six
  /// samples of a 120 Hz motion-capture trajectory, so the fit is over-determined and smooths
  /// the capture jitter instead of interpolating it. docs/simulator.md gives the residuals.
  double knot_interval_s = 0.05;
  /// Gaps between consecutive samples longer than this are refused: over a longer gap the
  /// regularizer invents the motion rather than bridging it.
  double max_gap_s = 1.0;
  /// Whitening of the data residuals (the capture's noise level).
  double position_sigma_m = 1e-3;
  double rotation_sigma_rad = 2e-3;
  /// Smoothness prior on second differences of the control points, expressed as the
  /// acceleration (m/s²) and angular acceleration (rad/s²) it tolerates per knot. Large
  /// enough to leave the data fit untouched where samples exist, it is what determines the
  /// control points inside a gap (the minimum-acceleration bridge).
  double accel_sigma_mps2 = 50.0;
  double angular_accel_sigma_radps2 = 100.0;
  int max_iterations = 30;
  void validate() const;
};

/// Fit statistics, in the units of their names.
struct Se3SplineFitReport {
  size_t num_samples = 0;
  size_t num_control_points = 0;
  double rms_position_error_m = 0.0;
  double max_position_error_m = 0.0;
  double rms_rotation_error_rad = 0.0;
  double max_rotation_error_rad = 0.0;
  double max_gap_s = 0.0;
  size_t num_gaps_bridged = 0;  ///< sample intervals longer than one knot interval
  int iterations = 0;
  double solve_time_s = 0.0;
};

/// Everything the spline gives at one instant (body B in world W).
struct SplineState {
  Transform T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();      ///< ṗ_w_b
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();      ///< p̈_w_b
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();  ///< ω_b with R_w_bᵀ Ṙ_w_b = [ω_b]×
  Eigen::Vector3d alpha_b = Eigen::Vector3d::Zero();  ///< ω̇_b
};

/// Segment i covers t ∈ [t0 + iΔt, t0 + (i+1)Δt] and uses control points i..i+3; with
/// u = (t − t0)/Δt − i:
///   p(t) = Σ_j B_j(u) p_{i+j}                       (uniform cubic basis)
///   R(t) = R_i Π_{j=1..3} Exp(λ_j(u) d_j),  d_j = Log(R_{i+j−1}ᵀ R_{i+j})   (cumulative basis
///   λ1 = (5 + 3u − 3u² + u³)/6, λ2 = (1 + 3u + 3u² − 2u³)/6, λ3 = u³/6).
/// Rates follow the recursion of Sommer et al. (CVPR 2020): with A_j = Exp(λ_j d_j),
///   ω⁽ʲ⁾ = A_jᵀ ω⁽ʲ⁻¹⁾ + λ̇_j d_j,   α⁽ʲ⁾ = A_jᵀ α⁽ʲ⁻¹⁾ + λ̈_j d_j + λ̇_j ω⁽ʲ⁾ × d_j.
class Se3Spline {
 public:
  Se3Spline() = default;
  /// N ≥ 4 control points; valid on [t0, t0 + (N−3)Δt]. Throws InputError on bad sizes.
  Se3Spline(double t0_s, double knot_interval_s, std::vector<Eigen::Quaterniond> rotations,
            std::vector<Eigen::Vector3d> positions);

  /// Least-squares fit to a trajectory (poses T_w_b, any rate). Throws InputError when the
  /// trajectory has fewer than 2 poses, a non-increasing timestamp or a gap > max_gap_s.
  static Se3Spline fit(const Trajectory& trajectory, const Se3SplineFitOptions& options = {},
                       Se3SplineFitReport* report = nullptr);

  double startTime() const { return t0_; }
  double endTime() const { return t0_ + static_cast<double>(numSegments()) * dt_; }
  double duration() const { return endTime() - startTime(); }
  double knotInterval() const { return dt_; }
  size_t numControlPoints() const { return positions_.size(); }
  const std::vector<Eigen::Quaterniond>& controlRotations() const { return rotations_; }
  const std::vector<Eigen::Vector3d>& controlPositions() const { return positions_; }

  /// Times outside [startTime(), endTime()] are clamped to it.
  SplineState evaluate(double t_s) const;
  Transform pose(double t_s) const;
  Eigen::Vector3d position(double t_s) const;
  Eigen::Quaterniond rotation(double t_s) const;
  Eigen::Vector3d velocityWorld(double t_s) const { return evaluate(t_s).v_w; }
  Eigen::Vector3d accelerationWorld(double t_s) const { return evaluate(t_s).a_w; }
  Eigen::Vector3d angularVelocityBody(double t_s) const { return evaluate(t_s).omega_b; }
  Eigen::Vector3d angularAccelerationBody(double t_s) const { return evaluate(t_s).alpha_b; }

  /// The same motion expressed in another world frame: T_new_b(t) = T_new_w T_w_b(t). Exact,
  /// because the relative control rotations are unchanged and the basis sums to one.
  Se3Spline transformed(const Transform& T_new_w) const;

  /// Samples the spline into a trajectory at `rate_hz` over its whole support.
  Trajectory sample(double rate_hz) const;

 private:
  size_t numSegments() const { return positions_.size() < 4 ? 0 : positions_.size() - 3; }
  // Segment index and local u ∈ [0, 1] for a (clamped) time.
  void locate(double t_s, size_t* segment, double* u) const;

  double t0_ = 0.0;
  double dt_ = 0.05;
  std::vector<Eigen::Quaterniond> rotations_;
  std::vector<Eigen::Vector3d> positions_;
};

/// One candidate of chooseKnotInterval, with its errors in the units of their names.
struct KnotIntervalCandidate {
  double knot_interval_s = 0.0;
  double held_out_position_rms_m = 0.0;  ///< on the samples the fit did not see
  double held_out_rotation_rms_rad = 0.0;
  double score = 0.0;  ///< the two held-out errors over their sigmas, in quadrature
};

struct KnotIntervalChoice {
  double knot_interval_s = 0.0;  ///< the candidate of the smallest score
  std::vector<KnotIntervalCandidate> candidates;
};

/// The spline's smoothing chosen by its residual against the samples: each candidate knot
/// interval is fitted to the even-indexed poses and scored on the odd ones. Too short an
/// interval follows the capture's noise, too long a one cuts the motion; both raise the
/// held-out error. Throws InputError for no candidates or fewer than 8 poses.
KnotIntervalChoice chooseKnotInterval(const Trajectory& trajectory, const std::vector<double>& candidates_s,
                                      const Se3SplineFitOptions& base = {});

}  // namespace rgbdvio::sim
