// Noise of a depth camera's measurements as a function of depth: σ_z(z) and the inverse-depth
// σ_λ(z) = σ_z(z) / z² the inverse-depth factors use. Eigen-free, header-only.
#pragma once

#include <rgbdvio/error.h>

#include <cmath>
#include <string>

namespace rgbdvio {

struct DepthNoiseModel {
  enum class Kind {
    /// The authors' fit for the Structure Core: σ_z = 0.00155816 z² − 0.00362021 z + 0.00452812
    /// for z > 0.75 m, 0.0007 m below.
    structure_core,
    /// The paper's stereo/structured-light model: disparity noise σ_γ (px) over focal length f
    /// (px) times baseline l (m) gives a constant σ_λ = σ_γ/(f·l), i.e. σ_z = z² σ_γ/(f·l).
    disparity,
    /// A constant σ_z, for sensors without a better model.
    constant,
  };
  Kind kind = Kind::structure_core;
  double disparity_std_px = 0.08;  ///< σ_γ (disparity model)
  double focal_px = 460.0;         ///< f of the depth camera (disparity model)
  double baseline_m = 0.05;        ///< l, IR baseline (disparity model)
  double constant_std_m = 0.01;    ///< σ_z (constant model)

  double sigmaDepth(double z) const {
    switch (kind) {
      case Kind::structure_core:
        return z > 0.75 ? 0.00155816 * z * z - 0.00362021 * z + 0.00452812 : 0.0007;
      case Kind::disparity:
        return z * z * disparity_std_px / (focal_px * baseline_m);
      case Kind::constant:
        return constant_std_m;
    }
    return constant_std_m;
  }

  double sigmaInverseDepth(double z) const { return sigmaDepth(z) / (z * z); }

  void validate() const {
    const auto positive = [](double v, const char* name) {
      if (!std::isfinite(v) || v <= 0.0) {
        throw ConfigError(std::string("DepthNoiseModel: ") + name + " must be positive, got " + std::to_string(v));
      }
    };
    positive(disparity_std_px, "disparity_std_px");
    positive(focal_px, "focal_px");
    positive(baseline_m, "baseline_m");
    positive(constant_std_m, "constant_std_m");
  }
};

/// Parses "structure_core", "disparity" or "constant"; throws ConfigError otherwise.
inline DepthNoiseModel::Kind parseDepthNoiseKind(const std::string& name) {
  if (name == "structure_core") return DepthNoiseModel::Kind::structure_core;
  if (name == "disparity") return DepthNoiseModel::Kind::disparity;
  if (name == "constant") return DepthNoiseModel::Kind::constant;
  throw ConfigError("depth noise model '" + name + "': expected structure_core, disparity or constant");
}

}  // namespace rgbdvio
