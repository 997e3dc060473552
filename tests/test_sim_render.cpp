// Tests of the simulator's scene and RGB-D renderer: exact geometry with noise off, texture
// sampling, the depth noise model, range limits, invalid discontinuities, the target's pose,
// determinism, and a room built around a real VCU-RVI trajectory.
#include <rgbdvio/error.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>
#include <rgbdvio/sim/texture.h>

#include "shared_data.h"

#include <gtest/gtest.h>

#include "test_helpers.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <memory>

namespace rgbdvio::sim {
namespace {
using test::noiseLibrary;

constexpr double kPi = 3.14159265358979323846;

PinholeCamera structureCore() {
  return PinholeCamera(640, 480, 459.357, 459.764, 332.695, 258.998);
}

// A square wall of side 40 m through the point p_c (camera frame = world frame here), with
// normal n_c (pointing at the camera), texture period tile_m.
Scene wallScene(const Eigen::Vector3d& p_c, const Eigen::Vector3d& n_c, double tile_m = 1.5) {
  Scene scene(noiseLibrary(), Eigen::Vector3d(0, -1, 0));
  const Eigen::Vector3d n = n_c.normalized();
  // u, v spanning the plane with u × v = n.
  const Eigen::Vector3d u = n.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d v = n.cross(u);
  scene.addQuad(p_c - 20.0 * u - 20.0 * v, u, v, 40.0, 40.0, 0, tile_m, tile_m);
  return scene;
}

// Analytic z of the plane n·(X − p) = 0 along the ray through pixel uv.
double analyticDepth(const PinholeCamera& cam, const Eigen::Vector3d& p, const Eigen::Vector3d& n, int x, int y) {
  const Eigen::Vector3d r = cam.unproject(Eigen::Vector2d(x, y));
  return n.dot(p) / n.dot(r);  // X = z r, r.z = 1
}

TEST(SimRender, DepthEqualsAnalyticRayPlaneDistance) {
  // A wall 2.5 m ahead, turned 35° about the vertical and 10° about x; with and without lens
  // distortion (EuRoC-like radial-tangential coefficients).
  const Eigen::Vector3d p(0.2, -0.1, 2.5);
  const Eigen::Vector3d n = (Eigen::AngleAxisd(0.61, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -1))
                                .normalized();
  const Scene scene = wallScene(p, n);
  for (const RadTanDistortion dist : {RadTanDistortion{}, RadTanDistortion{-0.28, 0.07, 2e-4, 2e-5}}) {
    const PinholeCamera cam(640, 480, 459.357, 459.764, 332.695, 258.998, dist);
    const RgbdRenderer renderer(scene, cam, DepthSensorParams{}, RenderOptions::ideal());
    const RenderedFrame f = renderer.render(Transform(), Transform(), 1);
    double max_rel = 0.0;
    int compared = 0;
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        const double z = analyticDepth(cam, p, n, x, y);
        ASSERT_GT(f.depth_true_m.at<float>(y, x), 0.0f) << "no hit at " << x << "," << y;
        max_rel = std::max(max_rel, std::abs(f.depth_true_m.at<float>(y, x) - z) / z);
        if (z >= 0.3 && z <= 5.0) {
          // noise off, no quantization: the measured depth is the exact one
          EXPECT_EQ(f.depth_m.at<float>(y, x), f.depth_true_m.at<float>(y, x));
          ++compared;
        } else {
          EXPECT_EQ(f.depth_m.at<float>(y, x), 0.0f);
        }
      }
    }
    // The renderer works in single precision: 1e-5 relative is 25 µm at 2.5 m, 100× below the
    // sensor's noise, and far above float rounding (≈1e-7).
    EXPECT_LT(max_rel, 1e-5);
    EXPECT_GT(compared, 200000);
  }
}

