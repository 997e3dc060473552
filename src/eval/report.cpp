// Text, JSON and PNG output of a trajectory evaluation, and the figure of a comparison of
// several estimates (eval/comparison.h), which shares the drawing. Figures use OpenCV only.
#include <rgbdvio/eval/report.h>

#include <rgbdvio/error.h>
#include <rgbdvio/eval/comparison.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <sstream>

namespace rgbdvio {
namespace {

std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, args);
  va_end(args);
  return buf;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += format("\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// Shortest round-trip text of a double (JSON has no NaN/inf: those become null).
std::string jsonNumber(double v) {
  return std::isfinite(v) ? format("%.10g", v) : std::string("null");
}

std::string jsonVector(const Eigen::Vector3d& v) {
  return "[" + jsonNumber(v.x()) + ", " + jsonNumber(v.y()) + ", " + jsonNumber(v.z()) + "]";
}

std::string alignmentName(const EvaluationOptions& o) {
  return o.sim3 ? "sim3" : "se3";
}

void appendRpeJson(std::ostringstream& os, const char* key, bool has, const RpeResult& r) {
  os << "  " << jsonString(key) << ": ";
  if (!has) {
    os << "null";
    return;
  }
  os << "{\"delta\": " << jsonNumber(r.delta) << ", \"unit\": " << jsonString(r.unit == RpeUnit::meters ? "m" : "s")
     << ", \"pairs\": " << r.first.size() << ", \"trans_rmse_m\": " << jsonNumber(r.translation_m.rmse)
     << ", \"trans_mean_m\": " << jsonNumber(r.translation_m.mean)
     << ", \"trans_median_m\": " << jsonNumber(r.translation_m.median)
     << ", \"trans_max_m\": " << jsonNumber(r.translation_m.max)
     << ", \"rot_rmse_deg\": " << jsonNumber(r.rotation_deg.rmse)
     << ", \"rot_mean_deg\": " << jsonNumber(r.rotation_deg.mean)
     << ", \"rot_median_deg\": " << jsonNumber(r.rotation_deg.median)
     << ", \"rot_max_deg\": " << jsonNumber(r.rotation_deg.max) << "}";
}

std::string rpeText(const char* label, bool has, const RpeResult& r, double requested) {
  if (requested <= 0.0) return format("%-22s disabled\n", label);
  if (!has) return format("%-22s no segment reaches %g %s\n", label, requested, r.unit == RpeUnit::meters ? "m" : "s");
  return format(
      "%-22s %zu pairs  trans rmse %.4f  mean %.4f  median %.4f m   rot rmse %.3f  mean %.3f  median %.3f deg\n", label,
      r.first.size(), r.translation_m.rmse, r.translation_m.mean, r.translation_m.median, r.rotation_deg.rmse,
      r.rotation_deg.mean, r.rotation_deg.median);
}

// ---- drawing ------------------------------------------------------------------------------

/// 1, 2 or 5 × 10^k, the smallest not below x.
double niceStep(double x) {
  if (!(x > 0.0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= x * (1.0 - 1e-9)) return m * p;
  }
  return 10.0 * p;
}

/// 1, 2 or 5 × 10^k, the largest not above x.
double niceFloor(double x) {
  if (!(x > 0.0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * p <= x * (1.0 + 1e-9)) return m * p;
  }
  return p;
}

std::string tickLabel(double v, double step) {
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return format("%.*f", decimals, std::abs(v) < 0.5 * step * 1e-6 ? 0.0 : v);
}

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(228, 228, 228);
const cv::Scalar kAxisText(70, 70, 70);
const cv::Scalar kGtColor(40, 40, 40);
const cv::Scalar kEstColor(30, 70, 225);  // red-orange (BGR)
const cv::Scalar kErrColor(175, 95, 10);  // blue (BGR)
const cv::Scalar kRmseColor(30, 70, 225);
const cv::Scalar kMarkerColor(40, 160, 40);  // green (BGR)
// Estimates of a comparison, in order (matplotlib's tab10 without its green, which the
// start/end markers use; BGR).
const cv::Scalar kSeriesColors[] = {{180, 119, 31},  {14, 127, 255}, {40, 39, 214},  {189, 103, 148}, {75, 86, 140},
                                    {194, 119, 227}, {34, 189, 188}, {207, 190, 23}, {127, 127, 127}};
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

void putText(cv::Mat& img, const std::string& text, cv::Point org, double scale, const cv::Scalar& color,
             int thick = 1) {
  cv::putText(img, text, org, kFont, scale, color, thick, cv::LINE_AA);
}

/// Text with its right edge at x (or centred at x when centre is set).
void putTextAligned(cv::Mat& img, const std::string& text, cv::Point org, double scale, const cv::Scalar& color,
                    bool centre) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  org.x -= centre ? size.width / 2 : size.width;
  putText(img, text, org, scale, color);
}

void dashedLine(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& color, int thick) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const int dashes = std::max(1, static_cast<int>(len / 12.0));
  for (int k = 0; k < dashes; k += 2) {
    const double s0 = static_cast<double>(k) / dashes;
    const double s1 = std::min(1.0, static_cast<double>(k + 1) / dashes);
    cv::line(img, a + (b - a) * s0, a + (b - a) * s1, color, thick, cv::LINE_AA);
  }
}

