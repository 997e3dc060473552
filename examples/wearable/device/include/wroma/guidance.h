// Hand guidance (paper section IV): the target's centre point in the hand frame {H}, the three
// cases (I: in view with depth, II: in view beyond the depth range, III: out of view but seen
// before), and the command: backward when Z_h <= 0, else the distance and one of eight 45°
// sectors of the point projected on the virtual image plane, or forward inside the dead zone.
//
// Sector angle convention (the paper's figure, Fig. 4e): {H} has the camera's axes (x right,
// y down in the image, z forward) with its origin at the image centre; the angle of the
// projected point p̃ = (x_h, y_h) is θ = atan2(−y_h, x_h), so "up" (towards the top of the
// image) is +90° and down-left is the sector [−157.5°, −112.5°). Sector k (k = 0 right, 1
// up-right, ..., 7 down-right) covers [45k − 22.5°, 45k + 22.5°) modulo 360°.
#pragma once

#include <wroma/detector.h>

#include <rgbdvio/geometry/pinhole_camera.h>
#include <rgbdvio/geometry/transform.h>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace wroma {

enum class Direction { right, up_right, up, up_left, left, down_left, down, down_right };
/// "right", "up right", ..., "down left" (the words spoken).
const char* toString(Direction direction);
/// The haptic motors of a direction: one lateral motor, two for a diagonal.
uint8_t motorsFor(Direction direction);

/// θ = atan2(−y_h, x_h) in degrees, (−180°, 180°].
double sectorAngleDeg(double x_h, double y_h);
/// The sector holding θ (degrees, any value; wrapped to [−180°, 180°)).
Direction sectorFromAngle(double angle_deg);

enum class TargetCase {
  none,           ///< never seen (or forgotten): nothing to guide to
  in_view_depth,  ///< case I: detected, centre point from the depth patch
  in_view_far,    ///< case II: detected, no depth (beyond range): direction from the box
  remembered,     ///< case III: not detected now; the stored world point, current pose
};
const char* toString(TargetCase target_case);

enum class CommandKind {
  none,          ///< no target: the user should scan
  lateral,       ///< move the hand (or turn) in `direction`
  forward,       ///< aligned: move the hand forward `distance_m`
  backward,      ///< Z_h <= 0: the target is behind the hand
  walk_forward,  ///< aligned with a far target of unknown range: walk towards it
  reached,       ///< the hand is at the target
};
const char* toString(CommandKind kind);

struct GuidanceOptions {
  /// Camera → hand. Identity: {H} has the camera's axes, origin at the optical centre (the
  /// image centre of the paper's Fig. 4d).
  rgbdvio::Transform T_h_c;
  /// The target: COCO class index (bowl = 45) or, when negative, the label.
  int target_class_id = 45;
  std::string target_label = "bowl";
  float min_score = 0.4f;
  /// A detection is used only after this many consecutive frames with one (a lone false
  /// positive must not replace a good memory of the target).
  int confirm_frames = 3;
  /// ... among the last `confirm_window` frames (0: consecutive, i.e. a window of confirm_frames).
  /// A window longer than confirm_frames tolerates missed detections of a target the detector
  /// boxes on only some frames; a lone false positive still needs confirm_frames hits in it.
  int confirm_window = 0;
  /// "found" is announced again only after the target was out of sight this long.
  double refound_after_s = 3.0;

  /// Depth patch around the box centre: a (2h+1)² square, its median depth when at least
  /// `min_valid_depth_points` readings fall inside [min_depth_m, max_depth_m].
  int patch_half_size_px = 6;
  int min_valid_depth_points = 30;
  double min_depth_m = 0.3;
  double max_depth_m = 5.0;

