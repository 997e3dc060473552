#include <wroma/simulated_detector.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>

namespace wroma {

void SimulatedDetectorOptions::validate() const {
  const auto prob = [](double p) { return p >= 0.0 && p <= 1.0; };
  const auto fail = [](const std::string& f, const std::string& e) {
    throw rgbdvio::ConfigError("SimulatedDetectorOptions." + f + ": expected " + e);
  };
  if (!prob(hit_probability)) fail("hit_probability", "[0, 1]");
  if (!prob(far_hit_probability)) fail("far_hit_probability", "[0, 1]");
  if (!prob(false_positive_rate)) fail("false_positive_rate", "[0, 1] per frame");
  if (!(min_range_m >= 0.0 && reliable_range_m > min_range_m && max_range_m >= reliable_range_m)) {
    fail("min_range_m/reliable_range_m/max_range_m", "0 <= min < reliable <= max");
  }
  if (!(min_visible_fraction > 0.0 && min_visible_fraction <= 1.0)) fail("min_visible_fraction", "(0, 1]");
  if (!(box_noise_px >= 0.0 && box_noise_fraction >= 0.0)) fail("box_noise_px/box_noise_fraction", ">= 0");
  if (!(score_mean > 0.0f && score_mean <= 1.0f)) fail("score_mean", "(0, 1]");
  if (!(target.size_m.minCoeff() > 0.0) || !target.p_w.allFinite()) fail("target", "a finite centre and positive size");
  if (target.class_id < 0 || target.label.empty()) fail("target.class_id/label", "a class index >= 0 and a label");
}

SimulatedDetector::SimulatedDetector(const rgbdvio::PinholeCamera& camera, const rgbdvio::Transform& T_b_c,
                                     const SimulatedDetectorOptions& options, PoseLookup pose_lookup)
    : camera_(camera), T_b_c_(T_b_c), options_(options), pose_lookup_(std::move(pose_lookup)), rng_(options.seed) {
  options_.validate();
}

SimulatedDetector::PoseLookup SimulatedDetector::fromTrajectory(rgbdvio::Trajectory gt) {
  if (gt.empty()) throw rgbdvio::DataError("SimulatedDetector: the ground-truth trajectory is empty");
  return [gt = std::move(gt)](int64_t t_ns) -> std::optional<rgbdvio::Transform> {
    if (t_ns < gt.front().t_ns || t_ns > gt.back().t_ns) return std::nullopt;
    const auto it = std::lower_bound(gt.begin(), gt.end(), t_ns,
                                     [](const rgbdvio::StampedPose& p, int64_t t) { return p.t_ns < t; });
    if (it->t_ns == t_ns || it == gt.begin()) return it->T_w_b;
    const auto prev = std::prev(it);
    const double s = static_cast<double>(t_ns - prev->t_ns) / static_cast<double>(it->t_ns - prev->t_ns);
    return rgbdvio::interpolate(prev->T_w_b, it->T_w_b, s);
  };
}

double SimulatedDetector::hitProbability(double range) const {
  const auto& o = options_;
  if (range < o.min_range_m || range > o.max_range_m) return 0.0;
  if (range <= o.reliable_range_m) return o.hit_probability;
  const double s = (range - o.reliable_range_m) / std::max(1e-9, o.max_range_m - o.reliable_range_m);
  return o.hit_probability + s * (o.far_hit_probability - o.hit_probability);
}

std::optional<cv::Rect2f> SimulatedDetector::projectTarget(const rgbdvio::Transform& T_w_c,
                                                           double* visible_fraction) const {
  const rgbdvio::Transform T_c_w = T_w_c.inverse();
  const Eigen::Vector3d half = 0.5 * options_.target.size_m;
  double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner =
        options_.target.p_w +
        Eigen::Vector3d((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(), (k & 4) ? half.z() : -half.z());
    const Eigen::Vector3d p_c = T_c_w * corner;
    if (p_c.z() < 0.01) return std::nullopt;  // part of the object behind the camera
    const Eigen::Vector2d uv = camera_.project(p_c);
    u0 = std::min(u0, uv.x());
    v0 = std::min(v0, uv.y());
    u1 = std::max(u1, uv.x());
    v1 = std::max(v1, uv.y());
  }
  const double area = (u1 - u0) * (v1 - v0);
  const double cu0 = std::max(u0, 0.0), cv0 = std::max(v0, 0.0);
  const double cu1 = std::min(u1, static_cast<double>(camera_.width())),
               cv1 = std::min(v1, static_cast<double>(camera_.height()));
  if (cu1 <= cu0 || cv1 <= cv0 || area <= 0.0) return std::nullopt;
  const double fraction = (cu1 - cu0) * (cv1 - cv0) / area;
  if (visible_fraction != nullptr) *visible_fraction = fraction;
  return cv::Rect2f(static_cast<float>(cu0), static_cast<float>(cv0), static_cast<float>(cu1 - cu0),
                    static_cast<float>(cv1 - cv0));
}

std::vector<Detection> SimulatedDetector::detect(const cv::Mat& /*bgr*/, int64_t t_ns) {
  if (!pose_lookup_) throw rgbdvio::ConfigError("SimulatedDetector: detect() needs a pose lookup");
  const std::optional<rgbdvio::Transform> T_w_b = pose_lookup_(t_ns);
  if (!T_w_b) return {};
  return detectFrom(*T_w_b * T_b_c_);
}

std::vector<Detection> SimulatedDetector::detectFrom(const rgbdvio::Transform& T_w_c) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Detection> out;
  // Draw every random number on every frame, whatever the outcome, so that one frame's
  // visibility does not shift the random stream of the frames after it.
  const double u_hit = uni(rng_);
  const double n[4] = {gauss(rng_), gauss(rng_), gauss(rng_), gauss(rng_)};
  const double u_score = uni(rng_);
  const double u_fp = uni(rng_);
  const double fp[5] = {uni(rng_), uni(rng_), uni(rng_), uni(rng_), uni(rng_)};

