// The vision factors with their calibration held as constants: the time offset t_d, the
// camera-IMU extrinsic T_b_c and the depth scale s, which the general factors
// (vision_factors.h) take as parameter blocks so that the estimator can calibrate them online.
// A user who does not estimate them adds one of these instead, with only the blocks that are
// estimated, and needs no constant parameter blocks in the problem:
//
//   ReprojectionFactorFixedCamera    pose_i (7), pose_j (7), λ (1)   for ReprojectionFactor
//   DepthEdgeFactorFixedCamera       pose_i (7), pose_j (7), λ (1)   for DepthEdgeFactor
//   RobustDepthEdgeFactorFixedCamera pose_i (7), pose_j (7), λ (1)   for RobustDepthEdgeFactor
//   InverseDepthPriorFixedScale      λ (1)                           for InverseDepthPrior
//   MapPointFactorFixedExtrinsic     pose_j (7)                      for MapPointFactor
//
// Each evaluates the general factor with the constants in place of the calibration blocks and
// no Jacobian asked for them, which is what Ceres does for blocks held constant: residuals and
// Jacobians are those of the general factor with SetParameterBlockConstant on t_d, T_b_c and s
// (tests/test_fixed_calibration.cpp checks that they are equal, bit for bit).
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/factors/state_blocks.h>
#include <rgbdvio/factors/vision_factors.h>
#include <rgbdvio/geometry/transform.h>

#include <ceres/sized_cost_function.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>

