// The viewer's scene as JSON (viewer_scene_json.h).
#include "viewer_scene_json.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace rgbdvio::viewer_detail {
namespace {

/// Above this many poses a trajectory is drawn (and stepped) every k-th pose: a 30 min ground
/// truth at 200 Hz would otherwise make a page of tens of megabytes for no visible gain.
constexpr std::size_t kMaxDrawnPoses = 20000;

/// JSON text of a string, safe inside a script element ("</" is written "<\/").
std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '/' && i > 0 && s[i - 1] == '<') {
      out += "\\/";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// Fixed decimals (0.1 mm for metres), null for NaN or infinity, no "-0".
void appendNumber(std::string* out, double v, int decimals) {
  if (!std::isfinite(v)) {
    *out += "null";
    return;
  }
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  const std::string text = buf;
  *out += text.find_first_not_of("-0.") == std::string::npos ? std::string("0") : text;
}

std::string number(double v, int decimals) {
  std::string s;
  appendNumber(&s, v, decimals);
  return s;
}

/// Indices drawn of a list of n poses: all of them up to kMaxDrawnPoses, else every k-th and
/// the last.
std::vector<std::size_t> drawnIndices(std::size_t n) {
  std::vector<std::size_t> idx;
  const std::size_t stride = n <= kMaxDrawnPoses ? 1 : (n + kMaxDrawnPoses - 1) / kMaxDrawnPoses;
  for (std::size_t i = 0; i < n; i += stride) idx.push_back(i);
  if (!idx.empty() && idx.back() != n - 1) idx.push_back(n - 1);
  return idx;
}

/// One trajectory as JSON arrays: t [s from t0], p and q (x y z w) flattened, in the frame of
/// `alignment`, and err per pose (null where no error is known).
std::string trajectoryJson(const Trajectory& trajectory, int64_t t0_ns, const Similarity3& alignment,
                           const std::vector<double>& error_per_pose) {
  const std::vector<std::size_t> idx = drawnIndices(trajectory.size());
  const Eigen::Quaterniond q_gt_est(alignment.R_gt_est);
  std::string t = "[", p = "[", q = "[", err = "[";
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const StampedPose& pose = trajectory[idx[k]];
    const std::string sep = k == 0 ? "" : ",";
    t += sep;
    appendNumber(&t, 1e-9 * static_cast<double>(pose.t_ns - t0_ns), 4);
    const Eigen::Vector3d position = alignment * pose.T_w_b.translation();
    const Eigen::Quaterniond rotation = (q_gt_est * pose.T_w_b.rotation()).normalized();
    p += sep;
    for (int c = 0; c < 3; ++c) {
      if (c > 0) p += ",";
      appendNumber(&p, position[c], 4);
    }
    q += sep;
    const double qc[4] = {rotation.x(), rotation.y(), rotation.z(), rotation.w()};
    for (int c = 0; c < 4; ++c) {
      if (c > 0) q += ",";
      appendNumber(&q, qc[c], 5);
    }
    if (!error_per_pose.empty()) {
      err += sep;
      appendNumber(&err, error_per_pose[idx[k]], 4);
    }
  }
  std::string out = "{\"t\":" + t + "],\"p\":" + p + "],\"q\":" + q + "]";
  if (!error_per_pose.empty()) out += ",\"err\":" + err + "]";
  return out + "}";
}

std::string statsJson(const ErrorStats& s) {
  return "{\"rmse\":" + number(s.rmse, 5) + ",\"mean\":" + number(s.mean, 5) + ",\"median\":" + number(s.median, 5) +
         ",\"max\":" + number(s.max, 5) + "}";
}

std::string rpeJson(const char* unit, double delta, bool has, const RpeResult& r) {
  char name[64];
  std::snprintf(name, sizeof(name), "RPE per %g %s", delta, unit);
  std::string out = "{\"name\":" + jsonString(name);
  if (has) {
    out += ",\"segments\":" + std::to_string(r.translation_errors_m.size()) +
           ",\"translation_m\":" + statsJson(r.translation_m) + ",\"rotation_deg\":" + statsJson(r.rotation_deg);
  }
  return out + "}";
}

