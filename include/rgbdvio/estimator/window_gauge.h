// The window's gauge: with visual-inertial measurements alone the position and the heading
// (yaw) of the window are unobservable. One policy decides how they are held:
//   - no marginalization prior yet: the oldest pose is constant;
//   - a prior that holds map observations (map reuse): the map observes them, and a soft
//     prior (map_gauge_sigma_*) keeps the oldest pose near its value before the solve;
//   - window_gauge_sigma_m > 0: the same soft prior, without a map;
//   - otherwise (hold_window_gauge): the solve moves freely and the window is moved back
//     afterwards, by the oldest keyframe's shift and turn about the vertical.
// And the prior's own gauge directions, which can be projected out of it. Needs Ceres.
#pragma once

#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/session_frame.h>
#include <rgbdvio/estimator/sliding_window.h>
#include <rgbdvio/factors/heading_position_prior.h>
#include <rgbdvio/factors/marginalization.h>
#include <rgbdvio/factors/state_blocks.h>

#include <ceres/problem.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace rgbdvio {

class WindowGauge {
 public:
  explicit WindowGauge(const EstimatorOptions& options) : o_(options) {}

  /// Before the window's factors: without a prior the oldest pose is the gauge, held constant.
  void fixWithoutPrior(ceres::Problem& problem, SlidingWindow& window, bool has_prior) const {
    if (!has_prior) problem.SetParameterBlockConstant(window.front().pose);
  }

  /// After the window's factors: records the oldest pose (restoreAfterSolve moves the window
  /// back to it) and adds the soft prior of the policy in force, if any.
  void addSoftPrior(ceres::Problem& problem, SlidingWindow& window, bool has_prior, bool anchored_to_map) {
    p0_before_ = Eigen::Vector3d(posePosition(window.front().pose));
    q0_before_ = Eigen::Quaterniond(poseRotation(window.front().pose));
    if (has_prior && anchored_to_map) {
      problem.AddResidualBlock(new HeadingPositionPrior(window.front().T_w_b(), o_.map_gauge_sigma_m,
                                                        o_.map_gauge_sigma_deg * M_PI / 180.0),
                               nullptr, window.front().pose);
    } else if (has_prior && softWindowGauge()) {
      problem.AddResidualBlock(new HeadingPositionPrior(window.front().T_w_b(), o_.window_gauge_sigma_m,
                                                        o_.window_gauge_sigma_deg * M_PI / 180.0),
                               nullptr, window.front().pose);
    }
  }

  /// After the solve, under hold_window_gauge without a soft prior: undoes the oldest
  /// keyframe's drift in position and heading (the prior's null space) on every keyframe, and
  /// counts it in `stats`.
  void restoreAfterSolve(SlidingWindow& window, bool has_prior, bool anchored_to_map, EstimatorStats* stats) const {
    if (!has_prior || anchored_to_map || !o_.hold_window_gauge || softWindowGauge()) return;
    const Eigen::Vector3d p0_after(posePosition(window.front().pose));
    const Eigen::Quaterniond q0_after(poseRotation(window.front().pose));
    const double psi = headingChange(q0_before_, q0_after);
    ++stats->gauge_holds;
    stats->gauge_hold_shift_m += (p0_after - p0_before_).norm();
    stats->gauge_hold_turn_rad += psi;
    const Eigen::Quaterniond dyaw(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
    if (std::abs(psi) > 1e-9 || (p0_before_ - p0_after).norm() > 1e-9) {
      for (size_t k = 0; k < window.size(); ++k) {
        NavState s = window[k].state();
        s.p_w_b = dyaw * (s.p_w_b - p0_after) + p0_before_;
        s.q_w_b = dyaw * s.q_w_b;
        s.v_w_b = dyaw * s.v_w_b;
        window[k].setState(s);
      }
    }
  }

  /// The window's position and heading are the gauge: a shift t and a turn ψ about the
  /// vertical move every keyframe by δp = t + ψ ẑ × p, δθ = ψ Rᵀẑ (right perturbation),
  /// δv = ψ ẑ × v and leave the biases, inverse depths, t_d and T_b_c as they are. At the
  /// values the prior was linearized at, these are its four gauge directions, projected out.
  static void projectGaugeOutOfPrior(LinearizedPrior& prior, const SlidingWindow& window) {
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(prior.tangentSize(), 4);
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    for (size_t k = 0; k < prior.blocks.size(); ++k) {
      const double* block = prior.blocks[k];
      const int col = prior.tangent_offsets[k];
      for (const auto& kf : window.keyframes()) {
        if (block == kf->pose) {
          const Eigen::Vector3d p(posePosition(block));
          const Eigen::Quaterniond q(poseRotation(block));
          N.block<3, 3>(col, 0).setIdentity();
          N.block<3, 1>(col, 3) = z.cross(p);
          N.block<3, 1>(col + 3, 3) = q.conjugate() * z;
        } else if (block == kf->speed_bias) {
          N.block<3, 1>(col, 3) = z.cross(Eigen::Vector3d(block[0], block[1], block[2]));
        }
      }
    }
    rgbdvio::projectOutOfPrior(&prior, N);
  }

 private:
  bool softWindowGauge() const { return o_.hold_window_gauge && o_.window_gauge_sigma_m > 0.0; }

  const EstimatorOptions& o_;
  Eigen::Vector3d p0_before_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q0_before_ = Eigen::Quaterniond::Identity();
};

}  // namespace rgbdvio