TEST(SimRender, ColorEqualsTextureSampledAtAnalyticHit) {
  // Near wall (1.2 m, 20° tilt): the pixel footprint is below one texel, so the renderer reads
  // mip level 0 bilinearly; the expected colour is that sample at the analytic hit point.
  const Eigen::Vector3d p(0.0, 0.0, 1.2);
  const Eigen::Vector3d n =
      (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1)).normalized();
  const Scene scene = wallScene(p, n, 1.5);
  const PinholeCamera cam = structureCore();
  const RgbdRenderer renderer(scene, cam, DepthSensorParams{}, RenderOptions::ideal());
  const RenderedFrame f = renderer.render(Transform(), Transform(), 3);
  const ScenePrimitive& wall = scene.primitives()[0];
  const Texture& tex = scene.textures().at(0);
  int checked = 0;
  for (int y = 3; y < 480; y += 17) {
    for (int x = 5; x < 640; x += 13) {
      const double z = analyticDepth(cam, p, n, x, y);
      const Eigen::Vector3d hit = z * cam.unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector2d st = wall.textureCoords(hit, tex.width(), tex.height());
      const Eigen::Vector3f expected = tex.sampleBilinear(static_cast<float>(st.x()), static_cast<float>(st.y()), 0);
      const cv::Vec3b got = f.color.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        // rounding to 8 bits (0.5) plus float texture coordinates (a few 1e-3 texel)
        EXPECT_NEAR(got[c], expected[c] * wall.tint[c], 0.6) << "pixel " << x << "," << y << " channel " << c;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(SimRender, FarSurfacesAreReadFromTheMipLevelOfTheirFootprint) {
  // Fronto-parallel wall at 4 m with a 0.5 m texture period: 512 texels/m × 4 m / 459.6 px ≈ 4.5
  // texels per pixel, i.e. lod ≈ 2.2. The pixel must be the trilinear sample at that lod (and
  // differ from the aliased level-0 sample).
  const Eigen::Vector3d p(0.0, 0.0, 4.0), n(0, 0, -1);
  const Scene scene = wallScene(p, n, 0.5);
  const PinholeCamera cam = structureCore();
  const RgbdRenderer renderer(scene, cam, DepthSensorParams{}, RenderOptions::ideal());
  const RenderedFrame f = renderer.render(Transform(), Transform(), 3);
  const ScenePrimitive& wall = scene.primitives()[0];
  const Texture& tex = scene.textures().at(0);
  double err_mip = 0.0, err_level0 = 0.0;
  int count = 0;
  for (int y = 200; y < 320; y += 7) {
    for (int x = 250; x < 420; x += 7) {
      const Eigen::Vector3d r = cam.unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector3d hit = 4.0 * r;
      const Eigen::Vector2d st = wall.textureCoords(hit, tex.width(), tex.height());
      const float lod = static_cast<float>(std::log2(4.0 / cam.focalLength() * tex.width() / 0.5));
      const Eigen::Vector3f mip = tex.sample(static_cast<float>(st.x()), static_cast<float>(st.y()), lod);
      const Eigen::Vector3f l0 = tex.sampleBilinear(static_cast<float>(st.x()), static_cast<float>(st.y()), 0);
      const cv::Vec3b got = f.color.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        err_mip = std::max(err_mip, static_cast<double>(std::abs(got[c] - mip[c] * wall.tint[c])));
        err_level0 += std::abs(got[c] - l0[c] * wall.tint[c]);
      }
      ++count;
    }
  }
  // 0.5 for rounding plus the renderer's approximate log2 (error < 0.01 in lod, a blend change of
  // < 1 % of the difference between adjacent levels).
  EXPECT_LT(err_mip, 1.5);
  EXPECT_GT(err_level0 / (3.0 * count), 3.0);  // level 0 would have been a visibly different image
}

TEST(SimRender, DepthNoiseFollowsStructureCoreModel) {
  const PinholeCamera cam = structureCore();
  RenderOptions opt = RenderOptions::ideal();
  opt.depth_noise = true;
  opt.quantize_depth = true;
  for (const double z : {1.0, 2.0, 4.0}) {
    const Scene scene = wallScene(Eigen::Vector3d(0, 0, z), Eigen::Vector3d(0, 0, -1));
    const RgbdRenderer renderer(scene, cam, DepthSensorParams{}, opt);
    const RenderedFrame f = renderer.render(Transform(), Transform(), 11 + static_cast<uint64_t>(z));
    double sum = 0.0, sum2 = 0.0, cov = 0.0;
    int n = 0, ncov = 0;
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        const float d = f.depth_m.at<float>(y, x);
        ASSERT_GT(d, 0.0f);
        const double e = d - f.depth_true_m.at<float>(y, x);
        sum += e, sum2 += e * e, ++n;
        if (x + 1 < 640) cov += e * (f.depth_m.at<float>(y, x + 1) - f.depth_true_m.at<float>(y, x + 1)), ++ncov;
      }
    }
    const double mean = sum / n;
    const double var = sum2 / n - mean * mean;
    // Expected: the model's σ plus the 1 mm quantization's uniform variance (1/12 mm²).
    const double sigma = 0.00155816 * z * z - 0.00362021 * z + 0.00452812;
    const double expected = std::sqrt(sigma * sigma + 1e-6 / 12.0);
    // Half the variance is correlated over 8 px cells (≈4800 cells): the standard deviation is
    // then estimated to about 1.5 %; 5 % leaves room without hiding a wrong model (the
    // coefficients at 1, 2, 4 m differ by factors of 1.4–4).
    EXPECT_NEAR(std::sqrt(var), expected, 0.05 * expected) << "z = " << z;
    EXPECT_LT(std::abs(mean), 0.1 * expected) << "z = " << z;
    // Neighbouring pixels share the correlated half: correlation ≈ 0.5 × (interpolated field's
    // correlation at 1 px, ≈0.98), reduced a little by the quantization noise.
    const double rho = cov / ncov / var;
    EXPECT_GT(rho, 0.35) << "z = " << z;
    EXPECT_LT(rho, 0.6) << "z = " << z;
  }
  // The near branch of the model.
  EXPECT_DOUBLE_EQ(depthSigma(RenderOptions{}, 0.5), 0.0007);
}

