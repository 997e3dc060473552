// Noise of a depth camera's measurements as a function of depth: σ_z(z) and the inverse-depth
// σ_λ(z) = σ_z(z) / z² the inverse-depth factors use. Eigen-free, header-only.
#pragma once

#include <rgbdvio/error.h>

#include <cmath>
#include <string>

namespace rgbdvio {

struct DepthNoiseModel {
  enum class Kind {
    /// A quadratic fit σ_z = a z² + b z + c above near_limit_m, sigma_near_m below; the default
    /// coefficients are the authors' Structure Core fit (0.00155816, −0.00362021, 0.00452812;
    /// 0.0007 m below 0.75 m).
    structure_core,
    /// The paper's stereo/structured-light model: disparity noise σ_γ (px) over focal length f
    /// (px) times baseline l (m) gives a constant σ_λ = σ_γ/(f·l), i.e. σ_z = z² σ_γ/(f·l).
    disparity,
    /// A constant σ_z, for sensors without a better model.
    constant,
  };
  Kind kind = Kind::structure_core;
  double a = 0.00155816;  ///< quadratic fit (structure_core)
  double b = -0.00362021;
  double c = 0.00452812;
  double near_limit_m = 0.75;
  double sigma_near_m = 0.0007;
  double disparity_std_px = 0.08;  ///< σ_γ (disparity model)
  double focal_px = 460.0;         ///< f of the depth camera (disparity model)
  double baseline_m = 0.05;        ///< l, IR baseline (disparity model)
  double constant_std_m = 0.01;    ///< σ_z (constant model)

  double sigmaDepth(double z) const {
    switch (kind) {
      case Kind::structure_core:
        return z > near_limit_m ? a * z * z + b * z + c : sigma_near_m;
      case Kind::disparity:
        return z * z * disparity_std_px / (focal_px * baseline_m);
      case Kind::constant:
        return constant_std_m;
    }
    return constant_std_m;
  }

  double sigmaInverseDepth(double z) const { return sigmaDepth(z) / (z * z); }
  /// With a further independent error of σ `extra_sigma_z` (m) in the reading; 0: none.
  double sigmaInverseDepth(double z, double extra_sigma_z) const {
    return extra_sigma_z > 0.0 ? std::hypot(sigmaDepth(z), extra_sigma_z) / (z * z) : sigmaInverseDepth(z);
  }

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
    positive(sigma_near_m, "sigma_near_m");
    if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c) || !std::isfinite(near_limit_m)) {
      throw ConfigError("DepthNoiseModel: the coefficients a, b, c and near_limit_m must be finite");
    }
    // The quadratic must stay positive over the depths it is used for (up to 10 m).
    for (double z = near_limit_m; kind == Kind::structure_core && z <= 10.0; z += 0.05) {
      if (!(sigmaDepth(z) > 0.0)) {
        throw ConfigError("DepthNoiseModel: sigma(z) must be positive on [near_limit_m, 10 m], fails at z = " +
                          std::to_string(z));
      }
    }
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