  /// Aligned when the lateral offset sqrt(x_h² + y_h²) <= max(dead_zone_m, Z_h·tan(dead_zone_deg)).
  double dead_zone_m = 0.05;
  double dead_zone_deg = 5.0;
  /// |P_h| below this: "reached".
  double reached_distance_m = 0.10;
  /// Case II: the point stored for case III lies on the box's ray at this range (unknown
  /// range, flagged so; replaced as soon as depth measures it).
  double far_assumed_distance_m = 6.0;
  /// In view without depth and a remembered, measured point: case III (never "far away")
  /// unless the patch shows readings beyond the range and the memory's direction disagrees
  /// by more than this angle; when it agrees, its range is kept with the fresh bearing.
  double bearing_consistency_deg = 10.0;

  /// Case I: the patch at the box centre measures the object's near surface, not its centre.
  /// With centre_behind_surface > 0 the stored point moves that fraction of the box's width
  /// (in metres at the patch's depth: width_px · depth / f_x), at most centre_behind_max_m,
  /// away from the camera along the ray's horizontal part (gravity along −z of the world
  /// frame): the full push seen from the side, none from straight above, where the patch sees
  /// into the object. 0.5 puts a round object's centre half its width behind its near wall.
  double centre_behind_surface = 0.0;
  double centre_behind_max_m = 0.15;
  /// Case I: the centre from the object's extent instead (objectCentreFromExtent), which holds
  /// from the side, where the patch sees the near wall, and from above, where it sees into the
  /// object. Readings within extent_depth_band_m of the patch's depth are the object's; those
  /// within extent_support_m of their lowest fifth percentile are its support (the table); a box
  /// touching the image border, or fewer than min_valid_depth_points readings, falls back to
  /// the patch. Replaces centre_behind_surface when it applies.
  bool centre_from_extent = false;
  double extent_depth_band_m = 0.30;
  double extent_support_m = 0.01;

  /// Case III uncertainty: σ = sigma_seen_m + growth_per_s·(time since seen)
  ///                         + growth_per_m·(distance travelled since seen); uncertain above
  /// uncertain_sigma_m. It stands for VIO drift and for the object having been moved.
  double sigma_seen_m = 0.02;
  double sigma_growth_per_s = 0.002;
  double sigma_growth_per_m = 0.02;
  double uncertain_sigma_m = 0.30;

  void validate() const;  ///< throws rgbdvio::ConfigError naming the field
};

/// The median of the valid depths in the patch around `centre_px`.
struct DepthPatchResult {
  bool valid = false;
  double depth_m = 0.0;
  int valid_points = 0;  ///< readings inside the range
  int beyond_range = 0;  ///< readings > max_depth_m (a far target; Structure Core gives 0 there)
  int patch_points = 0;  ///< pixels of the patch inside the image
};
DepthPatchResult depthPatchMedian(const cv::Mat& depth_m, const Eigen::Vector2d& centre_px,
                                  const GuidanceOptions& options);

/// The centre of a round object (a bowl, a cup) in the camera frame, from the depth readings in
/// its box: across the horizontal view direction, the middle of the readings' extent; along it,
/// the nearest reading plus half that width (a round object is as deep as it is wide); upright,
/// the middle of their height above the support. Gravity is along −z of the world frame that
/// R_w_c maps to. Looking nearly straight down, the middle of the extent on both horizontal
/// axes. Nothing when the box touches the image border or too few readings are the object's
/// (GuidanceOptions::centre_from_extent).
std::optional<Eigen::Vector3d> objectCentreFromExtent(const cv::Mat& depth_m, const cv::Rect2f& box,
                                                      double reference_depth_m,
                                                      const rgbdvio::PinholeCamera& camera,
                                                      const Eigen::Matrix3d& R_w_c, const GuidanceOptions& options);