TEST(SimRender, NoDepthOutsideTheValidRange) {
  const PinholeCamera cam = structureCore();
  RenderOptions opt;  // every default effect on
  for (const double z : {0.2, 6.0}) {
    const Scene scene = wallScene(Eigen::Vector3d(0, 0, z), Eigen::Vector3d(0, 0, -1));
    const RenderedFrame f = RgbdRenderer(scene, cam, DepthSensorParams{}, opt).render(Transform(), Transform(), 5);
    EXPECT_EQ(cv::countNonZero(f.depth_m), 0) << "wall at " << z << " m";
    EXPECT_NEAR(f.depth_true_m.at<float>(240, 320), z, 1e-5);
  }
  // A floor seen obliquely from 1.3 m spans 0.3 m … far beyond 5 m in one image.
  Scene floor(noiseLibrary(), Eigen::Vector3d(0, -1, 0));
  floor.addQuad(Eigen::Vector3d(-30, 1.3, -1), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1), 60, 60, 0, 1, 1);
  const Transform T_w_c(Eigen::Quaterniond(Eigen::AngleAxisd(-0.15, Eigen::Vector3d::UnitX())),
                        Eigen::Vector3d::Zero());
  const RenderedFrame f = RgbdRenderer(floor, cam, DepthSensorParams{}, opt).render(T_w_c, T_w_c, 6);
  int valid = 0, beyond = 0;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const float d = f.depth_m.at<float>(y, x);
      if (d > 0.0f) {
        EXPECT_GE(d, 0.3f);
        EXPECT_LE(d, 5.0f);
        ++valid;
      }
      beyond += f.depth_true_m.at<float>(y, x) > 5.0f;
    }
  }
  EXPECT_GT(valid, 10000);
  EXPECT_GT(beyond, 10000);
}