/// One path of the top view and its error over time, with the colours to draw them in.
struct PlotSeries {
  const std::vector<Eigen::Vector3d>* points = nullptr;  ///< aligned positions
  const std::vector<int64_t>* t_ns = nullptr;            ///< stamp of each error
  const std::vector<double>* errors_m = nullptr;
  double rmse_m = 0.0;
  cv::Scalar path_color;
  cv::Scalar error_color;
};

/// The series of one evaluated estimate, drawn in its path and error colours.
PlotSeries plotSeries(const AteResult& a, const cv::Scalar& path_color, const cv::Scalar& error_color) {
  PlotSeries s;
  s.points = &a.p_est_aligned;
  s.t_ns = &a.t_ns;
  s.errors_m = &a.errors_m;
  s.rmse_m = a.position_m.rmse;
  s.path_color = path_color;
  s.error_color = error_color;
  return s;
}

/// A legend row: a line sample in a colour, the start/end markers, or text alone (greyed).
struct LegendRow {
  enum class Sample { line, markers, none };
  Sample sample = Sample::line;
  cv::Scalar color;
  std::string text;
};

/// Top view of the ground truth p_gt and of every series in the plane of axes ax, ay: equal
/// scale on both axes, metre grid, start/end markers of the ground truth, legend, scale bar.
void drawTopView(cv::Mat& img, const cv::Rect& panel, const std::vector<Eigen::Vector3d>& p_gt,
                 const std::vector<PlotSeries>& series, int ax, int ay, const std::vector<LegendRow>& legend_rows) {
  double x_min = 1e300, x_max = -1e300, y_min = 1e300, y_max = -1e300;
  auto extend = [&](const std::vector<Eigen::Vector3d>& list) {
    for (const Eigen::Vector3d& p : list) {
      x_min = std::min(x_min, p[ax]);
      x_max = std::max(x_max, p[ax]);
      y_min = std::min(y_min, p[ay]);
      y_max = std::max(y_max, p[ay]);
    }
  };
  extend(p_gt);
  for (const PlotSeries& s : series) extend(*s.points);
  const double span = std::max({x_max - x_min, y_max - y_min, 1e-3});
  // Equal scale on both axes, 6 % margin inside the panel.
  const double px_per_m = 0.88 * std::min(panel.width / std::max(x_max - x_min, 1e-3 * span),
                                          panel.height / std::max(y_max - y_min, 1e-3 * span));
  const double cx = 0.5 * (x_min + x_max);
  const double cy = 0.5 * (y_min + y_max);
  const cv::Point2d centre(panel.x + 0.5 * panel.width, panel.y + 0.5 * panel.height);
  auto toPixel = [&](const Eigen::Vector3d& p) {
    return cv::Point(cvRound(centre.x + (p[ax] - cx) * px_per_m), cvRound(centre.y - (p[ay] - cy) * px_per_m));
  };
  const double vis_x0 = cx - 0.5 * panel.width / px_per_m, vis_x1 = cx + 0.5 * panel.width / px_per_m;
  const double vis_y0 = cy - 0.5 * panel.height / px_per_m, vis_y1 = cy + 0.5 * panel.height / px_per_m;

  // Grid with metre labels along the left and bottom edges.
  const double step = niceStep(std::max(vis_x1 - vis_x0, vis_y1 - vis_y0) / 8.0);
  for (double gx = std::ceil(vis_x0 / step) * step; gx <= vis_x1; gx += step) {
    const int u = cvRound(centre.x + (gx - cx) * px_per_m);
    cv::line(img, {u, panel.y}, {u, panel.y + panel.height}, kGrid, 1);
    putTextAligned(img, tickLabel(gx, step), {u, panel.y + panel.height + 18}, 0.45, kAxisText, true);
  }
  for (double gy = std::ceil(vis_y0 / step) * step; gy <= vis_y1; gy += step) {
    const int v = cvRound(centre.y - (gy - cy) * px_per_m);
    cv::line(img, {panel.x, v}, {panel.x + panel.width, v}, kGrid, 1);
    putTextAligned(img, tickLabel(gy, step), {panel.x - 6, v + 5}, 0.45, kAxisText, false);
  }
  cv::rectangle(img, panel, kAxisText, 1);
  const char* names = "xyz";
  putTextAligned(img, format("%c [m]", names[ax]), {panel.x + panel.width / 2, panel.y + panel.height + 40}, 0.55,
                 kBlack, true);
  putText(img, format("%c [m]", names[ay]), {panel.x - 60, panel.y - 8}, 0.55, kBlack);

  auto drawPath = [&](const std::vector<Eigen::Vector3d>& pts, const cv::Scalar& color, int thick) {
    for (std::size_t i = 1; i < pts.size(); ++i)
      cv::line(img, toPixel(pts[i - 1]), toPixel(pts[i]), color, thick, cv::LINE_AA);
  };
  drawPath(p_gt, kGtColor, 2);
  for (const PlotSeries& s : series) drawPath(*s.points, s.path_color, 2);
  // Start (circle) and end (square) of the ground truth.
  cv::circle(img, toPixel(p_gt.front()), 7, kMarkerColor, 2, cv::LINE_AA);
  const cv::Point end = toPixel(p_gt.back());
  cv::rectangle(img, end - cv::Point(6, 6), end + cv::Point(6, 6), kMarkerColor, 2, cv::LINE_AA);

  // Legend, top-left inside the panel; wider than the default only for long labels.
  int text_width = 0;
  for (const LegendRow& row : legend_rows) {
    int baseline = 0;
    text_width = std::max(text_width, cv::getTextSize(row.text, kFont, 0.5, 1, &baseline).width);
  }
  const int legend_width = std::min(panel.width - 24, std::max(330, text_width + 75));
  const cv::Rect legend(panel.x + 12, panel.y + 12, legend_width, 28 + 24 * static_cast<int>(legend_rows.size()));
  cv::rectangle(img, legend, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, legend, kAxisText, 1);
  int ly = legend.y + 22;
  for (const LegendRow& row : legend_rows) {
    if (row.sample == LegendRow::Sample::line) {
      cv::line(img, {legend.x + 10, ly - 5}, {legend.x + 50, ly - 5}, row.color, 2, cv::LINE_AA);
    } else if (row.sample == LegendRow::Sample::markers) {
      cv::circle(img, {legend.x + 22, ly - 5}, 6, kMarkerColor, 2, cv::LINE_AA);
      cv::rectangle(img, cv::Point(legend.x + 33, ly - 10), cv::Point(legend.x + 43, ly), kMarkerColor, 2);
    }
    putText(img, row.text, {legend.x + 60, ly}, 0.5, row.sample == LegendRow::Sample::none ? kAxisText : kBlack);
    ly += 24;
  }

  // Scale bar, bottom-right inside the panel: a 1-2-5 length close to a fifth of the width.
  const double bar_m = niceFloor(0.2 * panel.width / px_per_m);
  const int bar_px = cvRound(bar_m * px_per_m);
  const cv::Point b1(panel.x + panel.width - 24, panel.y + panel.height - 24);
  const cv::Point b0 = b1 - cv::Point(bar_px, 0);
  cv::rectangle(img, cv::Rect(b0.x - 10, b0.y - 34, bar_px + 20, 46), cv::Scalar(255, 255, 255), cv::FILLED);
  cv::line(img, b0, b1, kBlack, 3);
  cv::line(img, b0 - cv::Point(0, 6), b0 + cv::Point(0, 6), kBlack, 2);
  cv::line(img, b1 - cv::Point(0, 6), b1 + cv::Point(0, 6), kBlack, 2);
  putTextAligned(img, format("%g m", bar_m), {(b0.x + b1.x) / 2, b0.y - 12}, 0.55, kBlack, true);
}

