#include <rgbdvio/sim/builtin_trajectories.h>

#include <rgbdvio/error.h>

#include <Eigen/Geometry>

#include <cmath>
#include <functional>

namespace rgbdvio::sim {
namespace {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kTwoPi = 2.0 * M_PI;

// View frame V: x forward, y left, z up. The upright Structure Core body: x up, y left, z back.
Matrix3d rotationViewToBody() {
  Matrix3d R_v_b;
  R_v_b << 0.0, 0.0, -1.0,  //
      0.0, 1.0, 0.0,        //
      1.0, 0.0, 0.0;
  return R_v_b;
}

Transform bodyPose(const Vector3d& p_w, double yaw, double pitch, double roll) {
  const Matrix3d R_w_v =
      (AngleAxisd(yaw, Vector3d::UnitZ()) * AngleAxisd(pitch, Vector3d::UnitY()) * AngleAxisd(roll, Vector3d::UnitX()))
          .toRotationMatrix();
  return Transform(Matrix3d(R_w_v * rotationViewToBody()), p_w);
}

// Walking speed factor rising smoothly (smoothstep) from 0 to 1 over ramp_s after τ = 0, and the
// progress ξ(τ) = ∫σ, so that a path parameter ω ξ starts from rest without a jerk step.
double speedFactor(double tau, double ramp_s) {
  if (tau <= 0.0) return 0.0;
  if (tau >= ramp_s) return 1.0;
  const double x = tau / ramp_s;
  return x * x * (3.0 - 2.0 * x);
}

double progress(double tau, double ramp_s) {
  if (tau <= 0.0) return 0.0;
  if (tau >= ramp_s) return 0.5 * ramp_s + (tau - ramp_s);
  const double x = tau / ramp_s;
  return ramp_s * (x * x * x - 0.5 * x * x * x * x);
}

// Small hand tremor (a few mrad at 2–4 Hz), present even when standing still.
void addTremor(double t, double* yaw, double* pitch, double* roll) {
  *yaw += 0.006 * std::sin(kTwoPi * 3.1 * t);
  *pitch += 0.005 * std::sin(kTwoPi * 2.3 * t + 0.5);
  *roll += 0.004 * std::sin(kTwoPi * 2.7 * t + 1.3);
}

Transform handheldLoop(double t, double delay_s) {
  const double a = 4.0;  // semi-axes of the loop (m)
  const double b = 3.0;
  const double lap_s = 27.6;  // 22.1 m per lap → 0.68–0.91 m/s
  const double ramp_s = 2.0;
  const double tau = t - delay_s;
  const double sigma = speedFactor(tau, ramp_s);
  const double phi = kTwoPi / lap_s * progress(tau, ramp_s);
  const double heading = std::atan2(b * std::cos(phi), -a * std::sin(phi));
  const Vector3d left(-std::sin(heading), std::cos(heading), 0.0);
  const double step_hz = 1.8;
  Vector3d p(a * std::cos(phi), b * std::sin(phi), 1.4);
  p.z() += sigma * 0.015 * std::sin(kTwoPi * step_hz * tau);
  p += sigma * 0.01 * std::sin(kTwoPi * 0.5 * step_hz * tau) * left;
  double yaw = heading + sigma * (0.35 * std::sin(kTwoPi * 0.11 * tau) + 0.2 * std::sin(kTwoPi * 0.37 * tau + 1.1));
  double pitch = 0.1 + 0.08 * std::sin(kTwoPi * 0.07 * t) + sigma * 0.02 * std::sin(kTwoPi * step_hz * tau + 1.0);
  double roll = 0.04 * std::sin(kTwoPi * 0.13 * t + 0.7);
  addTremor(t, &yaw, &pitch, &roll);
  return bodyPose(p, yaw, pitch, roll);
}

Transform figureEight(double t) {
  const double ramp_s = 2.0;
  const double omega = 0.19;  // rad/s of the path parameter → 0.76–1.0 m/s
  const double sigma = speedFactor(t, ramp_s);
  const double phi = omega * progress(t, ramp_s);
  const double dx = 3.5 * std::cos(phi);
  const double dy = 4.0 * std::cos(2.0 * phi);
  const double heading = std::atan2(dy, dx);
  Vector3d p(3.5 * std::sin(phi), 2.0 * std::sin(2.0 * phi), 1.3 + 0.1 * std::sin(kTwoPi * 0.2 * t));
  p.z() += sigma * 0.012 * std::sin(kTwoPi * 1.9 * t);
  double yaw = heading + sigma * 0.3 * std::sin(kTwoPi * 0.5 * t);
  double pitch = 0.08 + sigma * 0.15 * std::sin(kTwoPi * 0.6 * t + 0.4);
  double roll = sigma * 0.1 * std::sin(kTwoPi * 0.8 * t);
  addTremor(t, &yaw, &pitch, &roll);
  return bodyPose(p, yaw, pitch, roll);
}

// Stepping sideways along a wall and back, facing it: the same views recur every half period,
// from nearly the same poses (what map reuse is tested on).
Transform backAndForth(double t) {
  const double ramp_s = 2.0;
  const double period_s = 10.0;  // there and back; 3 m each way, up to 0.94 m/s
  const double amplitude = 1.5;
  const double sigma = speedFactor(t, ramp_s);
  const double phi = kTwoPi / period_s * progress(t, ramp_s);
  Vector3d p(amplitude * (1.0 - std::cos(phi)), 0.0, 1.4);
  p.z() += sigma * 0.012 * std::sin(kTwoPi * 1.8 * t);
  double yaw = 0.5 * M_PI + sigma * 0.15 * std::sin(kTwoPi * 0.13 * t);
  double pitch = 0.1 + 0.05 * std::sin(kTwoPi * 0.09 * t);
  double roll = 0.04 * std::sin(kTwoPi * 0.17 * t + 0.3);
  addTremor(t, &yaw, &pitch, &roll);
  return bodyPose(p, yaw, pitch, roll);
}

std::function<Transform(double)> poseFunction(const std::string& name) {
  if (name == "handheld_loop") return [](double t) { return handheldLoop(t, 0.0); };
  if (name == "figure_eight") return figureEight;
  if (name == "static_start") return [](double t) { return handheldLoop(t, 4.0); };
  if (name == "back_and_forth") return backAndForth;
  std::string known;
  for (const auto& n : builtinTrajectoryNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in trajectory '" + name + "' (known: " + known + ")");
}

}  // namespace

std::vector<std::string> builtinTrajectoryNames() {
  return {"handheld_loop", "figure_eight", "static_start", "back_and_forth"};
}

std::string builtinTrajectoryDescription(const std::string& name) {
  if (name == "handheld_loop") return "walking an 8 m x 6 m elliptical loop (22 m/lap, 0.7-0.9 m/s), look-around";
  if (name == "figure_eight") return "a 7 m x 4 m figure eight at up to 1 m/s with strong hand rotation";
  if (name == "static_start") return "4 s held still, then handheld_loop";
  if (name == "back_and_forth") return "stepping 3 m sideways along a wall and back every 10 s, facing it";
  poseFunction(name);  // throws with the list of names
  return {};
}

double builtinDefaultDuration(const std::string& name) {
  poseFunction(name);
  return name == "figure_eight" ? 40.0 : 60.0;
}

Se3Spline makeBuiltinTrajectory(const std::string& name, double duration_s, double knot_interval_s) {
  const auto f = poseFunction(name);
  if (!std::isfinite(duration_s)) throw InputError("makeBuiltinTrajectory: duration must be finite");
  if (!(knot_interval_s > 0.0)) throw InputError("makeBuiltinTrajectory: knot interval must be positive");
  const double duration = duration_s > 0.0 ? duration_s : builtinDefaultDuration(name);
  const auto segments = std::max<size_t>(1, static_cast<size_t>(std::ceil(duration / knot_interval_s - 1e-9)));
  // Control point k at (k − 1)Δt: the spline is a C² approximation of the closed-form motion,
  // and it (not the closed form) is the ground truth of the simulation.
  std::vector<Eigen::Quaterniond> rotations;
  std::vector<Vector3d> positions;
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  for (size_t k = 0; k < segments + 3; ++k) {
    const Transform T = f((static_cast<double>(k) - 1.0) * knot_interval_s);
    Eigen::Quaterniond q = T.rotation();
    if (k > 0 && q.dot(previous) < 0.0) q.coeffs() *= -1.0;
    previous = q;
    rotations.push_back(q);
    positions.push_back(T.translation());
  }
  return Se3Spline(0.0, knot_interval_s, std::move(rotations), std::move(positions));
}

}  // namespace rgbdvio::sim