TEST(SimRender, DepthInvalidAlongBoxEdges) {
  // A 0.6 m box 1.5 m ahead of a wall at 3 m: every pixel beside a jump of the true depth is
  // invalid, and every pixel 3 px or more away from one is valid (noise, dropouts off).
  Scene scene(noiseLibrary(), Eigen::Vector3d(0, -1, 0));
  scene.addQuad(Eigen::Vector3d(-10, -10, 3.0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), 20, 20, 0, 1, 1);
  const Transform T_w_box(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()) *
                                             Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ())),
                          Eigen::Vector3d(0.1, -0.3, 1.7));
  scene.addBox(T_w_box, Eigen::Vector3d(0.6, 0.6, 0.6), {0}, 0.5, Eigen::Vector3f::Ones(), "box", true);
  RenderOptions opt = RenderOptions::ideal();
  opt.depth_edge_threshold = 0.04;
  opt.depth_edge_band_px = 1;
  const RenderedFrame f =
      RgbdRenderer(scene, structureCore(), DepthSensorParams{}, opt).render(Transform(), Transform(), 2);
  cv::Mat jump = cv::Mat::zeros(480, 640, CV_8U);
  int jumps = 0;
  for (int y = 0; y + 1 < 480; ++y) {
    for (int x = 0; x + 1 < 640; ++x) {
      const float z = f.depth_true_m.at<float>(y, x);
      for (const float zn : {f.depth_true_m.at<float>(y, x + 1), f.depth_true_m.at<float>(y + 1, x)}) {
        if (std::abs(z - zn) > 0.04f * std::min(z, zn)) {
          jump.at<uint8_t>(y, x) = 1;
          ++jumps;
          EXPECT_EQ(f.depth_m.at<float>(y, x), 0.0f) << x << "," << y;
        }
      }
    }
  }
  EXPECT_GT(jumps, 500);  // the box's outline is a few hundred pixels long
  int checked = 0;
  for (int y = 3; y < 477; ++y) {
    for (int x = 3; x < 637; ++x) {
      if (cv::countNonZero(jump(cv::Rect(x - 3, y - 3, 7, 7))) > 0) continue;
      EXPECT_GT(f.depth_m.at<float>(y, x), 0.0f) << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 250000);
}

// A synthetic walk: 12 s along a 4 m line and back, 1.4 m up, the camera looking 30° to the
// left of the walking direction and 8.5° down.
std::vector<Transform> syntheticCameraPoses() {
  std::vector<Transform> poses;
  for (int k = 0; k < 360; ++k) {
    const double s = k / 359.0;
    const double x = 4.0 * (s < 0.5 ? 2 * s : 2 - 2 * s);
    const double heading = (s < 0.5 ? 0.0 : kPi) + 0.52 + 0.2 * std::sin(6.0 * s);
    const Eigen::Vector3d fwd(std::cos(heading), std::sin(heading), -0.15);
    const Eigen::Vector3d z_c = fwd.normalized();
    const Eigen::Vector3d x_c = z_c.cross(Eigen::Vector3d(0, 0, 1)).normalized();  // right
    const Eigen::Vector3d y_c = z_c.cross(x_c);                                    // down
    Eigen::Matrix3d R;
    R << x_c, y_c, z_c;
    poses.emplace_back(R, Eigen::Vector3d(x, 0.3 * std::sin(2 * kPi * s), 1.4));
  }
  return poses;
}

int bowlIndex(const Scene& scene) {
  for (size_t i = 0; i < scene.primitives().size(); ++i) {
    if (scene.primitives()[i].kind == ScenePrimitive::Kind::bowl) return static_cast<int>(i);
  }
  return -1;
}