/// Position error of every series over time since t0_ns, each RMSE as a dashed line. With
/// rmse_label (one series) the RMSE is also written above the panel.
void drawErrorPanel(cv::Mat& img, const cv::Rect& panel, const std::vector<PlotSeries>& series, int64_t t0_ns,
                    double duration_s, bool rmse_label) {
  const double t0 = nsToSeconds(t0_ns);
  const double duration = std::max(duration_s, 1e-3);
  double e_max = 0.0;
  for (const PlotSeries& s : series) {
    for (double e : *s.errors_m) e_max = std::max(e_max, e);
  }
  const double y_step = niceStep(std::max(e_max, 1e-6) / 4.0);
  const double y_top = std::max(1.0, std::ceil(e_max / y_step)) * y_step;
  const double t_step = niceStep(duration / 10.0);
  auto toPixel = [&](double t, double e) {
    return cv::Point(cvRound(panel.x + (t - t0) / duration * panel.width),
                     cvRound(panel.y + panel.height - e / y_top * panel.height));
  };
  for (double y = 0.0; y <= y_top * (1.0 + 1e-9); y += y_step) {
    const int v = toPixel(t0, y).y;
    cv::line(img, {panel.x, v}, {panel.x + panel.width, v}, kGrid, 1);
    putTextAligned(img, tickLabel(y, y_step), {panel.x - 6, v + 5}, 0.45, kAxisText, false);
  }
  for (double t = 0.0; t <= duration * (1.0 + 1e-9); t += t_step) {
    const int u = toPixel(t0 + t, 0.0).x;
    cv::line(img, {u, panel.y}, {u, panel.y + panel.height}, kGrid, 1);
    putTextAligned(img, tickLabel(t, t_step), {u, panel.y + panel.height + 18}, 0.45, kAxisText, true);
  }
  cv::rectangle(img, panel, kAxisText, 1);
  for (const PlotSeries& s : series) {
    const std::vector<int64_t>& t_ns = *s.t_ns;
    const std::vector<double>& errors = *s.errors_m;
    for (std::size_t i = 1; i < errors.size(); ++i) {
      cv::line(img, toPixel(nsToSeconds(t_ns[i - 1]), errors[i - 1]), toPixel(nsToSeconds(t_ns[i]), errors[i]),
               s.error_color, 2, cv::LINE_AA);
    }
  }
  for (const PlotSeries& s : series) {
    const int v_rmse = toPixel(t0, s.rmse_m).y;
    dashedLine(img, {panel.x, v_rmse}, {panel.x + panel.width, v_rmse}, rmse_label ? kRmseColor : s.path_color, 2);
  }
  if (rmse_label && series.size() == 1) {
    // The RMSE label sits above the panel, beside a dashed sample, so that it hides no data.
    const int label_y = panel.y - 8;
    dashedLine(img, {panel.x + panel.width - 190, label_y - 5}, {panel.x + panel.width - 130, label_y - 5}, kRmseColor,
               2);
    putText(img, format("RMSE %.3f m", series.front().rmse_m), {panel.x + panel.width - 120, label_y}, 0.5, kRmseColor);
  }
  putText(img, "position error [m]", {panel.x - 60, panel.y - 8}, 0.55, kBlack);
  const char* time_axis = rmse_label ? "time since first matched pose [s]" : "time since the earliest matched pose [s]";
  putTextAligned(img, time_axis, {panel.x + panel.width / 2, panel.y + panel.height + 40}, 0.55, kBlack, true);
}

