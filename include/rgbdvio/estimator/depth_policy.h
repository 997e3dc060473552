// The paper's depth policy (section V.C) and its ablations: how a landmark whose anchor has a
// depth reading gets its inverse depth λ. Header-only.
#pragma once

#include <rgbdvio/estimator/estimator_options.h>
#include <rgbdvio/estimator/feature_map.h>

namespace rgbdvio {

class DepthPolicy {
 public:
  explicit DepthPolicy(const EstimatorOptions& o)
      : mode_(o.mode),
        near_depth_m_(o.near_depth_m),
        near_use_(o.near_depth_use),
        far_use_(o.far_depth_use),
        scale_estimated_(o.depthScaleEstimated()) {}

  /// How a reading `z` metres deep is used.
  DepthUse use(double z) const {
    switch (mode_) {
      case EstimatorMode::no_depth:
        return DepthUse::ignore;
      case EstimatorMode::fixed_depth:
        return DepthUse::fixed;
      case EstimatorMode::rgbdvio:
      case EstimatorMode::epnp_init:
        break;
    }
    return z <= near_depth_m_ ? near_use_ : far_use_;
  }

  /// Sets λ (times the depth camera's scale s: a reading is s times the true depth), its
  /// state and its depth prior from the anchor's reading; a landmark without one, or whose
  /// depth is ignored, is left unknown.
  void apply(Landmark& lm, double depth_scale) const {
    lm.has_depth_prior = false;
    const double z = lm.anchor().depth_m;
    if (z <= 0.0) return;
    DepthUse u = use(z);
    if (u == DepthUse::ignore) return;
    if (u == DepthUse::fixed && scale_estimated_) u = DepthUse::prior;  // a fixed λ cannot follow s
    lm.inverse_depth = depth_scale / z;
    lm.state = u == DepthUse::fixed ? LambdaState::fixed : LambdaState::free;
    lm.has_depth_prior = u == DepthUse::prior;
  }

  /// The window may start λ from an ignored reading (every mode but no_depth).
  bool readsDepth() const { return mode_ != EstimatorMode::no_depth; }

 private:
  EstimatorMode mode_;
  double near_depth_m_;
  DepthUse near_use_;
  DepthUse far_use_;
  bool scale_estimated_;
};

}  // namespace rgbdvio
