// Renders a few RGB-D frames of the simulator's indoor scene along a trajectory and writes them
// as PNGs (colour, and depth colour-mapped), e.g. for docs/images/:
//   rgbdvio_render_preview --trajectory $VCU_RVI/groundtruth/lab_simple1.tum
//       --calib $VCU_RVI/structure_core.yaml --gravity -0.98,-0.05,-0.19
//       --frames 0,600,1500 --out docs/images
// ($VCU_RVI: the VCU-RVI benchmark's ground truth and calibration; docs/simulator.md.)
#include <rgbdvio/error.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/sim/renderer.h>
#include <rgbdvio/sim/scene.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

void usage() {
  std::cout << "usage: rgbdvio_render_preview [--trajectory GT.tum] [--calib VINS.yaml] [--gravity X,Y,Z]\n"
               "                              [--frames I,J,...] [--seed N] [--blank-walls N] [--motion-blur N]\n"
               "                              [--textures DIR] [--out DIR] [--prefix NAME]\n"
               "Renders the poses with the given indices (of the trajectory rows, body poses; camera =\n"
               "body * T_b_c of --calib) and writes <prefix>_color_<i>.png and <prefix>_depth_<i>.png\n"
               "(depth colour-mapped 0..5 m, black = invalid). Without --trajectory: a circle of radius\n"
               "1.5 m looking outward; without --calib: the Structure Core intrinsics and T_b_c = identity.\n";
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string trajectory_path, calib_path, out_dir = ".", prefix = "sim", texture_dir;
  Eigen::Vector3d gravity(0, 0, -1);
  std::vector<double> frames = {0};
  uint64_t seed = 1;
  int blank_walls = 0, motion_blur = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "missing value after " << a << "\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else if (a == "--trajectory") {
      trajectory_path = next();
    } else if (a == "--calib") {
      calib_path = next();
    } else if (a == "--gravity") {
      const auto g = parseList(next());
      if (g.size() != 3) {
        std::cerr << "--gravity expects X,Y,Z\n";
        return 2;
      }
      gravity = Eigen::Vector3d(g[0], g[1], g[2]);
    } else if (a == "--frames") {
      frames = parseList(next());
    } else if (a == "--seed") {
      seed = std::stoull(next());
    } else if (a == "--blank-walls") {
      blank_walls = std::stoi(next());
    } else if (a == "--motion-blur") {
      motion_blur = std::stoi(next());
    } else if (a == "--textures") {
      texture_dir = next();
    } else if (a == "--out") {
      out_dir = next();
    } else if (a == "--prefix") {
      prefix = next();
    } else {
      std::cerr << "unknown argument " << a << "\n";
      usage();
      return 2;
    }
  }
  try {
    using namespace rgbdvio;
    PinholeCamera camera(640, 480, 459.357, 459.764, 332.695, 258.998);
    Transform T_b_c;
    DepthSensorParams depth;
    if (!calib_path.empty()) {
      const SensorCalibration calib = loadVinsConfig(calib_path);
      camera = calib.camera;
      T_b_c = calib.T_b_c;
      depth = calib.depth;
    }
    std::vector<Transform> T_w_b;
    if (!trajectory_path.empty()) {
      for (const StampedPose& p : readTumTrajectory(trajectory_path)) T_w_b.push_back(p.T_w_b);
    } else {
      // Camera axes: z_c outward (radial), x_c along the tangent, y_c down (−z_w).
      for (int k = 0; k < 900; ++k) {
        const double a = 2.0 * 3.14159265358979 * k / 900.0;
        const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0.0);
        const Eigen::Vector3d down(0, 0, -1);
        Eigen::Matrix3d R;
        R << down.cross(radial), down, radial;
        T_w_b.emplace_back(R, 1.5 * radial);
      }
      gravity = Eigen::Vector3d(0, 0, -1);
    }
    std::vector<Transform> T_w_c;
    for (const Transform& T : T_w_b) T_w_c.push_back(T * T_b_c);
    sim::SceneOptions scene_options;
    scene_options.texture_dir = texture_dir;
    scene_options.blank_walls = blank_walls;
    const sim::Scene scene = sim::Scene::buildIndoorRoom(T_w_c, gravity.normalized(), scene_options, seed);
    std::cout << scene.summary() << "\n";
    sim::RenderOptions render_options;
    render_options.motion_blur_samples = motion_blur;
    const sim::RgbdRenderer renderer(scene, camera, depth, render_options);
    std::filesystem::create_directories(out_dir);
    for (double f : frames) {
      const int k = static_cast<int>(f);
      if (k < 0 || k >= static_cast<int>(T_w_c.size())) {
        std::cerr << "frame " << k << " is outside the trajectory (" << T_w_c.size() << " poses)\n";
        return 2;
      }
      const Transform& prev = T_w_c[static_cast<size_t>(std::max(0, k - 4))];  // 120 Hz rows: 4 ≈ 1/30 s
      const sim::RenderedFrame frame = renderer.render(T_w_c[static_cast<size_t>(k)], prev, seed * 1000003ULL + k);
      cv::Mat depth8;
      frame.depth_m.convertTo(depth8, CV_8U, 255.0 / depth.max_depth_m);
      cv::Mat depth_color;
      cv::applyColorMap(depth8, depth_color, cv::COLORMAP_TURBO);
      depth_color.setTo(cv::Scalar(0, 0, 0), frame.depth_m == 0.0f);
      int valid = cv::countNonZero(frame.depth_m > 0.0f);
      int beyond = cv::countNonZero(frame.depth_true_m > static_cast<float>(depth.max_depth_m));
      const std::string base = out_dir + "/" + prefix + "_";
      cv::imwrite(base + "color_" + std::to_string(k) + ".png", frame.color);
      cv::imwrite(base + "depth_" + std::to_string(k) + ".png", depth_color);
      std::cout << "frame " << k << ": valid depth " << 100.0 * valid / frame.depth_m.total() << " %, beyond "
                << depth.max_depth_m << " m " << 100.0 * beyond / frame.depth_m.total() << " %, exposure gain "
                << frame.exposure_gain << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "rgbdvio_render_preview: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
