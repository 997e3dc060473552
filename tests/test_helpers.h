// Small helpers that several test files need: order statistics, reading a file whole, a
// stamped pose, and the simulator's plain value-noise texture.
#pragma once

#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/sim/texture.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace rgbdvio::test {

constexpr double kPi = 3.14159265358979323846;

/// The q-quantile of `v` (the element at rank q·n, clamped), 0 for an empty vector.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

/// The bytes of the file at `p`, empty if it cannot be read.
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline StampedPose stampedPose(int64_t t_ns, const Eigen::Vector3d& p,
                               const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  StampedPose s;
  s.t_ns = t_ns;
  s.T_w_b = Transform(q, p);
  return s;
}

/// One value-noise texture ("noise", seed 5), the simulator's plainest textured surface.
inline std::shared_ptr<sim::TextureLibrary> noiseLibrary() {
  auto lib = std::make_shared<sim::TextureLibrary>();
  lib->add(sim::makeProceduralTexture(sim::ProceduralPattern::value_noise, "noise", 5,
                                      Eigen::Vector3f(120, 140, 160), 256));
  return lib;
}

}  // namespace rgbdvio::test