void checkPlotAxes(const char* who, const int plot_axes[2]) {
  if (plot_axes[0] < 0 || plot_axes[0] > 2 || plot_axes[1] < 0 || plot_axes[1] > 2 || plot_axes[0] == plot_axes[1]) {
    throw InputError(std::string(who) + ": plot_axes must be two different indices among 0 (x), 1 (y), 2 (z)");
  }
}

void writePng(const std::string& png_path, const cv::Mat& img) {
  bool ok = false;
  try {
    ok = cv::imwrite(png_path, img);
  } catch (const cv::Exception& e) {
    throw DataError(png_path + ": cannot write the PNG (" + e.what() + ")");
  }
  if (!ok) throw DataError(png_path + ": cannot write the PNG");
}

/// The file name with its parent folder ("vins-mono/lab_simple1.csv"): peers' files share names.
std::string shortName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos || slash == 0) return path;
  const std::size_t parent = path.find_last_of('/', slash - 1);
  return parent == std::string::npos ? path : path.substr(parent + 1);
}

}  // namespace

std::string evaluationText(const EvaluationResult& r, const EvaluationInfo& info) {
  const AteResult& a = r.ate;
  const Eigen::Vector3d g = gravityInGroundTruthFrame(a.alignment);
  std::string s;
  s += format("ground truth           %s (%s, %zu poses)\n", info.gt_path.c_str(), info.gt_format.c_str(),
              info.gt_poses);
  s += format("estimate               %s (%s, %zu poses)\n", info.est_path.c_str(), info.est_format.c_str(),
              info.est_poses);
  s += format("association            max |dt| %.3f s, %zu matched pairs\n", info.options.association.max_diff_s,
              a.matched);
  s += format("duration               %.3f s\n", a.duration_s);
  s += format("ground-truth length    %.3f m\n", a.gt_length_m);
  s += format("alignment              %s (Umeyama on positions), scale %.6f\n", info.options.sim3 ? "Sim(3)" : "SE(3)",
              a.alignment.scale);
  s += format("ATE rmse               %.4f m (%.3f %% of length)\n", a.position_m.rmse, a.rmse_percent_of_length);
  s +=
      format("ATE mean/median/std    %.4f / %.4f / %.4f m\n", a.position_m.mean, a.position_m.median, a.position_m.std);
  s += format("ATE min/max            %.4f / %.4f m\n", a.position_m.min, a.position_m.max);
  s +=
      rpeText(format("RPE per %g m", info.options.rpe_delta_m).c_str(), r.has_rpe_m, r.rpe_m, info.options.rpe_delta_m);
  s +=
      rpeText(format("RPE per %g s", info.options.rpe_delta_s).c_str(), r.has_rpe_s, r.rpe_s, info.options.rpe_delta_s);
  s += format(
      "gravity in GT frame    (%.4f, %.4f, %.4f)  [R_gt_est*(0,0,-1); meaningful if the estimate is gravity-aligned, z "
      "up]\n",
      g.x(), g.y(), g.z());
  return s;
}

