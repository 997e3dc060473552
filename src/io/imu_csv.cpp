#include <rgbdvio/io/imu_csv.h>

#include <rgbdvio/error.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace rgbdvio {

std::vector<ImuSample> readEurocImuCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in.good()) throw DataError(path + ": cannot open the IMU csv file");
  std::vector<ImuSample> out;
  std::string line;
  for (size_t n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string at = path + ":" + std::to_string(n);
    const char* p = line.c_str();
    char* end = nullptr;
    ImuSample s;
    s.t_ns = std::strtoll(p, &end, 10);
    if (end == p) throw DataError(at + ": the row does not start with an integer nanosecond timestamp");
    double v[6];
    for (double& x : v) {
      p = end;
      while (*p == ' ' || *p == '\t') ++p;
      if (*p != ',') throw DataError(at + ": expected 7 comma-separated fields 't_ns, wx, wy, wz, ax, ay, az'");
      ++p;
      x = std::strtod(p, &end);
      if (end == p || !std::isfinite(x)) throw DataError(at + ": a field is not a finite number");
    }
    s.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
    s.accel = Eigen::Vector3d(v[3], v[4], v[5]);
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      throw DataError(at + ": timestamp " + std::to_string(s.t_ns) + " is not after the previous one (" +
                      std::to_string(out.back().t_ns) + ")");
    }
    out.push_back(s);
  }
  return out;
}

void writeEurocImuCsv(const std::string& path, const std::vector<ImuSample>& samples) {
  std::ofstream out(path);
  if (!out.good()) throw DataError(path + ": cannot open for writing");
  out << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
         "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  char buf[256];
  for (const ImuSample& s : samples) {
    std::snprintf(buf, sizeof(buf), "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(s.t_ns),
                  s.gyro.x(), s.gyro.y(), s.gyro.z(), s.accel.x(), s.accel.y(), s.accel.z());
    out << buf;
  }
  if (!out.good()) throw DataError(path + ": write failed");
}

}  // namespace rgbdvio
