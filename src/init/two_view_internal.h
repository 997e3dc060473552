// Helpers shared by the two-view solvers' sources (not installed API).
#pragma once

#include <rgbdvio/init/observations.h>

#include <Eigen/Core>

#include <vector>

namespace rgbdvio::init_detail {

/// Smallest over largest singular value of the centred 2-D points: 0 when they are collinear.
double spreadRatio(const std::vector<Eigen::Vector2d>& points);

/// The rotation that best maps the bearings of frame i onto those of frame j (orthogonal
/// Procrustes over the flagged correspondences) and the median angle left after it, in rad.
/// A median near zero means the two views differ by a pure rotation.
double pureRotationResidual(const std::vector<TwoViewCorrespondence>& c, const std::vector<uint8_t>& use,
                            Eigen::Matrix3d* R_ji = nullptr);

/// Depths (Z_i, Z_j) of the midpoint triangulation of a correspondence for pose (R, t).
Eigen::Vector2d triangulateDepths(const Eigen::Matrix3d& R_ji, const Eigen::Vector3d& t_ji, const Eigen::Vector2d& xy_i,
                                  const Eigen::Vector2d& xy_j);

}  // namespace rgbdvio::init_detail
