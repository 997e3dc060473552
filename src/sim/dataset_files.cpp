#include "dataset_files.h"

#include <rgbdvio/error.h>
#include <rgbdvio/geometry/so3.h>
#include <rgbdvio/imu/nav_state.h>

namespace rgbdvio::sim::detail {

namespace fs = std::filesystem;

void makeDir(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec || !fs::is_directory(p)) throw DataError(p.string() + ": cannot create the folder (" + ec.message() + ")");
}

std::ofstream openOut(const fs::path& p) {
  std::ofstream out(p);
  if (!out) throw DataError(p.string() + ": cannot open for writing");
  out.precision(9);
  return out;
}

Trajectory writeStateGroundTruth(const fs::path& csv_path, const Se3Spline& spline, const SynthesizedImu& imu) {
  std::ofstream gt = openOut(csv_path);
  gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
        "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
        "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  Trajectory poses;
  poses.reserve(imu.measured.size());
  for (size_t k = 0; k < imu.measured.size(); ++k) {
    const int64_t t_ns = imu.measured[k].t_ns;
    const SplineState s = spline.evaluate(nsToSeconds(t_ns));
    NavState x;
    x.t_ns = t_ns;
    x.p_w_b = s.T_w_b.translation();
    x.q_w_b = canonicalQuaternion(s.T_w_b.rotation());
    x.v_w_b = s.v_w;
    x.gyro_bias = imu.gyro_bias[k];
    x.accel_bias = imu.accel_bias[k];
    writeEurocStateRow(gt, x);
    gt << '\n';
    StampedPose sp;
    sp.t_ns = t_ns;
    sp.T_w_b = x.T_w_b();
    sp.v_w_b = s.v_w;
    poses.push_back(sp);
  }
  if (!gt) throw DataError(csv_path.string() + ": write failed");
  return poses;
}

}  // namespace rgbdvio::sim::detail