/// What the guidance concluded for one frame.
struct GuidanceOutput {
  int64_t t_ns = 0;
  TargetCase target_case = TargetCase::none;
  CommandKind kind = CommandKind::none;
  Direction direction = Direction::right;         ///< meaningful when kind == lateral
  Eigen::Vector3d p_h = Eigen::Vector3d::Zero();  ///< target centre in {H} (range_known)
  bool range_known = false;                       ///< false: case II, or case III of a point only seen far away
  double distance_m = 0.0;                        ///< Z_h when range_known
  double angle_deg = 0.0;                         ///< sector angle of p̃
  double lateral_m = 0.0;                         ///< sqrt(x_h² + y_h²) when range_known
  bool newly_found = false;                       ///< detected now, not on the previous frame
  double target_sigma_m = 0.0;
  bool target_uncertain = false;
  bool detected = false;
  cv::Rect2f box;          ///< when detected
  DepthPatchResult depth;  ///< when detected
};

/// The target's world point, kept across frames.
struct TargetMemory {
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
  bool range_known = false;
  int64_t t_seen_ns = 0;
  double travelled_m = 0.0;  ///< camera path length since t_seen_ns
  double widened_m = 0.0;    ///< added to σ since t_seen_ns (widenMemory: estimator resets)
};

class Guidance {
 public:
  /// `T_b_c`: camera → IMU body, as the estimator uses it. Throws ConfigError on bad options.
  Guidance(const rgbdvio::PinholeCamera& camera, const rgbdvio::Transform& T_b_c, const GuidanceOptions& options = {});

  /// One frame: the estimator's body pose T_w_b, the detector's output and the aligned depth
  /// image (CV_32FC1 metres; empty when the frame has none).
  GuidanceOutput update(int64_t t_ns, const rgbdvio::Transform& T_w_b, const std::vector<Detection>& detections,
                        const cv::Mat& depth_m);
  /// The same with the depth already reduced (a simulated sensor, or a test): `depth`
  /// describes the patch around the chosen detection's box centre.
  GuidanceOutput update(int64_t t_ns, const rgbdvio::Transform& T_w_b, const std::vector<Detection>& detections,
                        const DepthPatchResult& depth);

  /// The best detection of the target class (highest score above min_score), if any.
  std::optional<Detection> pickTarget(const std::vector<Detection>& detections) const;
  /// The command for a target point in {H} with known range (cases I and III).
  GuidanceOutput commandForPoint(const Eigen::Vector3d& p_h) const;
  /// Forgets the target (a new task, or an estimator reset changed the world frame).
  void forget() { memory_.reset(); }
  /// Keeps the target but adds `sigma_m` to its uncertainty: an estimator reset whose new
  /// session continues the output frame (placed where the IMU dead-reckoned it) keeps the
  /// target's place up to the dead-reckoning error.
  void widenMemory(double sigma_m) {
    if (memory_) memory_->widened_m += sigma_m;
  }
  /// Stores the target at a known world point, as if measured at t_ns (a map, or the trial's
  /// ground truth in PerceptionOracle).
  void remember(int64_t t_ns, const Eigen::Vector3d& p_w) { memory_ = TargetMemory{p_w, true, t_ns, 0.0, 0.0}; }
  const std::optional<TargetMemory>& memory() const { return memory_; }
  const GuidanceOptions& options() const { return options_; }

 private:
  GuidanceOutput updateImpl(int64_t t_ns, const rgbdvio::Transform& T_w_b, const std::optional<Detection>& target,
                            const DepthPatchResult& depth, const std::optional<Eigen::Vector3d>& centre_c);
  double sigmaNow(int64_t t_ns) const;

  rgbdvio::PinholeCamera camera_;
  rgbdvio::Transform T_b_c_;
  GuidanceOptions options_;
  std::optional<TargetMemory> memory_;
  std::optional<Eigen::Vector3d> last_p_w_c_;
  int64_t last_detected_ns_ = 0;
  bool ever_detected_ = false;
  int consecutive_detections_ = 0;
  std::deque<bool> recent_detections_;  ///< the last confirm_window frames (confirm_window > 0)
};

}  // namespace wroma