namespace rgbdvio {

/// The calibration the vision factors read from parameter blocks, as constants.
struct CameraConstants {
  double time_offset_s = 0.0;  ///< t_d = camera clock − IMU clock (seconds)
  Transform T_b_c;             ///< camera-IMU extrinsic (camera in the body frame)
  double depth_scale = 1.0;    ///< s: a depth reading is s times the true depth
};

/// A calibration parameter block of the vision factors.
enum class CalibrationBlock {
  time_offset,  ///< t_d, 1 double
  extrinsic,    ///< T_b_c, 7 doubles in the pose layout of state_blocks.h
  depth_scale,  ///< s, 1 double
};

/// The calibration blocks a general factor takes after its estimated blocks, in its parameter
/// order. Specialized for each vision factor below.
template <class General>
struct CalibrationBlocksOf;

template <>
struct CalibrationBlocksOf<ReprojectionFactor> {
  static constexpr std::array<CalibrationBlock, 2> value{CalibrationBlock::time_offset, CalibrationBlock::extrinsic};
};
template <>
struct CalibrationBlocksOf<DepthEdgeFactor> {
  static constexpr std::array<CalibrationBlock, 2> value{CalibrationBlock::time_offset, CalibrationBlock::extrinsic};
};
template <>
struct CalibrationBlocksOf<RobustDepthEdgeFactor> {
  static constexpr std::array<CalibrationBlock, 3> value{CalibrationBlock::time_offset, CalibrationBlock::extrinsic,
                                                         CalibrationBlock::depth_scale};
};
template <>
struct CalibrationBlocksOf<InverseDepthPrior> {
  static constexpr std::array<CalibrationBlock, 1> value{CalibrationBlock::depth_scale};
};
template <>
struct CalibrationBlocksOf<MapPointFactor> {
  static constexpr std::array<CalibrationBlock, 1> value{CalibrationBlock::extrinsic};
};

namespace fixed_calibration_detail {

constexpr int sizeOf(CalibrationBlock block) {
  return block == CalibrationBlock::extrinsic ? kPoseSize : 1;
}

template <int R, int... Ns>
constexpr int numResidualsOf(const ceres::SizedCostFunction<R, Ns...>*) {
  return R;
}

// True when General's parameter blocks are kFree... followed by its calibration blocks.
template <class General, int... kFree>
constexpr bool layoutMatches() {
  using Dims = typename General::ParameterDims;
  constexpr auto tail = CalibrationBlocksOf<General>::value;
  constexpr std::array<int, sizeof...(kFree)> free{kFree...};
  if (Dims::kNumParameterBlocks != static_cast<int>(free.size() + tail.size())) return false;
  for (std::size_t k = 0; k < free.size(); ++k) {
    if (Dims::GetDim(static_cast<int>(k)) != free[k]) return false;
  }
  for (std::size_t k = 0; k < tail.size(); ++k) {
    if (Dims::GetDim(static_cast<int>(free.size() + k)) != sizeOf(tail[k])) return false;
  }
  return true;
}

}  // namespace fixed_calibration_detail

/// `General` (a vision factor) with its calibration blocks replaced by constants; its parameter
/// blocks are General's first blocks, of sizes kFreeSizes (the ones that are estimated).
template <class General, int... kFreeSizes>
class FixedCalibration final
    : public ceres::SizedCostFunction<fixed_calibration_detail::numResidualsOf(static_cast<const General*>(nullptr)),
                                      kFreeSizes...> {
  static_assert(fixed_calibration_detail::layoutMatches<General, kFreeSizes...>(),
                "FixedCalibration: the free block sizes and the calibration blocks must be General's blocks");
  static constexpr std::size_t kNumFree = sizeof...(kFreeSizes);
  static constexpr auto kCalibration = CalibrationBlocksOf<General>::value;
  static constexpr std::size_t kNumBlocks = kNumFree + kCalibration.size();

 public:
  /// `constants` replace the calibration blocks; `general_args` construct the general factor
  /// (the same arguments as its own constructor).
  template <class... Args>
  explicit FixedCalibration(const CameraConstants& constants, Args&&... general_args)
      : general_(std::forward<Args>(general_args)...),
        time_offset_s_(constants.time_offset_s),
        depth_scale_(constants.depth_scale) {
    if (!std::isfinite(time_offset_s_) || !(depth_scale_ > 0.0) || !std::isfinite(depth_scale_)) {
      throw InputError("FixedCalibration: the time offset must be finite and the depth scale positive, got " +
                       std::to_string(time_offset_s_) + " s and " + std::to_string(depth_scale_));
    }
    packPose(constants.T_b_c.translation(), constants.T_b_c.rotation(), extrinsic_.data());
    for (std::size_t k = 0; k < kCalibration.size(); ++k) {
      switch (kCalibration[k]) {
        case CalibrationBlock::time_offset:
          constant_blocks_[k] = &time_offset_s_;
          break;
        case CalibrationBlock::extrinsic:
          constant_blocks_[k] = extrinsic_.data();
          break;
        case CalibrationBlock::depth_scale:
          constant_blocks_[k] = &depth_scale_;
          break;
      }
    }
  }
  // The constant blocks point into this object.
  FixedCalibration(const FixedCalibration&) = delete;
  FixedCalibration& operator=(const FixedCalibration&) = delete;

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    std::array<const double*, kNumBlocks> blocks{};
    std::array<double*, kNumBlocks> block_jacobians{};  // none for the constants
    for (std::size_t k = 0; k < kNumFree; ++k) {
      blocks[k] = parameters[k];
      if (jacobians != nullptr) block_jacobians[k] = jacobians[k];
    }
    for (std::size_t k = 0; k < kCalibration.size(); ++k) blocks[kNumFree + k] = constant_blocks_[k];
    return general_.Evaluate(blocks.data(), residuals, jacobians != nullptr ? block_jacobians.data() : nullptr);
  }

  const General& general() const { return general_; }

 private:
  General general_;
  double time_offset_s_;
  double depth_scale_;
  PoseBlock extrinsic_;
  std::array<const double*, kCalibration.size()> constant_blocks_{};
};

/// pr_kj on pose_i, pose_j, λ; t_d and T_b_c constant.
using ReprojectionFactorFixedCamera = FixedCalibration<ReprojectionFactor, kPoseSize, kPoseSize, 1>;
/// dr_kj on pose_i, pose_j, λ; t_d and T_b_c constant.
using DepthEdgeFactorFixedCamera = FixedCalibration<DepthEdgeFactor, kPoseSize, kPoseSize, 1>;
/// The robust dr_kj on pose_i, pose_j, λ; t_d, T_b_c and s constant.
using RobustDepthEdgeFactorFixedCamera = FixedCalibration<RobustDepthEdgeFactor, kPoseSize, kPoseSize, 1>;
/// dr_k on λ; s constant.
using InverseDepthPriorFixedScale = FixedCalibration<InverseDepthPrior, 1>;
/// The map-point reprojection on pose_j; T_b_c constant.
using MapPointFactorFixedExtrinsic = FixedCalibration<MapPointFactor, kPoseSize>;

}  // namespace rgbdvio