  double fraction = 0.0;
  const std::optional<cv::Rect2f> box = projectTarget(T_w_c, &fraction);
  const double range = (T_w_c.inverse() * options_.target.p_w).norm();
  if (box && fraction >= options_.min_visible_fraction && u_hit < hitProbability(range)) {
    const double w = box->width, h = box->height;
    const double su = options_.box_noise_px + options_.box_noise_fraction * w;
    const double sv = options_.box_noise_px + options_.box_noise_fraction * h;
    const double cu = box->x + 0.5 * w + su * n[0];
    const double cv = box->y + 0.5 * h + sv * n[1];
    const double nw = std::max(2.0, w + su * n[2]);
    const double nh = std::max(2.0, h + sv * n[3]);
    Detection d;
    d.class_id = options_.target.class_id;
    d.label = options_.target.label;
    d.score = static_cast<float>(std::clamp(options_.score_mean + 0.15 * (u_score - 0.5), 0.05, 1.0));
    d.box = cv::Rect2f(static_cast<float>(cu - 0.5 * nw), static_cast<float>(cv - 0.5 * nh), static_cast<float>(nw),
                       static_cast<float>(nh));
    out.push_back(d);
  }
  if (u_fp < options_.false_positive_rate) {
    Detection d;
    const bool as_target = fp[0] < 0.5;
    d.class_id = as_target ? options_.target.class_id : 41;
    d.label = as_target ? options_.target.label : "cup";
    d.score = static_cast<float>(0.4 + 0.3 * fp[1]);
    const float w = static_cast<float>(20.0 + 80.0 * fp[2]);
    d.box = cv::Rect2f(static_cast<float>(fp[3] * (camera_.width() - w)),
                       static_cast<float>(fp[4] * (camera_.height() - w)), w, w);
    out.push_back(d);
  }
  std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  return out;
}

}  // namespace wroma