std::string evaluationJson(const EvaluationResult& r, const EvaluationInfo& info) {
  const AteResult& a = r.ate;
  std::ostringstream os;
  os << "{\n";
  os << "  \"gt_file\": " << jsonString(info.gt_path) << ",\n";
  os << "  \"est_file\": " << jsonString(info.est_path) << ",\n";
  os << "  \"gt_format\": " << jsonString(info.gt_format) << ",\n";
  os << "  \"est_format\": " << jsonString(info.est_format) << ",\n";
  os << "  \"gt_poses\": " << info.gt_poses << ",\n";
  os << "  \"est_poses\": " << info.est_poses << ",\n";
  os << "  \"max_diff_s\": " << jsonNumber(info.options.association.max_diff_s) << ",\n";
  os << "  \"alignment\": " << jsonString(alignmentName(info.options)) << ",\n";
  os << "  \"matched\": " << a.matched << ",\n";
  os << "  \"duration_s\": " << jsonNumber(a.duration_s) << ",\n";
  os << "  \"length_m\": " << jsonNumber(a.gt_length_m) << ",\n";
  os << "  \"ate_rmse_m\": " << jsonNumber(a.position_m.rmse) << ",\n";
  os << "  \"ate_mean_m\": " << jsonNumber(a.position_m.mean) << ",\n";
  os << "  \"ate_median_m\": " << jsonNumber(a.position_m.median) << ",\n";
  os << "  \"ate_std_m\": " << jsonNumber(a.position_m.std) << ",\n";
  os << "  \"ate_min_m\": " << jsonNumber(a.position_m.min) << ",\n";
  os << "  \"ate_max_m\": " << jsonNumber(a.position_m.max) << ",\n";
  os << "  \"ate_percent_of_length\": " << jsonNumber(a.rmse_percent_of_length) << ",\n";
  os << "  \"alignment_scale\": " << jsonNumber(a.alignment.scale) << ",\n";
  os << "  \"R_gt_est\": [" << jsonVector(a.alignment.R_gt_est.row(0).transpose()) << ", "
     << jsonVector(a.alignment.R_gt_est.row(1).transpose()) << ", "
     << jsonVector(a.alignment.R_gt_est.row(2).transpose()) << "],\n";
  os << "  \"p_gt_est\": " << jsonVector(a.alignment.p_gt_est) << ",\n";
  os << "  \"gravity_in_gt\": " << jsonVector(gravityInGroundTruthFrame(a.alignment)) << ",\n";
  appendRpeJson(os, "rpe_m", r.has_rpe_m, r.rpe_m);
  os << ",\n";
  appendRpeJson(os, "rpe_s", r.has_rpe_s, r.rpe_s);
  os << "\n}\n";
  return os.str();
}