std::string estimateJson(const ViewerEstimate& e, int64_t t0_ns, const EvaluationOptions& options, bool with_gt) {
  std::string out = "{\"label\":" + jsonString(e.label) + ",\"scored\":" + (e.scored ? "true" : "false") +
                    ",\"error\":" + jsonString(e.error);
  // Unaligned, an estimate that could not be scored would be drawn in its own frame over the
  // ground truth's: without a ground truth there is only its own frame.
  if (!e.scored) {
    return out + ",\"path\":" + trajectoryJson(with_gt ? Trajectory{} : e.trajectory, t0_ns, Similarity3{}, {}) + "}";
  }
  const AteResult& ate = e.evaluation.ate;
  std::vector<double> error_per_pose(e.trajectory.size(), std::nan(""));
  for (std::size_t k = 0; k < e.evaluation.matches.size() && k < ate.errors_m.size(); ++k) {
    const std::size_t i = e.evaluation.matches[k].est_index;
    if (i < error_per_pose.size()) error_per_pose[i] = ate.errors_m[k];
  }
  out += ",\"path\":" + trajectoryJson(e.trajectory, t0_ns, ate.alignment, error_per_pose);
  out += ",\"ate\":{\"position_m\":" + statsJson(ate.position_m) + ",\"matched\":" + std::to_string(ate.matched) +
         ",\"duration_s\":" + number(ate.duration_s, 3) + ",\"gt_length_m\":" + number(ate.gt_length_m, 3) +
         ",\"percent_of_length\":" + number(ate.rmse_percent_of_length, 3) +
         ",\"scale\":" + number(ate.alignment.scale, 5) + "}";
  out += ",\"alignment\":\"";
  out += options.sim3 ? "Sim(3)" : "SE(3)";
  out += "\",\"rpe\":[";
  bool first = true;
  if (options.rpe_delta_m > 0.0) {
    out += rpeJson("m", options.rpe_delta_m, e.evaluation.has_rpe_m, e.evaluation.rpe_m);
    first = false;
  }
  if (options.rpe_delta_s > 0.0) {
    out += (first ? "" : ",") + rpeJson("s", options.rpe_delta_s, e.evaluation.has_rpe_s, e.evaluation.rpe_s);
  }
  return out + "]}";
}

/// The earliest stamp of the scene: the page's times count from it.
int64_t firstStamp(const ViewerScene& scene) {
  int64_t t0 = 0;
  bool any = false;
  auto consider = [&](int64_t t) {
    if (!any || t < t0) t0 = t;
    any = true;
  };
  if (!scene.ground_truth.empty()) consider(scene.ground_truth.front().t_ns);
  for (const ViewerEstimate& e : scene.estimates) {
    if (!e.trajectory.empty()) consider(e.trajectory.front().t_ns);
  }
  if (!scene.frames.empty()) consider(scene.frames.front().t_ns);
  return t0;
}

}  // namespace

std::string sceneJson(const ViewerScene& scene) {
  const int64_t t0 = firstStamp(scene);
  std::string out = "{\"title\":" + jsonString(scene.title) + ",\"t0_ns\":\"" + std::to_string(t0) + "\"";
  out += ",\"gt\":";
  if (scene.ground_truth.empty()) {
    out += "null";
  } else {
    out += "{\"label\":" + jsonString(scene.gt_label) +
           ",\"path\":" + trajectoryJson(scene.ground_truth, t0, Similarity3{}, {}) + "}";
  }
  out += ",\"estimates\":[";
  for (std::size_t i = 0; i < scene.estimates.size(); ++i) {
    out += (i == 0 ? "" : ",") + estimateJson(scene.estimates[i], t0, scene.options, !scene.ground_truth.empty());
  }
  out += "],\"map\":[";
  const Similarity3 map_alignment = !scene.estimates.empty() && scene.estimates.front().scored
                                        ? scene.estimates.front().evaluation.ate.alignment
                                        : Similarity3{};
  bool first = true;
  for (const Eigen::Vector3d& p_est : scene.map_points) {
    const Eigen::Vector3d p = map_alignment * p_est;
    if (!p.allFinite()) continue;
    for (int c = 0; c < 3; ++c) {
      if (!first) out += ",";
      first = false;
      appendNumber(&out, p[c], 3);
    }
  }
  out += "],\"frames\":";
  if (scene.frames.empty()) {
    out += "null";
  } else {
    std::vector<std::string> names;
    std::string t = "[", status = "[", tracks = "[", depth = "[", keyframe = "[";
    for (std::size_t k = 0; k < scene.frames.size(); ++k) {
      const ViewerFrame& f = scene.frames[k];
      const std::string sep = k == 0 ? "" : ",";
      auto it = std::find(names.begin(), names.end(), f.status);
      if (it == names.end()) it = names.insert(names.end(), f.status);
      t += sep;
      appendNumber(&t, 1e-9 * static_cast<double>(f.t_ns - t0), 4);
      status += sep + std::to_string(it - names.begin());
      tracks += sep + std::to_string(f.tracks);
      depth += sep + std::to_string(f.tracks_with_depth);
      keyframe += sep + (f.keyframe ? "1" : "0");
    }
    std::string status_names = "[";
    for (std::size_t k = 0; k < names.size(); ++k) status_names += (k == 0 ? "" : ",") + jsonString(names[k]);
    out += "{\"t\":" + t + "],\"status_names\":" + status_names + "],\"status\":" + status + "],\"tracks\":" + tracks +
           "],\"tracks_with_depth\":" + depth + "],\"keyframe\":" + keyframe + "]}";
  }
  return out + "}";
}

}  // namespace rgbdvio::viewer_detail
