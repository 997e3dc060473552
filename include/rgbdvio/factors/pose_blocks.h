// Pose blocks in a ceres::Problem with the manifold the factors assume. Every factor reports
// its pose Jacobians in PoseManifold's tangent coordinates [δp, δθ] (state_blocks.h), so a pose
// block under any other manifold, or under none (a block that AddResidualBlock added on its
// own), is stepped along directions its Jacobian columns do not describe: Ceres gives no error,
// the solution is wrong. addPoseBlock() adds a pose with PoseManifold; checkPoseManifolds()
// finds a pose block without it before a solve.
#pragma once

#include <rgbdvio/error.h>
#include <rgbdvio/factors/pose_manifold.h>
#include <rgbdvio/factors/state_blocks.h>

#include <ceres/problem.h>

#include <string>
#include <vector>

namespace rgbdvio {

/// Adds the pose block `pose` (7 doubles, state_blocks.h) to `problem` with a PoseManifold.
/// `manifold`: the one to use, for a problem that does not own its manifolds
/// (Problem::Options::manifold_ownership = DO_NOT_TAKE_OWNERSHIP; it must outlive the problem);
/// null: a new one, which the problem owns (Ceres' default). A block already in the problem is
/// left as it is when it is a pose under a PoseManifold; otherwise (another size, another
/// manifold or none) this throws InputError.
inline void addPoseBlock(ceres::Problem* problem, double* pose, PoseManifold* manifold = nullptr) {
  if (problem->HasParameterBlock(pose)) {
    if (problem->ParameterBlockSize(pose) != kPoseSize) {
      throw InputError("addPoseBlock: the block is already in the problem with " +
                       std::to_string(problem->ParameterBlockSize(pose)) + " doubles, a pose has " +
                       std::to_string(kPoseSize));
    }
    if (dynamic_cast<const PoseManifold*>(problem->GetManifold(pose)) == nullptr) {
      throw InputError(
          "addPoseBlock: the pose block is already in the problem without a PoseManifold (the factors' pose "
          "Jacobians are in its tangent coordinates)");
    }
    return;
  }
  problem->AddParameterBlock(pose, kPoseSize, manifold != nullptr ? manifold : new PoseManifold);
}

/// Throws InputError when a parameter block of `problem` that holds 7 doubles (a pose; the
/// project tells block kinds apart by size, as the marginalizer does) and is not held constant
/// has no PoseManifold (or RotationOnlyPoseManifold, which moves the same columns' rotation). The message gives the block's index in Problem::GetParameterBlocks()
/// order and how many such blocks there are.
inline void checkPoseManifolds(const ceres::Problem& problem) {
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  int bad = 0;
  int first = -1;
  for (size_t k = 0; k < blocks.size(); ++k) {
    if (problem.ParameterBlockSize(blocks[k]) != kPoseSize || problem.IsParameterBlockConstant(blocks[k])) continue;
    const ceres::Manifold* m = problem.GetManifold(blocks[k]);
    if (dynamic_cast<const PoseManifold*>(m) != nullptr || dynamic_cast<const RotationOnlyPoseManifold*>(m) != nullptr) {
      continue;
    }
    if (first < 0) first = static_cast<int>(k);
    ++bad;
  }
  if (bad > 0) {
    throw InputError("checkPoseManifolds: " + std::to_string(bad) +
                     " pose block(s) of 7 doubles without a PoseManifold, the first is parameter block " +
                     std::to_string(first) + " of " + std::to_string(blocks.size()) +
                     "; add pose blocks with addPoseBlock() (factors/pose_blocks.h)");
  }
}

}  // namespace rgbdvio
