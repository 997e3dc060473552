#include <rgbdvio/error.h>
#include <rgbdvio/eval/oracle_tracks.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace rgbdvio {

namespace {

// The median (upper for an even count) of v, which it reorders; v is not empty.
float medianOf(std::vector<float>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

OracleTracks::OracleTracks(Trajectory gt, const PinholeCamera& camera, const Transform& T_b_c)
    : gt_(std::move(gt)), camera_(camera), T_b_c_(T_b_c) {
  if (gt_.size() < 2) throw InputError("OracleTracks: the ground truth needs at least two poses");
  for (const auto& [lo, hi] : std::vector<std::pair<int, int>>{{2, 2}, {3, 4}, {5, 9}, {10, 19}, {20, 39}, {40, 79},
                                                                {80, 1 << 30}}) {
    bins_.push_back({lo, hi, {}, {}});
  }
}

std::vector<std::string> OracleTracks::describeTrackErrors() const {
  std::vector<std::string> lines;
  for (const AgeBin& b : bins_) {
    if (b.errors_px.empty()) continue;
    std::vector<float> e = b.errors_px;
    const float median_px = medianOf(e);
    const size_t far = static_cast<size_t>(std::count_if(e.begin(), e.end(), [](float v) { return v > 3.0f; }));
    char line[160];
    std::snprintf(line, sizeof line, "tracks %d%s frames long: %zu, median error %.3f px, %.1f %% beyond 3 px",
                  b.min_length, b.max_length > 1000 ? "+" : ("-" + std::to_string(b.max_length)).c_str(), e.size(),
                  median_px, 100.0 * static_cast<double>(far) / static_cast<double>(e.size()));
    std::string text = line;
    if (!b.depth_errors_m.empty()) {
      std::vector<float> abs_mm;
      abs_mm.reserve(b.depth_errors_m.size());
      double sum_mm = 0.0;
      for (float d : b.depth_errors_m) {
        abs_mm.push_back(1000.0f * std::abs(d));
        sum_mm += 1000.0 * d;
      }
      const size_t n = abs_mm.size();
      std::snprintf(line, sizeof line, "; depth: %zu readings, median |error| %.2f mm, mean %+.2f mm", n,
                    medianOf(abs_mm), sum_mm / static_cast<double>(n));
      text += line;
    }
    lines.push_back(std::move(text));
  }
  return lines;
}

bool OracleTracks::cameraPose(int64_t t_ns, Transform* T_w_c) const {
  const auto after = std::lower_bound(gt_.begin(), gt_.end(), t_ns,
                                      [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  if (after == gt_.end()) return false;
  if (after->t_ns == t_ns) {
    *T_w_c = after->T_w_b * T_b_c_;
    return true;
  }
  if (after == gt_.begin()) return false;
  const StampedPose& before = *(after - 1);
  const double s = static_cast<double>(t_ns - before.t_ns) / static_cast<double>(after->t_ns - before.t_ns);
  *T_w_c = interpolate(before.T_w_b, after->T_w_b, s) * T_b_c_;
  return true;
}

void OracleTracks::apply(int64_t t_ns, FrameFeatures& features) {
  Transform T_w_c;
  if (!cameraPose(t_ns, &T_w_c)) {
    features.features.clear();
    features.num_with_depth = 0;
    return;
  }
  const Transform T_c_w = T_w_c.inverse();
  std::vector<TrackedFeature> kept;
  kept.reserve(features.features.size());
  // A track once lost never comes back: only this frame's points need keeping.
  std::unordered_map<uint64_t, Eigen::Vector3d> alive;
  int with_depth = 0;
  for (TrackedFeature f : features.features) {
    auto it = points_w_.find(f.id);
    if (it == points_w_.end()) {
      if (!(f.depth_m > 0.0)) continue;
      it = points_w_.emplace(f.id, T_w_c * (Eigen::Vector3d(f.xy.x(), f.xy.y(), 1.0) * f.depth_m)).first;
    }
    const Eigen::Vector3d p_c = T_c_w * it->second;
    if (p_c.z() <= 1e-3) continue;
    alive.emplace(f.id, it->second);
    f.xy = p_c.head<2>() / p_c.z();
    const Eigen::Vector2d uv_true = camera_.normalizedToPixel(f.xy);
    for (AgeBin& b : bins_) {
      if (f.track_length >= b.min_length && f.track_length <= b.max_length) {
        b.errors_px.push_back(static_cast<float>((f.uv - uv_true).norm()));
        if (f.depth_m > 0.0) b.depth_errors_m.push_back(static_cast<float>(f.depth_m - p_c.z()));
      }
    }
    f.uv = uv_true;
    if (f.depth_m > 0.0) {
      f.depth_m = p_c.z();
      ++with_depth;
    }
    kept.push_back(f);
  }
  features.features = std::move(kept);
  points_w_ = std::move(alive);
  features.num_with_depth = with_depth;
}

}  // namespace rgbdvio
