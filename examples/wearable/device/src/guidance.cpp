#include <wroma/guidance.h>
#include <wroma/haptic_protocol.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>

namespace wroma {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw rgbdvio::ConfigError("GuidanceOptions." + field + ": expected " + expected);
}

}  // namespace

const char* toString(Direction d) {
  switch (d) {
    case Direction::right:
      return "right";
    case Direction::up_right:
      return "up right";
    case Direction::up:
      return "up";
    case Direction::up_left:
      return "up left";
    case Direction::left:
      return "left";
    case Direction::down_left:
      return "down left";
    case Direction::down:
      return "down";
    case Direction::down_right:
      return "down right";
  }
  return "?";
}

uint8_t motorsFor(Direction d) {
  switch (d) {
    case Direction::right:
      return motor::kRight;
    case Direction::up_right:
      return motor::kUp | motor::kRight;
    case Direction::up:
      return motor::kUp;
    case Direction::up_left:
      return motor::kUp | motor::kLeft;
    case Direction::left:
      return motor::kLeft;
    case Direction::down_left:
      return motor::kDown | motor::kLeft;
    case Direction::down:
      return motor::kDown;
    case Direction::down_right:
      return motor::kDown | motor::kRight;
  }
  return 0;
}

const char* toString(TargetCase c) {
  switch (c) {
    case TargetCase::none:
      return "none";
    case TargetCase::in_view_depth:
      return "I";
    case TargetCase::in_view_far:
      return "II";
    case TargetCase::remembered:
      return "III";
  }
  return "?";
}

const char* toString(CommandKind k) {
  switch (k) {
    case CommandKind::none:
      return "none";
    case CommandKind::lateral:
      return "lateral";
    case CommandKind::forward:
      return "forward";
    case CommandKind::backward:
      return "backward";
    case CommandKind::walk_forward:
      return "walk_forward";
    case CommandKind::reached:
      return "reached";
  }
  return "?";
}

double sectorAngleDeg(double x_h, double y_h) {
  return std::atan2(-y_h, x_h) * kRadToDeg;
}

Direction sectorFromAngle(double angle_deg) {
  // Shift so that sector 0 starts at 0: [−22.5°, 22.5°) → [0°, 45°).
  double a = std::fmod(angle_deg + 22.5, 360.0);
  if (a < 0.0) a += 360.0;
  const int k = std::min(7, static_cast<int>(std::floor(a / 45.0)));
  return static_cast<Direction>(k);
}

void GuidanceOptions::validate() const {
  require(target_class_id >= 0 || !target_label.empty(), "target_class_id/target_label",
          "a class index >= 0 or a non-empty label");
  require(min_score >= 0.0f && min_score <= 1.0f, "min_score", "a value in [0, 1]");
  require(confirm_frames >= 1, "confirm_frames", ">= 1 frame");
  require(confirm_window >= 0, "confirm_window", ">= 0 frames (0: consecutive)");
  require(refound_after_s >= 0.0, "refound_after_s", ">= 0 seconds");
  require(patch_half_size_px >= 0 && patch_half_size_px <= 100, "patch_half_size_px", "0..100 pixels");
  const int patch = (2 * patch_half_size_px + 1) * (2 * patch_half_size_px + 1);
  require(min_valid_depth_points >= 1 && min_valid_depth_points <= patch, "min_valid_depth_points",
          "1.." + std::to_string(patch) + " (the patch's pixel count)");
  require(min_depth_m > 0.0 && max_depth_m > min_depth_m, "min_depth_m/max_depth_m", "0 < min < max");
  require(dead_zone_m >= 0.0 && std::isfinite(dead_zone_m), "dead_zone_m", "a finite value >= 0");
  require(dead_zone_deg >= 0.0 && dead_zone_deg < 45.0, "dead_zone_deg", "[0, 45) degrees");
  require(reached_distance_m >= 0.0, "reached_distance_m", ">= 0");
  require(far_assumed_distance_m > 0.0, "far_assumed_distance_m", "> 0");
  require(bearing_consistency_deg >= 0.0 && bearing_consistency_deg < 90.0, "bearing_consistency_deg", "[0, 90)");
  require(sigma_seen_m >= 0.0 && sigma_growth_per_s >= 0.0 && sigma_growth_per_m >= 0.0, "sigma_*", "values >= 0");
  require(uncertain_sigma_m > 0.0, "uncertain_sigma_m", "> 0");
  require(centre_behind_surface >= 0.0 && centre_behind_surface <= 1.0, "centre_behind_surface", "[0, 1]");
  require(centre_behind_max_m >= 0.0, "centre_behind_max_m", ">= 0");
  require(extent_depth_band_m > 0.0 && extent_support_m >= 0.0, "extent_depth_band_m/extent_support_m",
          "band > 0, support >= 0");
}

