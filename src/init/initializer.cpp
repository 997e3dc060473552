#include <rgbdvio/init/initializer.h>

#include <string>

namespace rgbdvio {

InitializationResult initializeVisualInertial(const std::vector<InitKeyframe>& keyframes,
                                              std::vector<Preintegration>& preintegrations, const Transform& T_b_c,
                                              const RelativePoseSolver& solver, const InitializerOptions& options) {
  options.validate();
  InitializationResult res;
  if (preintegrations.size() + 1 != keyframes.size()) {
    throw InputError("initializeVisualInertial: " + std::to_string(preintegrations.size()) + " preintegrations for " +
                     std::to_string(keyframes.size()) + " keyframes");
  }
  std::vector<FrameObservations> frames;
  std::vector<int64_t> t_ns;
  for (const InitKeyframe& kf : keyframes) {
    frames.push_back(kf.features);
    t_ns.push_back(kf.t_ns);
  }
  res.sfm = runWindowSfm(frames, solver, options.sfm);
  if (!res.sfm.ok) {
    res.failure = res.sfm.failure;
    res.message = "sfm: " + res.sfm.message;
    return res;
  }
  res.alignment = alignVisualInertial(res.sfm.T_c0_c, preintegrations, T_b_c, t_ns, options.alignment);
  if (!res.alignment.ok) {
    res.failure = res.alignment.failure;
    res.message = "alignment: " + res.alignment.message;
    return res;
  }
  res.states = res.alignment.states;
  for (const auto& [id, P] : res.sfm.points_c0) res.points_w[id] = res.alignment.T_w_c0 * P;
  res.ok = true;
  res.message = "ok";
  return res;
}

}  // namespace rgbdvio