TEST(SimRender, TargetProjectsWhereItsKnownPoseSays) {
  const std::vector<Transform> poses = syntheticCameraPoses();
  SceneOptions so;
  so.use_photographs = false;  // keep the test independent of the machine's texture folder
  const Scene scene = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), so, 4);
  const TargetObject& target = scene.target();
  EXPECT_EQ(target.name, "bowl");
  const int bowl = bowlIndex(scene);
  ASSERT_GE(bowl, 0);
  // The pose's frame: bottom of the bowl, z up; the centre half its height above.
  EXPECT_LT((target.T_w_o * Eigen::Vector3d(0, 0, 0.5 * target.height_m) - target.center_w).norm(), 1e-12);
  const PinholeCamera cam = structureCore();
  const RgbdRenderer renderer(scene, cam, DepthSensorParams{}, RenderOptions::ideal());
  int seen = 0;
  for (size_t k = 0; k < poses.size() / 5; k += 6) {
    const Eigen::Vector3d c_c = poses[k].inverse() * target.center_w;
    if (c_c.z() < 0.3) continue;
    const Eigen::Vector2d uv = cam.project(c_c);
    if (!cam.isInImage(uv, 20)) continue;
    const RenderedFrame f = renderer.render(poses[k], poses[k], 9);
    const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
    EXPECT_EQ(f.primitive.at<int>(y, x), bowl) << "pose " << k;
    // The ray through the centre meets the bowl's sphere, whose points lie within 1.6 sphere
    // radii of the centre (the centre is 0.6 radii below the sphere's centre).
    const double sphere_radius = scene.primitives()[static_cast<size_t>(bowl)].size_u_m;
    EXPECT_NEAR(f.depth_true_m.at<float>(y, x), c_c.z(), 1.6 * sphere_radius) << "pose " << k;
    // Three projected radii to the side, it is something else (the table, the floor...).
    const int side = static_cast<int>(std::lround(uv.x() + 3.0 * cam.fx() * target.radius_m / c_c.z()));
    if (side < 640) {
      EXPECT_NE(f.primitive.at<int>(y, side), bowl) << "pose " << k;
    }
    ++seen;
  }
  EXPECT_GT(seen, 0) << "the bowl is in view of none of the first poses";
}

TEST(SimRender, DeterministicForASeed) {
  const std::vector<Transform> poses = syntheticCameraPoses();
  SceneOptions so;
  so.use_photographs = false;
  const Scene a = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), so, 21);
  const Scene b = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), so, 21);
  ASSERT_EQ(a.primitives().size(), b.primitives().size());
  RenderOptions ro;
  ro.motion_blur_samples = 3;
  const PinholeCamera cam = structureCore();
  const RenderedFrame fa = RgbdRenderer(a, cam, DepthSensorParams{}, ro).render(poses[40], poses[39], 77);
  const RenderedFrame fb = RgbdRenderer(b, cam, DepthSensorParams{}, ro).render(poses[40], poses[39], 77);
  const RenderedFrame fc = RgbdRenderer(a, cam, DepthSensorParams{}, ro).render(poses[40], poses[39], 78);
  EXPECT_EQ(cv::norm(fa.color, fb.color, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.depth_m, fb.depth_m, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(fa.color, fc.color, cv::NORM_L1), 0.0);  // another frame seed, other noise
  EXPECT_GT(cv::norm(fa.depth_m, fc.depth_m, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(fa.depth_true_m, fc.depth_true_m, cv::NORM_INF), 0.0);
  // Another scene seed, another room.
  const Scene d = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), so, 22);
  EXPECT_FALSE(d.primitives().size() == a.primitives().size() && (d.roomSize() - a.roomSize()).norm() < 1e-9);
}

TEST(SimRender, MotionBlurSmoothsTheImageOfAMovingCamera) {
  const std::vector<Transform> poses = syntheticCameraPoses();
  SceneOptions so;
  so.use_photographs = false;
  const Scene scene = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), so, 3);
  RenderOptions ro = RenderOptions::ideal();
  const PinholeCamera cam = structureCore();
  // 0.1 rad of yaw between frames (3 rad/s at 30 Hz): ≈ 46 px of motion, 14 px blur at 0.3.
  const Transform T1 = poses[30];
  const Transform T0 =
      T1 * Transform(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())), Eigen::Vector3d::Zero());
  const RenderedFrame sharp = RgbdRenderer(scene, cam, DepthSensorParams{}, ro).render(T1, T0, 1);
  ro.motion_blur_samples = 6;
  const RenderedFrame blurred = RgbdRenderer(scene, cam, DepthSensorParams{}, ro).render(T1, T0, 1);
  const auto gradient = [](const cv::Mat& bgr) {
    double sum = 0;
    for (int y = 0; y < bgr.rows; ++y) {
      for (int x = 0; x + 1 < bgr.cols; ++x)
        sum += cv::norm(bgr.at<cv::Vec3b>(y, x + 1), bgr.at<cv::Vec3b>(y, x), cv::NORM_L1);
    }
    return sum;
  };
  // Horizontal motion: horizontal gradients must lose much of their energy.
  EXPECT_LT(gradient(blurred.color), 0.8 * gradient(sharp.color));
  // Depth comes from the current pose and is unaffected.
  EXPECT_EQ(cv::norm(sharp.depth_true_m, blurred.depth_true_m, cv::NORM_INF), 0.0);
}