namespace {

/// The q-quantile (0..1) of `v` (reordered).
double quantile(std::vector<double>& v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::optional<Eigen::Vector3d> objectCentreFromExtent(const cv::Mat& depth, const cv::Rect2f& box,
                                                      double reference_depth_m, const rgbdvio::PinholeCamera& camera,
                                                      const Eigen::Matrix3d& R_w_c, const GuidanceOptions& o) {
  if (depth.empty()) return std::nullopt;
  if (depth.type() != CV_32FC1) throw rgbdvio::InputError("objectCentreFromExtent: depth must be CV_32FC1 metres");
  constexpr float kBorderPx = 2.0f;  // a box this close to the border may be cut off
  if (box.x < kBorderPx || box.y < kBorderPx || box.x + box.width > depth.cols - kBorderPx ||
      box.y + box.height > depth.rows - kBorderPx) {
    return std::nullopt;
  }
  const int u0 = static_cast<int>(std::ceil(box.x)), v0 = static_cast<int>(std::ceil(box.y));
  const int u1 = static_cast<int>(box.x + box.width), v1 = static_cast<int>(box.y + box.height);
  const int step = std::max(1, static_cast<int>(std::max(box.width, box.height) / 48.0f));  // at most ~2300 readings
  std::vector<Eigen::Vector3d> points;  // camera-centred, world-aligned
  for (int v = v0; v < v1; v += step) {
    const float* row = depth.ptr<float>(v);
    for (int u = u0; u < u1; u += step) {
      const double d = row[u];
      if (!(d >= o.min_depth_m && d <= o.max_depth_m) || std::abs(d - reference_depth_m) > o.extent_depth_band_m) {
        continue;
      }
      points.push_back(R_w_c * (d * camera.unproject(Eigen::Vector2d(u, v))));
    }
  }
  if (static_cast<int>(points.size()) < o.min_valid_depth_points) return std::nullopt;
  std::vector<double> z;
  z.reserve(points.size());
  for (const auto& p : points) z.push_back(p.z());
  const double support_z = quantile(z, 0.05) + o.extent_support_m;
  std::vector<Eigen::Vector3d> object;
  for (const auto& p : points) {
    if (p.z() > support_z) object.push_back(p);
  }
  if (static_cast<int>(object.size()) < o.min_valid_depth_points) object = points;

  Eigen::Vector2d along = R_w_c.col(2).head<2>();
  const bool from_above = along.norm() < 0.3;  // within ~17° of straight down
  along = from_above ? Eigen::Vector2d::UnitX() : Eigen::Vector2d(along.normalized());
  const Eigen::Vector2d across(-along.y(), along.x());
  std::vector<double> a, b;
  a.reserve(object.size());
  b.reserve(object.size());
  z.clear();
  for (const auto& p : object) {
    a.push_back(p.head<2>().dot(along));
    b.push_back(p.head<2>().dot(across));
    z.push_back(p.z());
  }
  const double b_lo = quantile(b, 0.02), b_hi = quantile(b, 0.98);
  const double a_lo = quantile(a, 0.02);
  const double a_mid = from_above ? 0.5 * (a_lo + quantile(a, 0.98)) : a_lo + 0.5 * (b_hi - b_lo);
  const double z_mid = 0.5 * (quantile(z, 0.02) + quantile(z, 0.98));
  const Eigen::Vector2d horizontal = a_mid * along + 0.5 * (b_lo + b_hi) * across;
  return R_w_c.transpose() * Eigen::Vector3d(horizontal.x(), horizontal.y(), z_mid);
}

DepthPatchResult depthPatchMedian(const cv::Mat& depth, const Eigen::Vector2d& centre, const GuidanceOptions& o) {
  DepthPatchResult r;
  if (depth.empty()) return r;
  if (depth.type() != CV_32FC1) throw rgbdvio::InputError("depthPatchMedian: depth must be CV_32FC1 metres");
  const int cu = static_cast<int>(std::lround(centre.x()));
  const int cv_ = static_cast<int>(std::lround(centre.y()));
  std::vector<float> values;
  values.reserve(static_cast<size_t>((2 * o.patch_half_size_px + 1) * (2 * o.patch_half_size_px + 1)));
  for (int v = cv_ - o.patch_half_size_px; v <= cv_ + o.patch_half_size_px; ++v) {
    if (v < 0 || v >= depth.rows) continue;
    const float* row = depth.ptr<float>(v);
    for (int u = cu - o.patch_half_size_px; u <= cu + o.patch_half_size_px; ++u) {
      if (u < 0 || u >= depth.cols) continue;
      ++r.patch_points;
      const float z = row[u];
      if (!std::isfinite(z) || z <= 0.0f) continue;
      if (z > o.max_depth_m) {
        ++r.beyond_range;
      } else if (z >= o.min_depth_m) {
        values.push_back(z);
      }
    }
  }
  r.valid_points = static_cast<int>(values.size());
  if (r.valid_points < o.min_valid_depth_points) return r;
  // Median: robust to the background and foreground pixels a box centre patch picks up.
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double med = values[mid];
  if (values.size() % 2 == 0) {
    const float lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    med = 0.5 * (med + lower);
  }
  r.valid = true;
  r.depth_m = med;
  return r;
}

Guidance::Guidance(const rgbdvio::PinholeCamera& camera, const rgbdvio::Transform& T_b_c,
                   const GuidanceOptions& options)
    : camera_(camera), T_b_c_(T_b_c), options_(options) {
  options_.validate();
}

std::optional<Detection> Guidance::pickTarget(const std::vector<Detection>& detections) const {
  std::optional<Detection> best;
  for (const Detection& d : detections) {
    const bool is_target =
        options_.target_class_id >= 0 ? d.class_id == options_.target_class_id : d.label == options_.target_label;
    if (!is_target || d.score < options_.min_score || d.box.width <= 0.0f || d.box.height <= 0.0f) continue;
    if (!best || d.score > best->score) best = d;
  }
  return best;
}

GuidanceOutput Guidance::commandForPoint(const Eigen::Vector3d& p_h) const {
  GuidanceOutput out;
  out.p_h = p_h;
  out.range_known = true;
  out.distance_m = p_h.z();
  out.lateral_m = std::hypot(p_h.x(), p_h.y());
  out.angle_deg = sectorAngleDeg(p_h.x(), p_h.y());
  if (p_h.norm() <= options_.reached_distance_m) {
    out.kind = CommandKind::reached;
  } else if (p_h.z() <= 0.0) {
    out.kind = CommandKind::backward;
  } else {
    const double allowed = std::max(options_.dead_zone_m, p_h.z() * std::tan(options_.dead_zone_deg / kRadToDeg));
    if (out.lateral_m <= allowed) {
      out.kind = CommandKind::forward;
    } else {
      out.kind = CommandKind::lateral;
      out.direction = sectorFromAngle(out.angle_deg);
    }
  }
  return out;
}

double Guidance::sigmaNow(int64_t t_ns) const {
  if (!memory_) return 0.0;
  const double dt_s = std::max<int64_t>(0, t_ns - memory_->t_seen_ns) * 1e-9;
  return options_.sigma_seen_m + options_.sigma_growth_per_s * dt_s +
         options_.sigma_growth_per_m * memory_->travelled_m + memory_->widened_m;
}

GuidanceOutput Guidance::update(int64_t t_ns, const rgbdvio::Transform& T_w_b, const std::vector<Detection>& detections,
                                const cv::Mat& depth) {
  const std::optional<Detection> target = pickTarget(detections);
  DepthPatchResult patch;
  std::optional<Eigen::Vector3d> centre_c;
  if (target) {
    const cv::Point2f c = (target->box.tl() + target->box.br()) * 0.5f;
    patch = depthPatchMedian(depth, Eigen::Vector2d(c.x, c.y), options_);
    if (patch.valid && options_.centre_from_extent) {
      const Eigen::Matrix3d R_w_c = (T_w_b.rotation() * T_b_c_.rotation()).toRotationMatrix();
      centre_c = objectCentreFromExtent(depth, target->box, patch.depth_m, camera_, R_w_c, options_);
    }
  }
  return updateImpl(t_ns, T_w_b, target, patch, centre_c);
}

GuidanceOutput Guidance::update(int64_t t_ns, const rgbdvio::Transform& T_w_b, const std::vector<Detection>& detections,
                                const DepthPatchResult& depth) {
  return updateImpl(t_ns, T_w_b, pickTarget(detections), depth, std::nullopt);
}

GuidanceOutput Guidance::updateImpl(int64_t t_ns, const rgbdvio::Transform& T_w_b,
                                    const std::optional<Detection>& raw_target, const DepthPatchResult& depth,
                                    const std::optional<Eigen::Vector3d>& centre_c) {
  consecutive_detections_ = raw_target ? consecutive_detections_ + 1 : 0;
  bool confirmed = consecutive_detections_ >= options_.confirm_frames;
  if (options_.confirm_window > options_.confirm_frames) {
    recent_detections_.push_back(raw_target.has_value());
    if (static_cast<int>(recent_detections_.size()) > options_.confirm_window) recent_detections_.pop_front();
    const int hits = static_cast<int>(std::count(recent_detections_.begin(), recent_detections_.end(), true));
    confirmed = raw_target.has_value() && hits >= options_.confirm_frames;
  }
  const std::optional<Detection> target = confirmed ? raw_target : std::optional<Detection>();
  const rgbdvio::Transform T_w_c = T_w_b * T_b_c_;
  const rgbdvio::Transform T_h_w = options_.T_h_c * T_w_c.inverse();
  if (last_p_w_c_ && memory_) memory_->travelled_m += (T_w_c.translation() - *last_p_w_c_).norm();
  last_p_w_c_ = T_w_c.translation();

  GuidanceOutput out;
  const bool newly_found =
      target.has_value() && (!ever_detected_ || (t_ns - last_detected_ns_) * 1e-9 > options_.refound_after_s);
  if (target) {
    ever_detected_ = true;
    last_detected_ns_ = t_ns;
  }

  if (target) {
    const cv::Point2f c = (target->box.tl() + target->box.br()) * 0.5f;
    const Eigen::Vector3d ray_c = camera_.unproject(Eigen::Vector2d(c.x, c.y));  // (x, y, 1)
    if (depth.valid) {
      // Case I: the patch's median depth is the centre point's z in the camera frame.
      Eigen::Vector3d p_c = centre_c ? *centre_c : Eigen::Vector3d(depth.depth_m * ray_c);
      if (options_.centre_behind_surface > 0.0 && !centre_c) {
        const double width_m = target->box.width * depth.depth_m / camera_.fx();
        const double push = std::min(options_.centre_behind_max_m, options_.centre_behind_surface * width_m);
        Eigen::Vector3d along_w = T_w_c.rotation() * ray_c.normalized();
        along_w.z() = 0.0;  // |along_w| = cos(elevation of the ray)
        p_c += push * (T_w_c.rotation().conjugate() * along_w);
      }
      memory_ = TargetMemory{T_w_c * p_c, true, t_ns, 0.0};
      out = commandForPoint(options_.T_h_c * p_c);
      out.target_case = TargetCase::in_view_depth;
    } else {
      const Eigen::Vector3d dir_w = T_w_c.rotation() * ray_c.normalized();
      // "Far" needs evidence: readings beyond the range in the patch. A patch without any
      // reading (the hand closer than the sensor's minimum range, a dark or shiny surface)
      // says nothing about the range, so a measured memory wins then.
      const bool sensor_says_far = depth.beyond_range >= options_.min_valid_depth_points;
      bool use_memory = false;
      if (memory_ && memory_->range_known) {
        const Eigen::Vector3d to_mem = memory_->p_w - T_w_c.translation();
        const double angle = std::acos(std::clamp(to_mem.normalized().dot(dir_w), -1.0, 1.0)) * kRadToDeg;
        const bool consistent = angle <= options_.bearing_consistency_deg;
        use_memory = consistent || !sensor_says_far;
        // Seen where the measured point is expected: keep its range, refresh its bearing.
        if (consistent) memory_->p_w = T_w_c.translation() + to_mem.norm() * dir_w;
      }
      if (use_memory) {
        out = commandForPoint(T_h_w * memory_->p_w);
        out.target_case = TargetCase::remembered;
      } else {
        // Case II: direction from the box; "found, far away" until depth measures it.
        memory_ = TargetMemory{T_w_c.translation() + options_.far_assumed_distance_m * dir_w, false, t_ns, 0.0};
        const Eigen::Vector3d ray_h = options_.T_h_c.rotation() * ray_c;
        out.target_case = TargetCase::in_view_far;
        out.range_known = false;
        out.angle_deg = sectorAngleDeg(ray_h.x(), ray_h.y());
        const double off_axis_deg = std::atan2(std::hypot(ray_h.x(), ray_h.y()), ray_h.z()) * kRadToDeg;
        if (ray_h.z() <= 0.0) {
          out.kind = CommandKind::backward;
        } else if (off_axis_deg <= options_.dead_zone_deg) {
          out.kind = CommandKind::walk_forward;
        } else {
          out.kind = CommandKind::lateral;
          out.direction = sectorFromAngle(out.angle_deg);
        }
      }
    }
    out.detected = true;
    out.box = target->box;
    out.depth = depth;
  } else if (memory_) {
    // Case III: the stored world point through the current pose.
    const bool range_known = memory_->range_known;
    out = commandForPoint(T_h_w * memory_->p_w);
    out.target_case = TargetCase::remembered;
    out.range_known = range_known;
    if (!range_known && (out.kind == CommandKind::forward || out.kind == CommandKind::reached)) {
      out.kind = CommandKind::walk_forward;  // an assumed range proves nothing about reaching it
    }
  }
  out.t_ns = t_ns;
  out.newly_found = newly_found;
  out.target_sigma_m = sigmaNow(t_ns);
  out.target_uncertain = out.target_case == TargetCase::remembered && out.target_sigma_m > options_.uncertain_sigma_m;
  return out;
}

}  // namespace wroma
