// The bowl's centre from its depth readings (objectCentreFromExtent) on frames the simulator
// renders of the closed-loop trial's room: from the side, where the patch at the box centre
// sees the near wall, and from above, where it sees into the bowl.
#include <wroma/guidance.h>
#include <wroma/trial.h>

#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/sim_config.h>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <utility>
#include <vector>

namespace wroma {
namespace {

namespace sim = rgbdvio::sim;

struct BowlView {
  rgbdvio::Transform T_w_c;
  cv::Mat depth_m;
  cv::Rect2f box;  ///< the bowl's pixels
};

class ObjectCentre : public ::testing::Test {
 protected:
  void SetUp() override {
    cfg_.seed = 11;
    camera_ = std::make_unique<rgbdvio::PinholeCamera>(cfg_.camera.camera());
    // A viewpoint 1.5 m from where the room puts the bowl, as in the trial's show pose.
    std::vector<rgbdvio::Transform> layout(20, handCameraPose(Eigen::Vector3d(0.0, 0.0, 1.2), 0.0, -0.3));
    sim::SceneOptions so = cfg_.scene;
    so.target_distance_min_m = so.target_distance_max_m = 1.5;
    scene_ = std::make_unique<sim::Scene>(
        sim::Scene::buildIndoorRoom(layout, Eigen::Vector3d(0.0, 0.0, -1.0), so, cfg_.seed));
    for (size_t i = 0; i < scene_->primitives().size(); ++i) {
      if (scene_->primitives()[i].kind == sim::ScenePrimitive::Kind::bowl) bowl_index_ = static_cast<int>(i);
    }
    ASSERT_GE(bowl_index_, 0);
    bowl_ = scene_->target().center_w;
    renderer_ = std::make_unique<sim::RgbdRenderer>(*scene_, *camera_, cfg_.camera.depth, cfg_.render);
    options_.min_depth_m = cfg_.camera.depth.min_depth_m;
    options_.max_depth_m = cfg_.camera.depth.max_depth_m;
  }

  /// The frame from `horizontal_m` away (back towards the layout's viewpoint) and `above_m`
  /// over the bowl's centre, looking at it.
  BowlView view(double horizontal_m, double above_m) const {
    Eigen::Vector2d back = -bowl_.head<2>();
    back.normalize();
    const Eigen::Vector3d p(bowl_.x() + horizontal_m * back.x(), bowl_.y() + horizontal_m * back.y(),
                            bowl_.z() + above_m);
    BowlView v;
    v.T_w_c = handCameraPose(p, std::atan2(-back.y(), -back.x()), -std::atan2(above_m, horizontal_m));
    const sim::RenderedFrame img = renderer_->render(v.T_w_c, v.T_w_c, 1);
    int x0 = img.primitive.cols, y0 = img.primitive.rows, x1 = -1, y1 = -1;
    for (int y = 0; y < img.primitive.rows; ++y) {
      for (int x = 0; x < img.primitive.cols; ++x) {
        if (img.primitive.at<int32_t>(y, x) != bowl_index_) continue;
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
    }
    v.box = cv::Rect2f(static_cast<float>(x0), static_cast<float>(y0), static_cast<float>(x1 - x0 + 1),
                       static_cast<float>(y1 - y0 + 1));
    v.depth_m = img.depth_m;
    return v;
  }

  /// The error of the patch's point (depth × ray through the box centre) and of the extent's
  /// centre, in metres from the bowl's centre.
  std::pair<double, double> errors(const BowlView& v) const {
    const cv::Point2f c = (v.box.tl() + v.box.br()) * 0.5f;
    const DepthPatchResult patch = depthPatchMedian(v.depth_m, Eigen::Vector2d(c.x, c.y), options_);
    EXPECT_TRUE(patch.valid);
    const Eigen::Vector3d truth_c = v.T_w_c.inverse() * bowl_;
    const Eigen::Vector3d patch_c = patch.depth_m * camera_->unproject(Eigen::Vector2d(c.x, c.y));
    const auto centre = objectCentreFromExtent(v.depth_m, v.box, patch.depth_m, *camera_,
                                               v.T_w_c.rotation().toRotationMatrix(), options_);
    EXPECT_TRUE(centre.has_value());
    return {(patch_c - truth_c).norm(), centre ? (*centre - truth_c).norm() : 1e9};
  }

  sim::SimConfig cfg_;
  std::unique_ptr<rgbdvio::PinholeCamera> camera_;
  std::unique_ptr<sim::Scene> scene_;
  std::unique_ptr<sim::RgbdRenderer> renderer_;
  int bowl_index_ = -1;
  Eigen::Vector3d bowl_;
  GuidanceOptions options_;
};

TEST_F(ObjectCentre, FromTheSideTheExtentFindsTheCentreBehindTheNearWall) {
  const auto [patch_m, extent_m] = errors(view(2.0, 0.45));
  EXPECT_GT(patch_m, 0.08);  // the near wall, about a radius (0.13 m) short
  EXPECT_LT(extent_m, 0.04);
}

TEST_F(ObjectCentre, FromAboveTheExtentFindsTheCentreThePatchOvershoots) {
  const auto [patch_m, extent_m] = errors(view(0.6, 0.45));
  EXPECT_GT(patch_m, 0.05);  // into the bowl, beyond its centre
  EXPECT_LT(extent_m, 0.04);
}

TEST_F(ObjectCentre, ACutOffBoxOrNoDepthFallsBackToThePatch) {
  BowlView v = view(2.0, 0.45);
  const Eigen::Matrix3d R_w_c = v.T_w_c.rotation().toRotationMatrix();
  cv::Rect2f at_border = v.box;
  at_border.x = 0.0f;
  EXPECT_FALSE(objectCentreFromExtent(v.depth_m, at_border, 2.0, *camera_, R_w_c, options_));
  EXPECT_FALSE(objectCentreFromExtent(cv::Mat::zeros(v.depth_m.size(), CV_32FC1), v.box, 2.0, *camera_, R_w_c,
                                      options_));
  EXPECT_FALSE(objectCentreFromExtent(cv::Mat(), v.box, 2.0, *camera_, R_w_c, options_));
}

TEST_F(ObjectCentre, GuidanceStoresTheExtentsCentreWhenAsked) {
  const BowlView v = view(2.0, 0.45);
  GuidanceOptions o = options_;
  o.confirm_frames = 1;
  o.centre_from_extent = true;
  const rgbdvio::Transform T_b_c = cfg_.camera.T_b_c();
  Guidance with(*camera_, T_b_c, o);
  const rgbdvio::Transform T_w_b = v.T_w_c * T_b_c.inverse();
  Detection d;
  d.class_id = o.target_class_id;
  d.score = 0.9f;
  d.box = v.box;
  with.update(0, T_w_b, {d}, v.depth_m);
  ASSERT_TRUE(with.memory().has_value());
  EXPECT_LT((with.memory()->p_w - bowl_).norm(), 0.04);
  o.centre_from_extent = false;
  Guidance without(*camera_, T_b_c, o);
  without.update(0, T_w_b, {d}, v.depth_m);
  ASSERT_TRUE(without.memory().has_value());
  EXPECT_GT((without.memory()->p_w - bowl_).norm(), 0.08);
}

}  // namespace
}  // namespace wroma