TEST(SimRender, TexturesFallBackToProceduralAndSaySo) {
  const auto lib = TextureLibrary::load("/nonexistent/rgbdvio/textures", {"brick", "gravel"});
  ASSERT_EQ(lib->size(), 2);
  EXPECT_EQ(lib->photographCount(), 0);
  EXPECT_NE(lib->description().find("procedural fallback: brick"), std::string::npos) << lib->description();
  EXPECT_EQ(lib->at(0).width(), 256);
  EXPECT_EQ(lib->at(0).levels(), 9);  // 256 … 1
  // The procedural patterns are corner-rich: plenty of local contrast at level 0.
  cv::Mat grey;
  cv::Mat level0 = lib->at(0).level(0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(level0, mean, stddev);
  EXPECT_GT(stddev[0], 15.0);
  const std::string dir = TextureLibrary::resolveDirectory("");
  if (std::filesystem::exists(dir + "/brick.png")) {
    const auto real = TextureLibrary::load("", {"brick"});
    EXPECT_EQ(real->photographCount(), 1) << real->description();
  }
}

TEST(SimRender, MirroredTexturesHaveNoSeamAtTheTileBorder) {
  // An 8×8 horizontal ramp 0, 30, …, 210. At s = 8 (the border between two tiles) plain repeat
  // blends the last column with the first (a false edge); mirrored repeat continues smoothly.
  cv::Mat ramp(8, 8, CV_8UC3);
  for (int x = 0; x < 8; ++x) ramp.col(x).setTo(cv::Scalar::all(30 * x));
  Texture t = Texture::fromImage(ramp, "ramp", "test", 8);
  EXPECT_NEAR(t.sampleBilinear(8.0f, 4.0f, 0)[0], 105.0f, 1e-3);  // (210 + 0) / 2
  t.setMirrored(true);
  EXPECT_NEAR(t.sampleBilinear(8.0f, 4.0f, 0)[0], 210.0f, 1e-3);
  EXPECT_NEAR(t.sampleBilinear(9.0f, 4.0f, 0)[0], 195.0f, 1e-3);  // halfway back down: (210 + 180) / 2
  EXPECT_NEAR(t.sampleBilinear(-0.5f, 4.0f, 0)[0], 0.0f, 1e-3);   // mirrored at 0 as well
}

TEST(SimRender, OptionsAreValidated) {
  RenderOptions ro;
  ro.vignetting = 1.5;
  EXPECT_THROW(ro.validate(), ConfigError);
  ro = RenderOptions{};
  ro.depth_noise_cell_px = 0;
  EXPECT_THROW(ro.validate(), ConfigError);
  SceneOptions so;
  so.blank_walls = 5;
  EXPECT_THROW(so.validate(), ConfigError);
  so = SceneOptions{};
  so.wall_margin_long_m = -1;
  EXPECT_THROW(so.validate(), ConfigError);
  EXPECT_THROW(Scene::buildIndoorRoom(std::vector<Eigen::Vector3d>{}, Eigen::Vector3d(0, 0, -1), SceneOptions{}, 1),
               InputError);
}

TEST(SimRender, BlankWallsOptionMakesFeaturePoorWalls) {
  const std::vector<Transform> poses = syntheticCameraPoses();
  SceneOptions so;
  so.use_photographs = false;
  so.blank_walls = 2;
  const Scene scene = Scene::buildIndoorRoom(poses, Eigen::Vector3d(0, 0, -1), so, 8);
  int blank = 0, textured = 0;
  for (const ScenePrimitive& p : scene.primitives()) {
    blank += p.label == "wall_blank";
    textured += p.label == "wall";
  }
  EXPECT_EQ(blank, 2);
  EXPECT_EQ(textured, 2);
}

TEST(SimRender, RealTrajectoryRoomHasWallsBeyondTheDepthRange) {
  RGBDVIO_REQUIRE_SHARED("data/vcu-rvi/groundtruth/lab_simple1.tum");
  RGBDVIO_REQUIRE_SHARED("data/vcu-rvi/structure_core.yaml");
  const Trajectory gt = readTumTrajectory(test::sharedPath("data/vcu-rvi/groundtruth/lab_simple1.tum"));
  const SensorCalibration calib = loadVinsConfig(test::sharedPath("data/vcu-rvi/structure_core.yaml"));
  std::vector<Transform> T_w_c;
  for (const StampedPose& p : gt) T_w_c.push_back(p.T_w_b * calib.T_b_c);
  // Gravity in the ground-truth frame as the peers' alignments give it.
  const Eigen::Vector3d g = Eigen::Vector3d(-0.98, -0.05, -0.19).normalized();
  SceneOptions so;
  so.use_photographs = false;
  const Scene scene = Scene::buildIndoorRoom(T_w_c, g, so, 1);
  const RgbdRenderer renderer(scene, calib.camera, calib.depth, RenderOptions::ideal());
  // Every 2 s over the whole sequence (about 30 s): how many views have a sizeable part of a
  // wall beyond 5 m, and how many have plenty of valid depth as well.
  int views = 0, views_far = 0, views_near = 0;
  for (size_t k = 0; k < T_w_c.size(); k += 240) {
    const RenderedFrame f = renderer.render(T_w_c[k], T_w_c[k], k);
    int far_wall = 0;
    for (int y = 0; y < f.depth_true_m.rows; ++y) {
      for (int x = 0; x < f.depth_true_m.cols; ++x) {
        const int id = f.primitive.at<int>(y, x);
        if (id >= 0 && f.depth_true_m.at<float>(y, x) > 5.0f &&
            scene.primitives()[static_cast<size_t>(id)].label.rfind("wall", 0) == 0) {
          ++far_wall;
        }
      }
    }
    ++views;
    views_far += far_wall > 0.05 * f.depth_true_m.total();
    views_near += cv::countNonZero(f.depth_m > 0.0f) > 0.3 * f.depth_m.total();
  }
  EXPECT_GT(views_far, 0) << "no view of a wall beyond 5 m in " << views << " views";
  EXPECT_GT(views_near, views / 2) << "most views must still have depth";
  // The bowl is in view (and visible, not hidden) in one of the first fifth of the poses.
  const int bowl = bowlIndex(scene);
  bool bowl_seen = false;
  for (size_t k = 0; k < T_w_c.size() / 5 && !bowl_seen; ++k) {
    const Eigen::Vector3d c_c = T_w_c[k].inverse() * scene.target().center_w;
    if (c_c.z() < 0.3 || !calib.camera.isInImage(calib.camera.project(c_c), 30)) continue;
    const RenderedFrame f = renderer.render(T_w_c[k], T_w_c[k], k);
    bowl_seen = cv::countNonZero(f.primitive == bowl) > 200;
  }
  EXPECT_TRUE(bowl_seen);
  // The room encloses the whole trajectory.
  const Transform T_r_w = scene.T_w_room().inverse();
  for (const Transform& T : T_w_c) {
    const Eigen::Vector3d q = T_r_w * T.translation();
    ASSERT_TRUE(q.x() > 0 && q.y() > 0 && q.z() > 0 && q.x() < scene.roomSize().x() && q.y() < scene.roomSize().y() &&
                q.z() < scene.roomSize().z());
  }
}

}  // namespace
}  // namespace rgbdvio::sim