void writeEvaluationPlot(const std::string& png_path, const EvaluationResult& result, const EvaluationInfo& info) {
  checkPlotAxes("writeEvaluationPlot", info.plot_axes);
  const int width = 1200;
  const cv::Rect top(90, 80, 1080, 720);
  const cv::Rect bottom(90, 880, 1080, 220);
  cv::Mat img(1170, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const AteResult& a = result.ate;
  putText(img, format("%s vs %s", shortName(info.est_path).c_str(), shortName(info.gt_path).c_str()), {90, 30}, 0.65,
          kBlack, 1);
  putText(img,
          format("ATE RMSE %.3f m (%.2f %% of %.2f m), median %.3f m, max %.3f m, %zu matched poses over %.1f s",
                 a.position_m.rmse, a.rmse_percent_of_length, a.gt_length_m, a.position_m.median, a.position_m.max,
                 a.matched, a.duration_s),
          {90, 56}, 0.55, kAxisText, 1);
  const PlotSeries s = plotSeries(a, kEstColor, kErrColor);
  const std::vector<LegendRow> legend = {
      {LegendRow::Sample::line, kGtColor, "ground truth"},
      {LegendRow::Sample::line, kEstColor, format("estimate, %s-aligned", info.options.sim3 ? "Sim(3)" : "SE(3)")},
      {LegendRow::Sample::markers, kMarkerColor, "start / end of ground truth"}};
  drawTopView(img, top, a.p_gt, {s}, info.plot_axes[0], info.plot_axes[1], legend);
  drawErrorPanel(img, bottom, {s}, a.t_ns.front(), a.duration_s, true);
  writePng(png_path, img);
}

void writeComparisonPlot(const std::string& png_path, const Trajectory& gt,
                         const std::vector<ComparedEstimate>& estimates, const EvaluationInfo& info) {
  checkPlotAxes("writeComparisonPlot", info.plot_axes);
  if (gt.empty()) throw InputError("writeComparisonPlot: empty ground truth");
  // The whole ground truth: each estimate is matched to its own part of it.
  std::vector<Eigen::Vector3d> p_gt;
  p_gt.reserve(gt.size());
  for (const StampedPose& s : gt) p_gt.push_back(s.T_w_b.translation());

  std::vector<PlotSeries> series;
  std::vector<LegendRow> legend = {{LegendRow::Sample::line, kGtColor, "ground truth"}};
  const std::size_t n_colors = sizeof(kSeriesColors) / sizeof(kSeriesColors[0]);
  int64_t t_first = 0, t_last = 0;
  std::size_t scored = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const ComparedEstimate& e = estimates[i];
    const cv::Scalar& color = kSeriesColors[i % n_colors];
    if (!e.scored) {
      // Listed, so that a failed estimate does not silently vanish from the figure either.
      legend.push_back({LegendRow::Sample::none, color, e.label + ": not scored"});
      continue;
    }
    const AteResult& a = e.result.ate;
    const PlotSeries s = plotSeries(a, color, color);
    series.push_back(s);
    legend.push_back({LegendRow::Sample::line, color, format("%s: ATE %.3f m", e.label.c_str(), s.rmse_m)});
    t_first = scored == 0 ? a.t_ns.front() : std::min(t_first, a.t_ns.front());
    t_last = scored == 0 ? a.t_ns.back() : std::max(t_last, a.t_ns.back());
    ++scored;
  }
  legend.push_back({LegendRow::Sample::markers, kMarkerColor, "start / end of ground truth"});
  if (scored == 0) {  // an empty error panel over the ground truth's time span
    t_first = gt.front().t_ns;
    t_last = gt.back().t_ns;
  }

  const int width = 1200;
  const cv::Rect top(90, 80, 1080, 720);
  const cv::Rect bottom(90, 880, 1080, 220);
  cv::Mat img(1170, width, CV_8UC3, cv::Scalar(255, 255, 255));
  putText(img,
          format("%zu estimate%s vs %s", estimates.size(), estimates.size() == 1 ? "" : "s",
                 shortName(info.gt_path).c_str()),
          {90, 30}, 0.65, kBlack, 1);
  putText(img,
          format("each %s-aligned to the ground truth on its own (Umeyama on positions); %zu of %zu scored",
                 info.options.sim3 ? "Sim(3)" : "SE(3)", scored, estimates.size()),
          {90, 56}, 0.55, kAxisText, 1);
  drawTopView(img, top, p_gt, series, info.plot_axes[0], info.plot_axes[1], legend);
  drawErrorPanel(img, bottom, series, t_first, nsToSeconds(t_last - t_first), false);
  writePng(png_path, img);
}

}  // namespace rgbdvio
